name: bad
world:
  bounds: {min: [0, 0, 0], max: [10, 10, 3]}
swarm:
  start: [[1, 1, 1]]
  goal_offset: [5, 0, 0]
  max_sped: 2.0
