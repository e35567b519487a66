# Eight formations of twelve, 96 UAVs in one airspace (docs/running.md, "Several
# formations"): four sites 100 m apart along x; at each, two formations cross at right
# angles, 15 s apart (the first target passes the site's centre at 25 s, the second at
# 40 s). The mixing law, 6 m sides, 7 m above flat ground, 60 s: the thesis run's length.
duration: 60.0
seed: 0
formation: {size: 12, side: 6.0, altitude: 7.0}
target: {height: 3.0}
follower: {file: mixing.yaml}
terrain: {type: flat}
formations:
  - {prefix: a, target: {path: {type: waypoints, points: [[-20.0, 0.0], [40.0, 0.0]], speed: 0.8}}}
  - {prefix: b, target: {path: {type: waypoints, points: [[0.0, -32.0], [0.0, 40.0]], speed: 0.8}}}
  - {prefix: c, target: {path: {type: waypoints, points: [[80.0, 0.0], [140.0, 0.0]], speed: 0.8}}}
  - {prefix: d, target: {path: {type: waypoints, points: [[100.0, -32.0], [100.0, 40.0]], speed: 0.8}}}
  - {prefix: e, target: {path: {type: waypoints, points: [[180.0, 0.0], [240.0, 0.0]], speed: 0.8}}}
  - {prefix: f, target: {path: {type: waypoints, points: [[200.0, -32.0], [200.0, 40.0]], speed: 0.8}}}
  - {prefix: g, target: {path: {type: waypoints, points: [[280.0, 0.0], [340.0, 0.0]], speed: 0.8}}}
  - {prefix: h, target: {path: {type: waypoints, points: [[300.0, -32.0], [300.0, 40.0]], speed: 0.8}}}
