"""A differential-drive robot: its pose in, a twist (v, ω) out, as a ROS base expects.

The robot turns on the spot up to 2 rad/s (3 rad/s²) and drives up to 1 m/s (1 m/s²); it
starts facing away from its goal. ``decision.twist`` is ``(linear.x, angular.z)`` of a
``geometry_msgs/Twist``; here a unicycle integrates it exactly, as a robot's base would.
"""

import numpy as np

from safezone.api import Navigator, Obstacle
from safezone.kinematics import integrate

nav = Navigator(
    "safezone",
    robot_radius=0.3,
    v_max=1.0,
    a_max=1.0,
    dt=0.25,
    kinematics={"model": "diff-drive", "omega_max": 2.0, "alpha_max": 3.0},
)
nav.reset(goal=(6.0, 0.0), bounds=(-2.0, -3.0, 8.0, 3.0))

pose = np.array([0.0, 0.0, np.pi])  # x, y (m), heading (rad): facing away from the goal
twist = np.zeros(2)  # (v, ω) as odometry reports it
person = np.array([4.0, -2.0])
for steps in range(1, 121):  # noqa: B007 (printed after the loop)
    person = person + np.array([0.0, 0.5]) * nav.dt  # walking across the robot's way
    decision = nav.step(
        pose[:2], np.zeros(2), [Obstacle(person, radius=0.3, id=1)], heading=pose[2], twist=twist
    )
    twist = decision.twist  # send it to the base: linear.x = twist[0], angular.z = twist[1]
    pose = integrate(pose, twist, nav.dt)  # the base drives the arc for dt
    if np.linalg.norm(pose[:2] - (6.0, 0.0)) < 0.1:
        break
print(f"reached {pose[:2].round(2)} heading {pose[2]:.2f} rad after {steps} steps")
print(f"last twist: v {twist[0]:.2f} m/s, omega {twist[1]:.2f} rad/s; mode {decision.mode}")
