# Thesis figure 37: 3 UAVs, the mixing law, w = 0.0, beta 1.5.
duration: 60.0
seed: 0
formation:
  size: 3
  side: 6.0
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
  file: thesis_mixing.yaml
  overrides: {formationShapeWeight: 0.0, beta: 1.5}
camera:
  noise_px: 0.0
  rate: 30.0
  render: false
tracker:
  constraints: medium
