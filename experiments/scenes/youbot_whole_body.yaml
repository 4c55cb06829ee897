# youBot whole-body scene: the open room plus a box on the floor to the robot's left, beside the paths of the
# whole-body goals (y up to 0.54 m in base_link). The base has to pass it on its way to the far goals; the base
# scanner (0.05 m above the floor) sees it.
obstacles:
  - {type: box, name: wall_front, center: [2.0, 0.0, 0.5], size: [0.1, 3.5, 1.0]}
  - {type: box, name: wall_back, center: [-1.5, 0.0, 0.5], size: [0.1, 3.5, 1.0]}
  - {type: box, name: wall_left, center: [0.25, 1.75, 0.5], size: [3.6, 0.1, 1.0]}
  - {type: box, name: wall_right, center: [0.25, -1.75, 0.5], size: [3.6, 0.1, 1.0]}
  - {type: box, name: crate, center: [-0.45, 0.75, 0.15], size: [0.3, 0.3, 0.3]}
