name: runaway-skip
description: >-
  The paper's high-risk case with a skip zone: two people walk straight at the robot from
  both sides; it starts inside both safe zones, and only a sideways step is free.
dt: 0.5
time_limit: 20
bounds: [-6, -4, 8, 6]
robot:
  shape: {type: disc, radius: 0.3}
  start: [0.0, 0.0]
  goal: [6.0, 0.0]
  v_max: 1.0
  goal_tolerance: 0.1
# What the movers can really do (the passive-safety shield assumes it; a faster contact
# is not the robot's fault): 0.8 m/s nominal + 5 sigma_v.
max_speeds: {nondeterministic: 0.9}
objects:
  - name: left
    shape: {type: disc, radius: 0.25}
    position: [-1.0, 0.0]
    motion: {type: random, speed: 0.8, heading: 0.0, sigma_v: 0.02, sigma_d: 0.05}
  - name: right
    shape: {type: disc, radius: 0.25}
    position: [1.0, 0.0]
    motion: {type: random, speed: 0.8, heading: 3.14159265, sigma_v: 0.02, sigma_d: 0.05}
