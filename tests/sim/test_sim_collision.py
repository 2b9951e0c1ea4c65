import numpy as np
import shapely

from safezone.control import make_planner
from safezone.geometry.shapes import disc_vertices, rectangle_vertices
from safezone.scenario import load_scenario_text
from safezone.sim import run_episode
from safezone.sim.collision import first_contact, goal_reached_fraction


def test_fast_thin_object_cannot_tunnel_through_robot():
    """A 2 cm plate crossing 10 m in one step passes the robot: the step-end shapes never
    overlap, the swept test still finds the contact, at the right instant."""
    robot = [disc_vertices(0.3, 16)]
    plate = shapely.Polygon(rectangle_vertices(0.02, 1.0) + [-5.0, 0.0])
    end = shapely.Polygon(rectangle_vertices(0.02, 1.0) + [5.0, 0.0])
    robot_poly = shapely.Polygon(robot[0])
    assert not plate.intersects(robot_poly) and not end.intersects(robot_poly)
    f = first_contact(robot, np.zeros(2), np.zeros(2), plate, np.array([10.0, 0.0]))
    assert f is not None and abs(f - (5.0 - 0.3 - 0.01) / 10.0) < 1e-3


def test_touching_is_not_a_collision():
    robot = [rectangle_vertices(1.0, 1.0)]
    wall = shapely.box(1.0, -1, 2, 1)
    assert first_contact(robot, np.zeros(2), np.array([0.5, 0.0]), wall, np.zeros(2)) is None
    assert first_contact(robot, np.zeros(2), np.array([0.6, 0.0]), wall, np.zeros(2)) is not None


def test_goal_fraction():
    f = goal_reached_fraction(np.zeros(2), np.array([2.0, 0.0]), np.array([1.5, 0.0]), 0.5)
    assert abs(f - 0.5) < 1e-12
    assert (
        goal_reached_fraction(np.zeros(2), np.array([2.0, 0.0]), np.array([1.0, 2.0]), 0.5) is None
    )


BULLET = """
name: bullet
dt: 0.5
time_limit: 5
bounds: [-20, -5, 20, 5]
robot: {start: [0, 0], goal: [0, 4], v_max: 0.01}
objects:
  - name: bullet
    shape: {type: rectangle, width: 0.05, height: 0.5}
    position: [-10, 0]
    motion: {type: constant_velocity, velocity: [40, 0]}
"""


def test_simulator_catches_tunnelling_object():
    ep = run_episode(
        load_scenario_text(BULLET), make_planner("shortest-path"), seed=0, perception="perfect"
    )
    assert str(ep.outcome) == "collision" and ep.collided_with == "bullet"
    # The bullet crosses x = 0 in the first step (from -10 to +10 m).
    assert ep.steps == 1 and 0 < ep.end_time < 0.5
