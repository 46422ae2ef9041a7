# A known world for the mapping benchmark: boxes of several heights beside the path (all
# lower than the camera can see over from a distance) and a window on the path.
name: mapping-check
bounds: [0.0, 0.0, 8.0, 4.0]
start: [0.5, 2.0, 0.0]
goal: [7.5, 2.0]
obstacles:
  - box: {center: [2.0, 1.0], size: [0.40, 0.40, 0.10]}
  - box: {center: [2.6, 3.0], size: [0.50, 0.30, 0.25], yaw: 0.5}
  - box: {center: [3.6, 1.1], size: [0.30, 0.60, 0.45]}
  - box: {center: [5.8, 3.0], size: [0.60, 0.40, 0.35]}
  - window: {center: [4.6, 2.0], yaw: 0.0, width: 0.70, sill: 0.13, head: 0.60, depth: 0.05}
