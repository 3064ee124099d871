name: bad-fault
world:
  bounds: {min: [0, 0, 0], max: [10, 10, 3]}
swarm:
  start: [[1, 1, 1], [1, 3, 1]]
  goal_offset: [5, 0, 0]
faults:
  - {drone: 1, at: 2.0, kind: silent}
  - {drone: 0, at: 3.0, kind: crashed}
