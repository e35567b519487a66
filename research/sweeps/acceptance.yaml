# The acceptance sweep of issue 16 (docs/research/acceptance.md): the base scenario that
# research/sweeps/acceptance_full.args and acceptance_subset.args vary. It is
# config/scenarios/default.yaml (the thesis test run: N = 3, a = 6 m, 7 m above flat
# ground, target 3 m high, 60 s, the shipped mixing law) with no noise and no faults;
# every block the grids replace (formation, target.path, terrain, faults,
# follower.file, follower.overrides.collisionAvoidance) is given in full by each grid
# value, so nothing of this file leaks into a run the grid does not mean.
duration: 60.0            # simulated seconds (a UAV is killed at 30 s in the fault runs)
seed: 0
formation:
  size: 3
  side: 6.0               # a, metres between ring neighbours at the start
  altitude: 7.0
target:
  height: 3.0
  path:
    type: waypoints
    points: [[0.0, 0.0], [32.0, 0.0], [0.0, 0.0]]
    speed: 0.8
    pauses: [[40.0, 10.0]]
    max_accel: .inf       # instant starts and turns, as when the record was measured
terrain: {type: flat}
follower:
  file: mixing.yaml       # the package's config folder (no such file next to this one)
  # without the feed-forward, its target speed bound and the level pixel (docs/laws.md), as
  # the laws flew when the record was measured
  overrides: {feed_forward: {enabled: false}, maxTargetSpeed: 5.0, levelPixel: false}
camera:
  noise_px: 0.0
  rate: 30.0
  render: false
tracker:
  constraints: medium
faults:
  drop_rate: 0.0
  latency: 0.0
  outlier_rate: 0.0
  kill: []
