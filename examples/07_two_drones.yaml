# Example 07's run: two drones, 10 m past one cylinder, three trials.
name: example-07
seed: 11
trials: 3
method: vcore
time_limit: 40

world:
  bounds: {min: [-3, -5, 0], max: [14, 5, 3]}
  obstacles:
    - {type: cylinder, center: [5, 0], radius: 0.5, height: 3, jitter: [0, 0.5]}

swarm:
  start: [[0, -1, 1], [0, 1, 1]]
  goal_offset: [10, 0, 0]
  max_speed: 1.5

core:
  speed: 1.0

planner:
  time_budget_ms: 50
