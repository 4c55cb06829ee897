# A 0.9 m doorway in a wall 0.8 m ahead of the robot's start (issue 19's first scene kind); the goals of the scene
# tests lie beyond it, so the base has to drive through. World frame = base_link of the robot at its start.
# Open space (issue 27): no room around it, so most beams of the base lasers return nothing within range (REP
# 117: +inf, free space). Until then a room closed it so that every beam ended on a wall, only for the scan
# check of issue 18, which took no return for a fault.
obstacles:
  - {type: box, name: wall_left, center: [0.8, 1.45, 0.6], size: [0.1, 2.0, 1.2]}
  - {type: box, name: wall_right, center: [0.8, -1.45, 0.6], size: [0.1, 2.0, 1.2]}
