# A short forest for command-line tests: 2 drones, 14 m, 12 trunks.
name: cli-short-forest
seed: 5
trials: 3
method: vcore
time_limit: 40
world:
  bounds: {min: [-3, -8, 0], max: [20, 8, 3]}
  generators:
    - {type: forest, region: {min: [3, -6], max: [11, 6]}, count: 12, radius: [0.25, 0.4], height: 3, min_gap: 0.8, keep_clear: 1.5}
swarm:
  start: [[0, -1, 1], [0, 1, 1]]
  goal_offset: [14, 0, 0]
  max_speed: 2.0
planner:
  # Results must not depend on how fast this machine is (the determinism
  # check compares --jobs 1 with --jobs 3): a budget no replan here reaches.
  time_budget_ms: 200
