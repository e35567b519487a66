# The speed sweep (docs/research/speed_sweep.md): the base scenario that
# research/sweeps/speed_*.args vary (research/speed_sweep.py writes them and the report).
# config/scenarios/default.yaml with 1 px of detection noise, 5 % of the detections and
# neighbour messages lost and 30 ms of latency; every block the grids replace
# (formation, target.path, tracker, follower.file, faults) is given in full by each
# grid value. 40 s: a start from rest at 2 m/s^2, then the bearing gap's last 20 s.
duration: 40.0
seed: 0
formation:
  size: 3
  side: 6.0
  altitude: 5.79
target:
  height: 3.0
  path:
    type: waypoints
    points: [[0.0, 0.0], [300.0, 0.0]]
    speed: 1.0
    pauses: []
    max_accel: 2.0
terrain: {type: flat}
follower:
  file: mixing.yaml       # the package's config folder (no such file next to this one)
  overrides: {}
camera:
  noise_px: 1.0
  rate: 30.0
  render: false
tracker:
  constraints: fast
faults:
  drop_rate: 0.05
  latency: 0.03
  outlier_rate: 0.0
  kill: []
