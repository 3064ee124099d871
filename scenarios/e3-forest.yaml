# E3 forest (paper Table I; docs/scenarios.md "The paper's experiments"),
# calibrated to be as hard as the paper's forest: the density at which
# ego_swarm flies about 15 % more than the 36 m straight line and still
# succeeds in 90-100 % of the trials, as the paper's EGO-Swarm did (42-47 m,
# 93-100 %). 140 trunks per trial drawn from the trial seed (seed + k),
# min gap 0.3 m between trunk surfaces: gaps narrower than the inflated
# body (0.6 m) are closed, so drones must go round clusters.
# Calibration runs: docs/experiments.md, "E3 calibration".
# "Linear 4", drone speed = core speed; 1.5 m/s here, the other rows with
#   vcore-sim run scenarios/e3-forest.yaml --speed 1.0   (and --speed 2.0)
# and the baselines with --method ego_swarm / ego_formation.
name: e3-forest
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
  start: [[0, -3, 1], [0, -1, 1], [0, 1, 1], [0, 3, 1]]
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
