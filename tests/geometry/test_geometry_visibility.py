import numpy as np
import pytest
import shapely

from safezone.geometry.visibility import VisibilityGraph
from safezone.scenario.movingai import load_builtin


def test_straight_line_when_visible_and_detour_around_box():
    box = shapely.box(4, -1, 6, 1)
    g = VisibilityGraph.from_obstacles(box, (0, -5, 10, 5))
    gd = g.to_goal([10, 0])
    assert gd.distance([0, 3])[0] == pytest.approx(np.hypot(10, 3))  # clear line above box
    d = gd.distance([0, 0])[0]
    exact = 2 * np.hypot(4, 1) + 2  # over a corner, along the top, down to the goal
    assert d == pytest.approx(exact, rel=1e-12)
    path = gd.path([0, 0])
    assert np.allclose(path[0], [0, 0]) and np.allclose(path[-1], [10, 0])
    assert shapely.LineString(path).length == pytest.approx(exact)


def test_unreachable_and_inside_obstacle_are_inf():
    wall = shapely.box(4, -5, 6, 5)  # splits the map
    g = VisibilityGraph.from_obstacles(wall, (0, -5, 10, 5))
    gd = g.to_goal([9, 0])
    assert np.isinf(gd.distance([1, 0])[0])
    assert np.isinf(gd.distance([5, 0])[0])
    assert gd.path([1, 0]) is None


@pytest.mark.parametrize("name", ["arena", "lak303d"])
def test_geodesic_between_straight_line_and_octile_optimum(name):
    """Point robot on 0.5 m cells: the any-angle geodesic can only be as long as the file's
    8-connected optimum or shorter, and never shorter than the straight line."""
    grid, lines = load_builtin(name)
    cell = 0.5
    g = VisibilityGraph.from_obstacles(grid.polygons(cell), grid.bounds(cell))
    sample = lines[:: max(1, len(lines) // 60)]
    checked = 0
    for ln in sample:
        s = np.array(grid.cell_centre(*ln.start, cell))
        b = np.array(grid.cell_centre(*ln.goal, cell))
        d = g.to_goal(b).distance(s)[0]
        assert np.linalg.norm(s - b) - 1e-9 <= d <= ln.optimal_length * cell + 1e-3, ln
        checked += 1
    assert checked >= 40
