name: default-door-hidden
description: >-
  `default` with its door open from the start, its panel inside the south wall where no
  scan sees it, until it closes at 8 s (and on its schedule after): a mover the lidar robot
  can neither see nor have seen move before it comes out of the wall's end.
dt: 0.25
time_limit: 60
bounds: [0, 0, 16, 10]
robot:
  shape: {type: disc, radius: 0.3}
  start: [1.5, 5.0]
  goal: [14.5, 5.0]
  v_max: 1.0
  a_max: 2.0
  goal_tolerance: 0.1
objects:
  # The dividing wall at x = 8: a door gap at y 4..6 and an open passage at y 8.2..10.
  - name: wall-south
    shape: {type: polygon, vertices: [[7.9, 0], [8.1, 0], [8.1, 4], [7.9, 4]]}
  - name: wall-middle
    shape: {type: polygon, vertices: [[7.9, 6], [8.1, 6], [8.1, 8.2], [7.9, 8.2]]}
  - name: door
    shape: {type: rectangle, width: 0.15, height: 2.0}
    # At 8.5 s into its cycle: open, for 8 s more. Its position is where it is at 0 s.
    position: [8.0, 3.0]
    motion: {type: door, open_offset: [0.0, -2.0], closed_time: 6, open_time: 8, speed: 0.8, phase: 8.5}
  - name: counter
    shape: {type: polygon, vertices: [[3, 1.5], [5.5, 1.5], [5.5, 2.3], [3.8, 2.3], [3.8, 3.5], [3, 3.5]]}
  - name: pillar
    shape: {type: disc, radius: 0.4}
    position: [11.5, 6.5]
  - name: patrol-robot
    shape: {type: rectangle, width: 0.6, height: 0.4}
    motion: {type: waypoints, points: [[10, 2], [10, 8], [13.5, 8], [13.5, 2]], speed: 0.6}
  - name: person-1
    shape: {type: disc, radius: 0.25}
    position: [4.5, 7.0]
    motion: {type: random, speed: 0.8, heading: 0.0, sigma_v: 0.1, sigma_d: 0.25}
  - name: person-2
    shape: {type: disc, radius: 0.25}
    position: [6.0, 4.5]
    motion: {type: random, speed: 0.6, heading: 3.1416, sigma_v: 0.1, sigma_d: 0.3}
  - name: person-3
    shape: {type: disc, radius: 0.25}
    position: [12.0, 3.5]
    motion: {type: random, speed: 0.7, heading: 1.5708, sigma_v: 0.1, sigma_d: 0.3, p_stop: 0.02, stop_steps: 6}
  - name: person-4
    shape: {type: disc, radius: 0.25}
    position: [14.0, 9.0]
    motion: {type: random, speed: 0.9, heading: 3.1416, sigma_v: 0.15, sigma_d: 0.2}
