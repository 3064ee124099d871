# E3b: seven drones in a triangle at 1.5 m/s in the calibrated E3 forest
# (140 trunks, min gap 0.3 m; paper: 86.67 % success, e_dev 0.87 m). Vertices (0, 0), (-4, -2.5), (-4, 2.5); edge
# midpoints (-2, -1.25), (-2, 1.25), (-4, 0); centroid (-2.67, 0); z = 1.
name: e3b-forest-triangle7
seed: 1
trials: 30
method: vcore
time_limit: 120

world:
  bounds: {min: [-5, -15, 0], max: [45, 15, 3]}
  generators:
    - type: forest
      region: {min: [4, -12], max: [32, 12]}
      count: 140
      radius: [0.25, 0.45]
      height: 3
      min_gap: 0.3
      keep_clear: 1.5

swarm:
  start: [[0, 0, 1], [-4, -2.5, 1], [-4, 2.5, 1], [-2, -1.25, 1], [-2, 1.25, 1], [-4, 0, 1], [-2.67, 0, 1]]
  goal_offset: [36, 0, 0]
  max_speed: 1.5
  max_acc: 3.0
  body_radius: 0.2

core:
  speed: 1.5
  radius_margin: 0.5

sensor:
  fov_deg: [87, 58]
  range: 5.0
  rate_hz: 15

comms:
  latency_ms: 0
  drop_rate: 0.0

planner:
  lambda: {smooth: 1.0, feasibility: 0.1, collision: 0.5, swarm: 0.5, core: 0.5}
  large_obstacle_delta: 4.0
  deviation_tau: 0.5
  check_horizon: 3.0
  speed_allocation: true
  large_obstacle_handling: true
