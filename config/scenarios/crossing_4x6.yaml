# Four formations of six in one airspace (docs/running.md, "Several formations"): each
# films its own target (the mixing law, 6 m sides, 7 m above flat ground); the four
# targets fly straight lines at 0.8 m/s that cross at the origin, 15 s apart (at 20, 35,
# 50 and 65 s), so the rings fly through each other there. Every UAV avoids the UAVs of
# the other formations as well as its own. The last crossing is over 35 s before the end:
# the rings have closed again for the bearing gap's last 20 s.
duration: 100.0
seed: 0
formation: {size: 6, side: 6.0, altitude: 7.0}   # every formation's, unless it says
target: {height: 3.0}
follower: {file: mixing.yaml}
terrain: {type: flat}
camera: {noise_px: 0.0, rate: 30.0}
tracker: {constraints: medium}
formations:                                      # the UAVs: a/uav1 .. a/uav6, b/uav1, ..
  - {prefix: a, target: {path: {type: waypoints, points: [[-16.0, 0.0], [60.0, 0.0]], speed: 0.8}}}
  - {prefix: b, target: {path: {type: waypoints, points: [[0.0, -28.0], [0.0, 60.0]], speed: 0.8}}}
  - {prefix: c, target: {path: {type: waypoints, points: [[28.28, 28.28], [-40.0, -40.0]], speed: 0.8}}}
  - {prefix: d, target: {path: {type: waypoints, points: [[-36.77, 36.77], [40.0, -40.0]], speed: 0.8}}}
