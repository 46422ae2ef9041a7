# A small world for quick tests: one window straight ahead and a low box beside the path.
name: window-ahead
bounds: [0.0, 0.0, 4.0, 2.0]
start: [0.5, 1.0, 0.0]
goal: [3.5, 1.0]
obstacles:
  - window:
      center: [2.0, 1.0]
      yaw: 0.0
      width: 0.70
      sill: 0.13
      head: 0.60
      depth: 0.05
  - box:
      center: [1.4, 0.45]
      size: [0.30, 0.30, 0.20]
