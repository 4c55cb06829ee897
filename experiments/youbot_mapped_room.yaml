# youBot in a mapped room (issue 23): base slip as in youbot_whole_body, and the controller localises against the
# room's map (scan-to-map matching fused with odometry, wbqp.scan.localiser) instead of trusting odometry. The
# goals lie 1.0, 1.5 and 2.5 m from the start tool position, so the base travels and its odometry drifts.
# `wbqp compare experiments/youbot_mapped_room.yaml --no-localisation` runs the same on odometry alone.
# Positions in base_link of the robot at its start pose [m].
name: youbot_mapped_room
description: >
  youBot whole-body motion in a 6 x 5 m room (walls, a pillar, two boxes) under base slip, localised against the
  room's map: a line learned from one synthetic demonstration with the robust DMP and generalised to goals 1.0 to
  2.5 m away; the baseline (linear split on s_min + WDLS) against the task-priority QP.
robot: youbot
tool_frame: gripper_tcp
scene: scenes/mapped_room.yaml
simulation:
  dt: 0.01
  slip: {multiplicative: 0.05, additive: [0.005, 0.005, 0.01]}   # as youbot_whole_body
  odometry: measured
  laser: {noise: 0.01}    # 1 cm range noise (the robot YAML's laser is noiseless)
localisation:
  enabled: true           # the map: the scene cut at the scanner's height, 0.02 m cells
start:
  base: [-2.2, -1.9, 0.0]  # the room's south-west corner, facing east
  base_locked: false
  tool_position: [0.45, -0.116, 0.11]
  arm_seed: [2.95, 2.2, -1.5, 2.2, 2.923]
primitives:
  - name: line_robust
    # A 0.5 m move to the left (the youBot's base is omnidirectional) with a 3 cm bow forward, 6 s, 1 mm hand
    # shake; the robust formulation (SPEC 2.2) keeps the bow's size at every goal.
    demo: {shape: parabola, end: [0.45, 0.384, 0.11], bulge: [0.03, 0.0, 0.0], duration: 6.0, dt: 0.01,
           shake: 0.001, seed: 21}
    dmp: {n_bfs: 100, tau: 1.0, dt: 0.01, formulation: robust, duration: 2.0}   # the rollout converges to the goal (0.4 mm at 2.5 m; 46 mm at duration 1)
    goals:
      - [0.45, 0.884, 0.11]    # 1.0 m
      - [0.55, 1.381, 0.11]    # 1.5 m
      - [0.40, 2.384, 0.11]    # 2.5 m
executor:
  type: path_follower     # the thesis's follower (SPEC 4.3)
  k_ff: 60
  k_fb: 10
  speed_cap: 0.05
  waypoint_tolerance: 0.005
  goal_tolerance: 0.001
  by_controller:
    qp: {type: path_progress, k_fb: 10, speed_cap: 0.05, lookahead: 0.01, goal_tolerance: 0.001}
run:
  max_time: 90.0          # the longest path is ~2.5 m at <= 0.05 m/s
  goal_tolerance: 0.01
  safety_distance: 0.05
  stall_time: 3.0
controllers: [baseline, qp]
compare:
  trials: 3
  seed: 0
