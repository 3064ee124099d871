# Scale test, 16 drones: a 4 x 4 grid formation 2 m apart (z = 1 m) through
# a sparse forest (E3-sparse density: 51 trunks over x 3..30 m, min gap 0.8 m
# between trunk surfaces, every gap passable), 36 m to go. The scale cases of
# issue 14 (scale-16 / scale-36 / scale-64; docs/performance.md "Large swarms").
#   vcore-sim run scenarios/scale-16.yaml --trials 10 [--threads 2] --no-plots
name: scale-16
seed: 1
trials: 10
method: vcore
time_limit: 120

world:
  bounds: {min: [-11, -12, 0], max: [45, 12, 3]}
  generators:
    - type: forest
      region: {min: [3, -9], max: [30, 9]}
      count: 51
      radius: [0.25, 0.45]
      height: 3
      min_gap: 0.8
      keep_clear: 1.5

swarm:
  start: [[0, -3, 1], [0, -1, 1], [0, 1, 1], [0, 3, 1],
          [-2, -3, 1], [-2, -1, 1], [-2, 1, 1], [-2, 3, 1],
          [-4, -3, 1], [-4, -1, 1], [-4, 1, 1], [-4, 3, 1],
          [-6, -3, 1], [-6, -1, 1], [-6, 1, 1], [-6, 3, 1]]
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
