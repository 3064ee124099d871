# E2 side choice at a cylinder (paper Fig. 10; docs/scenarios.md, "The paper's experiments").
# "Linear 4" at 1.5 m/s, core 1.0 m/s; one cylinder of radius 1.0 m centred
# 8 m ahead of the outermost drone on the left (+y, y = 3). With the method
# that drone should pass on the side nearer the core (-y side of the cylinder).
# Deterministic world: one trial (raise with --trials).
name: e2-cylinder
seed: 1
trials: 1
method: vcore
time_limit: 120

world:
  bounds: {min: [-5, -10, 0], max: [40, 10, 3]}
  obstacles:
    - {type: cylinder, center: [8, 3], radius: 1.0, height: 3}

swarm:
  start: [[0, -3, 1], [0, -1, 1], [0, 1, 1], [0, 3, 1]]
  goal_offset: [30, 0, 0]
  max_speed: 1.5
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
  large_obstacle_handling: true
