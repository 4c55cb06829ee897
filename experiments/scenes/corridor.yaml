# A corridor 0.70 m wide (inner faces at y = +-0.35) from x = 0.6 to 2.6 m ahead of the robot's start (issue 19):
# TIAGo's 0.54 m base keeps 8 cm on each side. World frame = base_link of the robot at its start.
# Open space (issue 27): no room around it, so most beams of the base lasers return nothing within range (REP
# 117: +inf, free space). Until then a room closed it so that every beam ended on a wall, only for the scan
# check of issue 18, which took no return for a fault.
obstacles:
  - {type: box, name: wall_left, center: [1.6, 0.4, 0.6], size: [2.0, 0.1, 1.2]}
  - {type: box, name: wall_right, center: [1.6, -0.4, 0.6], size: [2.0, 0.1, 1.2]}
