# Two formations of three in one airspace (the ROS modes' tests): their targets fly side by
# side along x, 14 m apart, so each ring hears the other's peer states (within the 17.5 m
# of docs/avoidance.md) without coming near it; b's ring is smaller and flies the exact law.
duration: 8.0
seed: 0
formation: {size: 3, side: 6.0, altitude: 7.0}
target: {height: 3.0}
follower: {file: mixing.yaml}
terrain: {type: flat}
formations:
  - {prefix: a, target: {path: {type: waypoints, points: [[0.0, 7.0], [40.0, 7.0]], speed: 0.8}}}
  - {prefix: b, side: 5.0, follower: {file: exact.yaml},
     target: {path: {type: waypoints, points: [[0.0, -7.0], [40.0, -7.0]], speed: 0.8}}}
