# An inside corner: a wall across the way 1.3 m ahead and one along the right side at y = -0.65 m, meeting at
# (1.3, -0.65); the scene tests' goals lie in the corner. World frame = base_link of the robot at its start.
obstacles:
  - {type: box, name: wall_front, center: [1.35, 0.0, 0.6], size: [0.1, 3.0, 1.2]}
  - {type: box, name: wall_right, center: [0.35, -0.7, 0.6], size: [2.0, 0.1, 1.2]}
  # the room around it (x from -1.5 to 3.5 m, y from -2.5 to 2.5 m): every beam of the base lasers ends on a wall
  # (so that the scan check of issue 18 passed; corner_open.yaml is the same scene without it, issue 27)
  - {type: box, name: room_front, center: [3.55, 0.0, 0.6], size: [0.1, 5.1, 1.2]}
  - {type: box, name: room_back, center: [-1.55, 0.0, 0.6], size: [0.1, 5.1, 1.2]}
  - {type: box, name: room_left, center: [1.0, 2.55, 0.6], size: [5.2, 0.1, 1.2]}
  - {type: box, name: room_right, center: [1.0, -2.55, 0.6], size: [5.2, 0.1, 1.2]}
