# The parabola of youbot_whole_body.yaml (same scene, demonstration, DMP, goals, executor) WITHOUT base slip: the
# control case for the slip observation (SPEC 7, issue 5). Positions in base_link of the robot at its start pose [m].
name: youbot_whole_body_noslip
robot: youbot
# The controlled point: the fingertip TCP (0.079 m beyond gripper_palm_link, ROBOT_FACTS 1.3). The thesis's
# positions are not all reachable by the palm (parabola 1 g5 misses by 4.5 mm); its DH tool point lies 0.088 m
# beyond the palm, so its positions are those of a point near the fingertips.
tool_frame: gripper_tcp
scene: scenes/youbot_whole_body.yaml
simulation:
  dt: 0.01
  # No base slip: truth and odometry stay equal (the control case of youbot_whole_body.yaml).
  slip: {multiplicative: 0.0, additive: 0.0}
  odometry: measured
start:
  base: [0.0, 0.0, 0.0]
  base_locked: false
  tool_position: [0.423, -0.173, 0.110]          # SPEC 7, whole-body parabola, initial position
  arm_seed: [2.95, 2.2, -1.5, 2.2, 2.923]
primitives:
  - name: parabola
    demo: {shape: parabola, end: [0.229, 0.206, 0.062], bulge: [0.08, 0.0, 0.0], duration: 6.0, dt: 0.01,
           shake: 0.001, seed: 11}
    # n_bfs 500 as in the thesis; tau 1 instead of 10 (see youbot_arm_only.yaml: tau 10 at dt 0.01 diverges).
    dmp: {n_bfs: 500, tau: 1.0, dt: 0.01, formulation: classic}
    goals:                # SPEC 7, whole-body parabola, g1..g5
      - [0.229, 0.206, 0.062]
      - [0.439, 0.358, 0.062]
      - [0.492, 0.446, 0.062]
      - [0.535, 0.412, 0.062]
      - [0.639, 0.510, 0.062]
executor:
  type: path_follower
  k_ff: 60
  k_fb: 10
  speed_cap: 0.05
  waypoint_tolerance: 0.005
  goal_tolerance: 0.001
  # the QP follows the path by its closest point (issue 27): the thesis's follower, which the baseline keeps,
  # holds still behind a waypoint it cannot reach exactly
  by_controller:
    qp: {type: path_progress, k_fb: 10, speed_cap: 0.05, lookahead: 0.01, goal_tolerance: 0.001}
run:
  max_time: 40.0
  goal_tolerance: 0.005   # issue 5: final error <= 5 mm without slip
  safety_distance: 0.05
controllers: [baseline, qp]
