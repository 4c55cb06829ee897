# A low wall, 0.25 m high, 0.9 m ahead of the robot's start (issue 19): the scene tests' goals lie behind and above
# it, so the arm reaches over while the base stops short. Every base laser here scans below 0.2 m and sees it.
# World frame = base_link of the robot at its start.
# Open space (issue 27): no room around it, so most beams of the base lasers return nothing within range (REP
# 117: +inf, free space). Until then a room closed it so that every beam ended on a wall, only for the scan
# check of issue 18, which took no return for a fault.
obstacles:
  - {type: box, name: low_wall, center: [0.9, 0.0, 0.125], size: [0.1, 2.0, 0.25]}
