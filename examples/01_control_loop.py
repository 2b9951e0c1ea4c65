"""Drive the safezone planner from a hand-written control loop (no simulator)."""

import numpy as np

from safezone.api import Navigator, Obstacle

# The passive-safety shield is on for safezone: a command passes only if the robot can
# still brake to a stop before a person moving at up to max_speeds["person"] could reach it.
nav = Navigator(
    "safezone", robot_radius=0.3, v_max=1.0, a_max=2.0, dt=0.25, max_speeds={"person": 1.2}
)
wall = [(4.0, -3.0), (4.4, -3.0), (4.4, 0.6), (4.0, 0.6)]  # a wall with a gap above it
nav.reset(goal=(8.0, 0.0), walls=[wall], bounds=(-1.0, -3.0, 10.0, 3.0))

robot, velocity = np.array([0.0, 0.0]), np.zeros(2)
shielded = 0
person = np.array([7.0, 1.5])  # a person walking toward the robot's side of the wall
for steps in range(1, 81):  # noqa: B007 (printed after the loop)
    person = person + np.array([-0.6, -0.1]) * nav.dt
    decision = nav.step(robot, velocity, [Obstacle(person, radius=0.3, id=1)])
    velocity = decision.velocity  # your robot would execute this command for dt
    shielded += bool(decision.info["shielded"])  # the shield replaced the planner's command
    robot = robot + velocity * nav.dt
    if np.linalg.norm(robot - (8.0, 0.0)) < 0.1:
        break
print(f"reached {robot.round(2)} after {steps} steps; last mode {decision.mode}")
print(f"planning took {decision.info['plan_ms']:.1f} ms; the shield overrode {shielded} steps")
