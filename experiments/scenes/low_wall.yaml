# A low wall, 0.25 m high, 0.9 m ahead of the robot's start (issue 19): the scene tests' goals lie behind and above
# it, so the arm reaches over while the base stops short. Every base laser here scans below 0.2 m and sees it.
# World frame = base_link of the robot at its start.
obstacles:
  - {type: box, name: low_wall, center: [0.9, 0.0, 0.125], size: [0.1, 2.0, 0.25]}
  # the room around it (x from -1.5 to 3.5 m, y from -2.5 to 2.5 m): every beam of the base lasers ends on a wall
  # (so that the scan check of issue 18 passed; low_wall_open.yaml is the same scene without it, issue 27)
  - {type: box, name: room_front, center: [3.55, 0.0, 0.6], size: [0.1, 5.1, 1.2]}
  - {type: box, name: room_back, center: [-1.55, 0.0, 0.6], size: [0.1, 5.1, 1.2]}
  - {type: box, name: room_left, center: [1.0, 2.55, 0.6], size: [5.2, 0.1, 1.2]}
  - {type: box, name: room_right, center: [1.0, -2.55, 0.6], size: [5.2, 0.1, 1.2]}
