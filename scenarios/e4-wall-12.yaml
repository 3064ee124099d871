# E4 large obstacle (paper Table II; docs/scenarios.md, "The paper's experiments"): a wall
# 12 m wide, 0.5 m thick, 3 m tall across the path at x = 10, its centre y drawn
# per trial uniformly in [-1, 1]; 12 trunks as in E3 in x in [14, 19].
# 1.5 m/s here; the other rows with --speed 1.0 / --speed 2.0.
name: e4-wall-12
seed: 1
trials: 30
method: vcore
time_limit: 120

world:
  bounds: {min: [-5, -15, 0], max: [30, 15, 3]}
  obstacles:
    - {type: box, center: [10, 0, 1.5], size: [0.5, 12, 3], yaw_deg: 0, jitter: [0, 1, 0]}
  generators:
    - type: forest
      region: {min: [14, -12], max: [19, 12]}
      count: 12
      radius: [0.25, 0.45]
      height: 3
      min_gap: 0.8
      keep_clear: 1.5

swarm:
  start: [[0, -3, 1], [0, -1, 1], [0, 1, 1], [0, 3, 1]]
  goal_offset: [22, 0, 0]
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
