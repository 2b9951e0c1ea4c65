"""The exact geodesic between two points when a path no longer than ``bound`` is known,
searched only inside the ellipse where such paths lie.

Every point ``x`` of a path from ``s`` to ``g`` no longer than ``L`` has
``|x − s| + |x − g| ≤ L``: the path lies in the ellipse of foci ``s`` and ``g`` whose
distances sum to ``L``. So the shortest path on the whole map is the shortest path on the
map cut to that ellipse (the region outside made a wall), provided the cut leaves free
every pose the robot's body takes inside it. A point of the body within ``r`` (the robot's
reach) of ``x`` has a sum at most ``2r`` larger, and lies at least ``2·tolerance`` inside
the ellipse of sum ``L + 2r + 4·tolerance`` (a point's sum changes by at most twice its
move), so the cut is made by a polygon within ``tolerance`` of that ellipse.

On a 512 × 512 Moving AI map the visibility graph of the whole configuration space takes
minutes (192 s on maze512-4-0); cut to the ellipse of the planners' grid path, an upper
bound, it takes from a tenth of a second to a few seconds, so benchmark references on
those maps can be exact. Written here because no maintained library gives exact shortest
paths among polygons with numpy 2 (extremitypathfinder pins numpy < 2); the visibility
graph is the package's own (:mod:`safezone.geometry.visibility`).
"""

from __future__ import annotations

import numpy as np
import shapely
from numpy.typing import ArrayLike, NDArray

from safezone.planning.geodesic import build_exact
from safezone.types import StaticMap

FloatArray = NDArray[np.float64]

#: How far (m) the cutting polygon may lie inside its ellipse (see the module docstring).
TOLERANCE = 0.05
#: A cut map with more wall vertices than this is not searched (None is returned): as
#: large as a whole map whose graph is built (``safezone.scenario.scenario``'s
#: ``MAX_EXACT_VERTICES``). Its graph costs about 1.5 ms of CPU a vertex here: the large
#: maps benchmark's cut maps have at most 1,952 vertices (3.0 s; 896 on maze512-4-0, 471 on
#: 8room_000).
MAX_VERTICES = 10_000


def ellipse_polygon(start: FloatArray, goal: FloatArray, total: float) -> shapely.Polygon:
    """A polygon inside the ellipse ``{x : |x − start| + |x − goal| ≤ total}`` (m) and
    within :data:`TOLERANCE` of it (its vertices on the ellipse)."""
    s, g = np.asarray(start, float), np.asarray(goal, float)
    a = 0.5 * total
    c = 0.5 * float(np.linalg.norm(g - s))
    b = float(np.sqrt(max(a * a - c * c, 0.0)))
    # A chord of the circle of radius a strays a·(1 − cos(π/n)) from it; the ellipse's
    # chords, its image under a contraction along one axis, stray no more.
    n = max(64, int(np.ceil(np.pi / np.arccos(1.0 - min(TOLERANCE / a, 1.0)))))
    t = np.linspace(0.0, 2.0 * np.pi, n, endpoint=False)
    u = (g - s) / (2 * c) if c > 0 else np.array([1.0, 0.0])
    w = np.array([-u[1], u[0]])
    centre = 0.5 * (s + g)
    pts = centre + np.outer(a * np.cos(t), u) + np.outer(b * np.sin(t), w)
    return shapely.Polygon(pts)


def bounded_exact_path(
    static_map: StaticMap,
    robot_shape: FloatArray,
    start: ArrayLike,
    goal: ArrayLike,
    bound: float,
    max_vertices: int | None = None,
) -> FloatArray | None:
    """The exact shortest path ``(k, 2)`` (m) of the robot from ``start`` to ``goal`` on
    ``static_map`` (polygonal walls, exact configuration space), given that a path no
    longer than ``bound`` (m) exists; None when none is found within the bound or the map
    cut to its ellipse has more than ``max_vertices`` wall vertices.

    Parameters
    ----------
    static_map
        The walls and bounds (``grid`` is ignored: the walls are taken as polygons).
    robot_shape
        ``(n, 2)`` body-frame robot polygon, m.
    start, goal
        The end points, m.
    bound
        The length of a known collision-free path between them (an upper bound), m.
    max_vertices
        The largest cut map searched (None: :data:`MAX_VERTICES`).
    """
    s = np.asarray(start, dtype=float).reshape(2)
    g = np.asarray(goal, dtype=float).reshape(2)
    shape = np.asarray(robot_shape, dtype=float)
    reach = float(np.hypot(shape[:, 0], shape[:, 1]).max())
    if not np.isfinite(bound) or bound < np.linalg.norm(g - s):
        return None
    ellipse = ellipse_polygon(s, g, bound + 2 * reach + 4 * TOLERANCE)
    x0, y0, x1, y1 = ellipse.bounds
    bx0, by0, bx1, by1 = static_map.bounds
    box = (max(x0 - 1.0, bx0), max(y0 - 1.0, by0), min(x1 + 1.0, bx1), min(y1 + 1.0, by1))
    frame = shapely.box(*box)
    walls = shapely.union(
        shapely.intersection(static_map.obstacles, frame), shapely.difference(frame, ellipse)
    )
    if shapely.get_num_coordinates(walls) > (
        MAX_VERTICES if max_vertices is None else max_vertices
    ):
        return None
    cut = StaticMap(walls, box)
    path = build_exact(cut, shape).path(s, g)
    if path is None:
        return None
    if float(np.linalg.norm(np.diff(path, axis=0), axis=1).sum()) > bound + 1e-6:
        return None  # (the bound was no path's length for this robot)
    return path
