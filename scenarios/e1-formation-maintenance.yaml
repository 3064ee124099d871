# E1 formation maintenance (paper Fig. 9; docs/scenarios.md, "The paper's experiments").
# Open space, "Linear 4" with per-drone maximum speeds 2.0, 1.5, 0.75, 0.5 m/s,
# core at 1.0 m/s. Dynamic speed allocation switches on after 2 s of flight.
# The world is deterministic: one trial is the experiment (raise with --trials).
# Compare with e1-no-allocation.yaml.
name: e1-formation-maintenance
seed: 1
trials: 1
method: vcore
time_limit: 120

world:
  bounds: {min: [-5, -10, 0], max: [40, 10, 3]}

swarm:
  start: [[0, -3, 1], [0, -1, 1], [0, 1, 1], [0, 3, 1]]
  goal_offset: [30, 0, 0]
  max_speed: [2.0, 1.5, 0.75, 0.5]
  max_acc: 3.0
  body_radius: 0.2

core:
  speed: 1.0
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
  speed_allocation_start: 2.0
  large_obstacle_handling: true
