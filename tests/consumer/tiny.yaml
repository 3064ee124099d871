# A small flight for the installed-package test: two drones, 8 m, one
# cylinder; a few seconds of simulation.
name: consumer-tiny
seed: 7
trials: 1
method: vcore
time_limit: 40

world:
  bounds: {min: [-3, -5, 0], max: [12, 5, 3]}
  obstacles:
    - {type: cylinder, center: [4, 2.5], radius: 0.5, height: 3}

swarm:
  start: [[0, -1, 1], [0, 1, 1]]
  goal_offset: [8, 0, 0]
  max_speed: 1.5
  max_acc: 3.0
  body_radius: 0.2

core:
  speed: 1.0
