# E6 indoor wall (the paper's real-world large-obstacle test;
# docs/scenarios.md, "The paper's experiments"). Three drones at 0.5 m/s
# in a room x in [-2, 14], y in [-4, 8]; a 6 m wall at x = 5 from the side
# wall (y = -4) to y = 2 (thickness 0.2 m: ours, the paper gives none); the
# only way round is +y.
# Deterministic world: one trial (raise with --trials).
name: e6-indoor-wall
seed: 1
trials: 1
method: vcore
time_limit: 120

world:
  bounds: {min: [-2, -4, 0], max: [14, 8, 3]}
  obstacles:
    - {type: box, center: [5, -1, 1.5], size: [0.2, 6, 3], yaw_deg: 0}

swarm:
  start: [[0, -1, 1], [0, 0, 1], [0, 1, 1]]
  goal_offset: [10, 0, 0]
  max_speed: 0.5
  max_acc: 3.0
  body_radius: 0.2

core:
  speed: 0.5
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
