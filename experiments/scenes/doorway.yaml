# A 0.9 m doorway in a wall 0.8 m ahead of the robot's start (issue 19's first scene kind); the goals of the scene
# tests lie beyond it, so the base has to drive through. World frame = base_link of the robot at its start.
obstacles:
  - {type: box, name: wall_left, center: [0.8, 1.45, 0.6], size: [0.1, 2.0, 1.2]}
  - {type: box, name: wall_right, center: [0.8, -1.45, 0.6], size: [0.1, 2.0, 1.2]}
  # the room around it (x from -1.5 to 3.5 m, y from -2.5 to 2.5 m): every beam of the base lasers ends on a wall
  # (so that the scan check of issue 18 passed; doorway_open.yaml is the same scene without it, issue 27)
  - {type: box, name: room_front, center: [3.55, 0.0, 0.6], size: [0.1, 5.1, 1.2]}
  - {type: box, name: room_back, center: [-1.55, 0.0, 0.6], size: [0.1, 5.1, 1.2]}
  - {type: box, name: room_left, center: [1.0, 2.55, 0.6], size: [5.2, 0.1, 1.2]}
  - {type: box, name: room_right, center: [1.0, -2.55, 0.6], size: [5.2, 0.1, 1.2]}
