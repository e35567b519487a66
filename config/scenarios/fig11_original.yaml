# Thesis figure 11: the original law, the parameter file of figure 34 as printed (a = 10 m).
duration: 60.0
seed: 0
formation:
  size: 3
  side: 10.0
  altitude: 7.0
target:
  height: 3.0
  path:
    type: waypoints
    points: [[0.0, 0.0], [32.0, 0.0], [0.0, 0.0]]
    speed: 0.8
    pauses: [[40.0, 10.0]]
    max_accel: .inf   # the thesis' instant starts and turn (constant speed)
terrain: {type: flat}
follower:
  file: thesis_fig34.yaml
  overrides: {}
camera:
  noise_px: 0.0
  rate: 30.0
  render: false
tracker:
  constraints: medium
