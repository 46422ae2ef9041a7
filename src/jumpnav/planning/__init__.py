"""Planning: A* global planner on the occupancy grid, waypoint selection, local planner (QP)."""
