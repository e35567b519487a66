# Reliability (issue "reliability"): 6 UAVs, the mixing law, uav3 lost at 30 s, 10 % of the
# detection and neighbour messages lost, 2 % outlier detections, 50 ms detection latency,
# 2 px noise. The ring closes over the lost UAV (its neighbours take each other).
# The better-conditioned choices of docs/laws.md are on: for N >= 5 the printed yaw
# rule (20)-(22) folds the ring (see docs/research/results.md).
duration: 60.0
seed: 0
formation:
  size: 6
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
  file: thesis_mixing.yaml  # the printed law with the choices below: its numbers stay
  overrides: {yawRule: formation_centre, idealTarget: formation_centre}
camera:
  noise_px: 2.0
  rate: 30.0
  render: false
tracker:
  constraints: medium
faults:
  drop_rate: 0.1
  latency: 0.05
  outlier_rate: 0.02
  kill: [{uav: 3, at: 30.0}]
