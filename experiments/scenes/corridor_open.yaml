# The open twin of corridor.yaml (issue 27): the same obstacles without the room around them, so most beams of
# the base lasers return nothing within range (REP 117: +inf, free space), as in a hall or outdoors.
# A corridor 0.70 m wide (inner faces at y = +-0.35) from x = 0.6 to 2.6 m ahead of the robot's start (issue 19):
# TIAGo's 0.54 m base keeps 8 cm on each side. World frame = base_link of the robot at its start.
obstacles:
  - {type: box, name: wall_left, center: [1.6, 0.4, 0.6], size: [2.0, 0.1, 1.2]}
  - {type: box, name: wall_right, center: [1.6, -0.4, 0.6], size: [2.0, 0.1, 1.2]}
