# youBot arm-only repetition, parabola 1 (SPEC 7; thesis: n_bfs 50, tau 10, dt 0.01, 10 trials per goal).
# Positions in base_link of the robot at its start pose [m].
name: youbot_arm_only
robot: youbot
# The controlled point: the fingertip TCP (0.079 m beyond gripper_palm_link, ROBOT_FACTS 1.3). The thesis's
# positions are not all reachable by the palm (parabola 1 g5 misses by 4.5 mm); its DH tool point lies 0.088 m
# beyond the palm, so its positions are those of a point near the fingertips.
tool_frame: gripper_tcp
scene: null
simulation:
  dt: 0.01                # control period [s] (the DMP's dt in the thesis)
start:
  base: [0.0, 0.0, 0.0]
  base_locked: true       # arm only
  tool_position: [0.522, -0.058, 0.042]          # parabola 1 initial position (SPEC 7)
  arm_seed: [2.95, 2.2, -1.5, 2.2, 2.923]         # elbow-up reaching pose; the IK keeps the arm near it (s_min 0.14)
primitives:
  - name: parabola1
    # Synthesised demonstration (the thesis's demos are not public): a parabola from the start to goal 1 bulging
    # 4 cm forward (+x) at mid-path, 4 s long.
    demo: {shape: parabola, end: [0.537, 0.161, 0.044], bulge: [0.04, 0.0, 0.0], duration: 4.0, dt: 0.01}
    # n_bfs 50 as in the thesis. tau: the thesis's tau 10 with dt 0.01 makes the classic Euler rollout diverge
    # (tau dt = 0.1; measured: 60 m off the goal), so wbqp uses tau 1 (tau dt = 0.01, as for the thesis's
    # dt 0.001 rows); the path follower does not use the rollout's timing.
    dmp: {n_bfs: 50, tau: 1.0, dt: 0.01, formulation: classic}
    goals:                # SPEC 7, parabola 1, g1..g5
      - [0.537, 0.161, 0.044]
      - [0.508, 0.161, 0.044]
      - [0.538, 0.131, 0.044]
      - [0.508, 0.181, 0.044]
      - [0.568, 0.141, 0.044]
executor:
  type: path_follower     # the thesis's follower (SPEC 4.3)
  k_ff: 60                # SPEC 4.3, youBot
  k_fb: 10                # SPEC 4.3, youBot
  speed_cap: 0.05         # end-effector speed cap [m/s] (SPEC 4.2)
  waypoint_tolerance: 0.005   # advance when within 5 mm of p[i+1] (wbqp's choice; the thesis gives none)
  goal_tolerance: 0.001   # stop within 1 mm of the last waypoint
  # the QP follows the path by its closest point (issue 27): the thesis's follower, which the baseline keeps,
  # holds still behind a waypoint it cannot reach exactly
  by_controller:
    qp: {type: path_progress, k_fb: 10, speed_cap: 0.05, lookahead: 0.01, goal_tolerance: 0.001}
run:
  max_time: 40.0
  goal_tolerance: 0.005   # success: final error <= 5 mm (issue 5)
controllers: [baseline, controllers/youbot_arm/qp.yaml]   # the QP without base variables (base locked)
