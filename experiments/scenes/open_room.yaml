# An empty 4 m x 3.5 m room: walls only, far from every path of the youBot experiments. The base scanner sees the
# walls (so the obstacle constraints are exercised without being active) and the clearance metric is measured.
obstacles:
  - {type: box, name: wall_front, center: [2.0, 0.0, 0.5], size: [0.1, 3.5, 1.0]}
  - {type: box, name: wall_back, center: [-1.5, 0.0, 0.5], size: [0.1, 3.5, 1.0]}
  - {type: box, name: wall_left, center: [0.25, 1.75, 0.5], size: [3.6, 0.1, 1.0]}
  - {type: box, name: wall_right, center: [0.25, -1.75, 0.5], size: [3.6, 0.1, 1.0]}
