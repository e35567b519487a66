# A recorded track: a cyclist's two laps of a park loop (config/tracks/cyclist_loop.csv,
# 6.5 m/s on the straights, 5 m/s in the 30 m bends, a 4 s stop at a crossing), filmed by
# six UAVs with the fast constraint set. The file is relative to this scenario's folder;
# formation-track converts a GPX file into such a CSV.
duration: 190.0
seed: 0
formation:
  size: 6
  side: 8.0
  altitude: 8.0
target:
  height: 1.0             # a cyclist's camera marker, metres above the ground
  path:
    type: file
    file: ../tracks/cyclist_loop.csv   # t,x,y: seconds, metres (ENU)
    max_accel: 2.0        # m/s^2: the recorded speeds are the top speeds
terrain: {type: flat}
follower:
  file: mixing.yaml
  overrides: {}
camera:
  noise_px: 0.0
  rate: 30.0
  render: false
tracker:
  constraints: fast
