# An inside corner: a wall across the way 1.3 m ahead and one along the right side at y = -0.65 m, meeting at
# (1.3, -0.65); the scene tests' goals lie in the corner. World frame = base_link of the robot at its start.
# Open space (issue 27): no room around it, so most beams of the base lasers return nothing within range (REP
# 117: +inf, free space). Until then a room closed it so that every beam ended on a wall, only for the scan
# check of issue 18, which took no return for a fault.
obstacles:
  - {type: box, name: wall_front, center: [1.35, 0.0, 0.6], size: [0.1, 3.0, 1.2]}
  - {type: box, name: wall_right, center: [0.35, -0.7, 0.6], size: [2.0, 0.1, 1.2]}
