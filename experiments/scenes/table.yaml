# An isolated table in open space (issue 27): a 0.6 x 0.6 m table, its top at 0.40 m, 1.2 m ahead of the robot's
# start, nothing else within the lasers' range. The base lasers (youBot 0.05 m, HSR 0.18 m, TIAGo 0.09 m above the
# floor) see only its four legs; the scene tests' goals lie 10-20 cm above the top, just past its near edge, so the
# base drives up to the legs and the arm reaches over the top. World frame = base_link of the robot at its start.
obstacles:
  - {type: table, name: table, center: [1.2, 0.0], size: [0.6, 0.6], height: 0.40, leg_radius: 0.025}
