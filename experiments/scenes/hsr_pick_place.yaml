# HSR pick and place (SPEC 7): an object on a low table in front of the robot, and a 0.78 m table to its left where
# the object is placed. The low table restricts the base: its top (0.40 m) is above the base laser's plane
# (0.184 m), so the laser sees only its legs, two of which stand in the base's forward corridor (y = +-0.17 m).
# World = base_link of the HSR at its start pose (floor z = 0).
obstacles:
  - {type: table, name: low_table, center: [0.80, 0.0], size: [0.4, 0.4], height: 0.40, leg_radius: 0.03}
  - {type: table, name: high_table, center: [0.35, 1.05], size: [0.8, 0.5], height: 0.78, leg_radius: 0.025}
  - {type: box, name: wall_front, center: [1.6, 0.0, 0.6], size: [0.1, 4.0, 1.2]}
  - {type: box, name: wall_left, center: [0.0, 1.9, 0.6], size: [3.2, 0.1, 1.2]}
