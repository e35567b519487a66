# The default scenario with rendered camera images through the WhyCon-style detector (issue "vision in the loop"): the thesis camera K (57), D (58), the follower undistorts (section 4.4).
# Three UAVs on an equilateral triangle of side 6 m, 7 m above flat ground, follow a
# target flying 3 m above the ground: about 0.8 m/s, 40 s out along +x, a 10 s pause
# at the turning point (32, 0), then back; 60 s in all.
duration: 60.0            # simulated seconds
seed: 0                   # every random draw comes from this seed
formation:
  size: 3                 # N UAVs (N >= 3 for a formation; 1 = single follower)
  side: 6.0               # a, metres between neighbours at the start
  altitude: 7.0           # metres above the ground under each UAV
target:
  height: 3.0             # metres above the ground (the thesis's target UAV 'uav5')
  path:
    type: waypoints       # waypoints | circle | figure8
    points: [[0.0, 0.0], [32.0, 0.0], [0.0, 0.0]]   # x, y in metres
    speed: 0.8            # m/s
    pauses: [[40.0, 10.0]]                          # [start s, duration s]
    max_accel: 2.0        # m/s^2: starts, stops and turns limited, corners rounded
                          # (.inf: the thesis' instant starts, as in the fig* scenarios)
    # Kept for --set target.path.type=circle / figure8 (ignored while type is waypoints):
    circle: {center: [-10.0, 0.0], radius: 10.0, speed: 0.8}   # starts at (0, 0)
    figure8: {center: [0.0, 0.0], size: 15.0, speed: 0.8}
terrain:
  type: flat              # flat | plane | hill
  # Kept for --set terrain.type=plane / hill (ignored while type is flat):
  plane: {slope: [0.1, 0.0]}
  hill: {height: 3.0, sigma: 10.0, center: [16.0, 0.0]}
follower:
  file: mixing.yaml       # relative to this folder, then to the package's config folder
  overrides: {undistortTarget: true}
camera:                   # the thesis camera (section 4.4, eq. 36)
  noise_px: 0.0           # pixels, standard deviation
  rate: 30.0              # Hz
  render: true           # true: rendered images through the marker detector
tracker:
  constraints: medium     # slow | medium | fast (MRS constraint sets)
faults:
  drop_rate: 0.0          # fraction of detection and neighbour messages lost
  latency: 0.0            # seconds added to every detection
  outlier_rate: 0.0       # fraction of detections replaced by a random pixel
  kill: []                # e.g. [{uav: 2, at: 30.0}]
