# The room of the paper's experiment (Fig. 1/5-like): tall boxes to walk around, then a wall
# whose only opening is a window with a 0.13 m sill, then the goal.
name: paper-room
bounds: [0.0, 0.0, 10.0, 6.0]
start: [1.0, 3.0, 0.0]
goal: [9.0, 3.0]
payload_kg: 0.0
obstacles:
  - box:                          # blocks the straight line: walk around it
      center: [3.0, 3.0]
      size: [0.5, 1.4, 0.80]
  - box:
      center: [4.2, 1.0]
      size: [0.6, 0.6, 0.60]
      yaw: 0.4
  - box:
      center: [4.4, 5.0]
      size: [0.8, 0.5, 0.70]
  - box:                          # wall, south of the window
      center: [6.0, 1.3]
      size: [0.10, 2.6, 1.0]
  - box:                          # wall, north of the window
      center: [6.0, 4.7]
      size: [0.10, 2.6, 1.0]
  - window:                       # the only way through the wall
      center: [6.0, 3.0]
      yaw: 0.0
      width: 0.70
      sill: 0.13
      head: 0.60
      depth: 0.05
      height: 1.00
      post: 0.05
  - box:
      center: [8.0, 1.8]
      size: [0.5, 0.5, 0.50]
