# The replay page's browser test: four drones in a square past two
# cylinders and a box, 12 m; two trials (the test scrubs trial 1).
name: replay-test
seed: 3
trials: 2
method: vcore
time_limit: 40

world:
  bounds: {min: [-3, -6, 0], max: [16, 6, 3]}
  obstacles:
    - {type: cylinder, center: [5, 2.5], radius: 0.5, height: 3}
    - {type: cylinder, center: [7, -3], radius: 0.4, height: 3}
    - {type: box, center: [11, 4.5, 1.5], size: [1, 1, 3], yaw_deg: 30}

swarm:
  start: [[0, -1.5, 1], [0, 1.5, 1], [-2, -1.5, 1.6], [-2, 1.5, 1.6]]
  goal_offset: [12, 0, 0]
  max_speed: 1.5
  body_radius: 0.2

core:
  speed: 1.0

planner:
  time_budget_ms: 50
