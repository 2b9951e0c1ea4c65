name: runaway-trapped
description: >-
  The paper's high-risk case without a skip zone: four movers converge on the robot from
  four sides. With the paper's given error spreads (run with --set sigma_d_min=1.0
  --set sigma_v_min=0.3), their safe zones cover every point the robot can reach in one
  step, so it steps where they are least likely to go.
dt: 0.5
time_limit: 20
bounds: [-4, -4, 7, 7]
robot:
  shape: {type: disc, radius: 0.3}
  start: [0.0, 0.0]
  goal: [5.0, 5.0]
  v_max: 1.0
  goal_tolerance: 0.1
# What the movers can really do (the passive-safety shield assumes it; a faster contact
# is not the robot's fault): 0.4 m/s nominal + 5 sigma_v.
max_speeds: {nondeterministic: 0.5}
objects:
  - name: east
    shape: {type: disc, radius: 0.15}
    position: [0.9, 0.0]
    motion: {type: random, speed: 0.4, heading: 3.14159265, sigma_v: 0.02, sigma_d: 0.05}
  - name: north
    shape: {type: disc, radius: 0.15}
    position: [0.0, 0.9]
    motion: {type: random, speed: 0.4, heading: -1.5707963, sigma_v: 0.02, sigma_d: 0.05}
  - name: west
    shape: {type: disc, radius: 0.15}
    position: [-0.9, 0.0]
    motion: {type: random, speed: 0.4, heading: 0.0, sigma_v: 0.02, sigma_d: 0.05}
  - name: south
    shape: {type: disc, radius: 0.15}
    position: [0.0, -0.9]
    motion: {type: random, speed: 0.4, heading: 1.5707963, sigma_v: 0.02, sigma_d: 0.05}
