# youBot whole body (SPEC 7): goals outside the arm's workspace, so the base has to move; thesis: n_bfs 500,
# tau 10, dt 0.01, 10 trials, base slip on. Three primitives (parabola, square waves 1 and 2) and the robust-DMP
# re-run of square wave 1. Positions in base_link of the robot at its start pose [m].
# `wbqp run` runs one (primitive, goal); `wbqp compare` runs them all (section `compare` below).
name: youbot_whole_body
description: >
  youBot whole-body motion (thesis section "whole body"): a parabola and two square waves learned from one
  synthetic demonstration each and generalised to five goals, most outside the arm's workspace, followed by the
  thesis's path follower under base slip; the baseline (linear split on s_min + WDLS) against the task-priority QP.
robot: youbot
# The controlled point: the fingertip TCP (0.079 m beyond gripper_palm_link, ROBOT_FACTS 1.3). The thesis's
# positions are not all reachable by the palm; its DH tool point lies 0.088 m beyond the palm.
tool_frame: gripper_tcp
scene: scenes/youbot_whole_body.yaml
simulation:
  dt: 0.01
  # Base slip (the thesis reports it, without numbers): 5 % multiplicative and 5 mm/s, 0.01 rad/s additive noise on
  # the realised base velocity; odometry integrates the wheels' motion before slip, so the belief drifts.
  # `wbqp compare --no-slip` switches it off.
  slip: {multiplicative: 0.05, additive: [0.005, 0.005, 0.01]}
  odometry: measured
start:
  base: [0.0, 0.0, 0.0]
  base_locked: false
  tool_position: [0.423, -0.173, 0.110]          # SPEC 7, whole-body parabola, initial position
  arm_seed: [2.95, 2.2, -1.5, 2.2, 2.923]
primitives:
  - name: parabola
    # Synthetic demo from the start to g1, bulging 8 cm forward (+x) at mid-path, 6 s, 1 mm hand shake.
    demo: {shape: parabola, end: [0.229, 0.206, 0.062], bulge: [0.08, 0.0, 0.0], duration: 6.0, dt: 0.01,
           shake: 0.001, seed: 11}
    # n_bfs 500 as in the thesis; tau 1 instead of 10 (tau 10 at dt 0.01 makes the classic Euler rollout diverge,
    # docs/experiment.md).
    dmp: {n_bfs: 500, tau: 1.0, dt: 0.01, formulation: classic}
    goals:                # SPEC 7, whole-body parabola, g1..g5
      - [0.229, 0.206, 0.062]
      - [0.439, 0.358, 0.062]
      - [0.492, 0.446, 0.062]
      - [0.535, 0.412, 0.062]
      - [0.639, 0.510, 0.062]
  - name: square_wave_1
    start: [0.45, -0.116, 0.11]                  # SPEC 7, square wave 1, initial position
    # X-Y plane, z constant: travel along y to g1 with two periods of a 4 cm square wave in x.
    demo: {shape: square_wave, end: [0.394, 0.374, 0.11], amplitude: 0.04, periods: 2, normal: [1.0, 0.0, 0.0],
           duration: 8.0, dt: 0.01, shake: 0.001, seed: 12}
    dmp: {n_bfs: 500, tau: 1.0, dt: 0.01, formulation: classic}
    goals:                # SPEC 7, square wave 1, g1..g5 (g4: zero goal separation in x)
      - [0.394, 0.374, 0.11]
      - [0.416, 0.392, 0.11]
      - [0.387, 0.493, 0.11]
      - [0.445, 0.341, 0.11]
      - [0.342, 0.540, 0.11]
  - name: square_wave_1_robust
    start: [0.45, -0.116, 0.11]
    demo: {shape: square_wave, end: [0.394, 0.374, 0.11], amplitude: 0.04, periods: 2, normal: [1.0, 0.0, 0.0],
           duration: 8.0, dt: 0.01, shake: 0.001, seed: 12}
    # The same demonstration and goals learned with the robust formulation (SPEC 2.2): forcing not scaled by g - y0.
    dmp: {n_bfs: 500, tau: 1.0, dt: 0.01, formulation: robust}
    goals:
      - [0.394, 0.374, 0.11]
      - [0.416, 0.392, 0.11]
      - [0.387, 0.493, 0.11]
      - [0.445, 0.341, 0.11]
      - [0.342, 0.540, 0.11]
  - name: square_wave_2
    # SPEC 7 names a second square wave without numbers: wbqp's choice, a longer travel (0.6 m along y) with three
    # periods of a 3 cm wave, starting lower and further left.
    start: [0.40, -0.20, 0.08]
    demo: {shape: square_wave, end: [0.35, 0.40, 0.08], amplitude: 0.03, periods: 3, normal: [1.0, 0.0, 0.0],
           duration: 9.0, dt: 0.01, shake: 0.001, seed: 13}
    dmp: {n_bfs: 500, tau: 1.0, dt: 0.01, formulation: classic}
    goals:
      - [0.35, 0.40, 0.08]
      - [0.40, 0.45, 0.08]
      - [0.30, 0.50, 0.08]
      - [0.45, 0.38, 0.08]
      - [0.35, 0.60, 0.08]
executor:
  type: path_follower     # the thesis's follower (SPEC 4.3)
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
  max_time: 40.0          # the longest planned path is ~1.1 m at <= 0.05 m/s
  goal_tolerance: 0.01    # success: true final error <= 10 mm (slip moves the truth away from the belief)
  safety_distance: 0.05
  stall_time: 3.0        # end a run whose tool moved < 1 mm in 3 s (stuck): it counts as a failure
controllers: [baseline, qp]
compare:
  # The thesis ran 10 trials; 3 (120 runs) keep the README's main command (this file, default options, 2 workers)
  # short: the README gives its measured time. `--trials 10` reproduces the thesis's count (400 runs).
  trials: 3
  seed: 0
  notes:
    square_wave_1:
      4: "zero goal separation in x (g - y0 = -0.005 m vs -0.056 m in the demo): the thesis's classic DMP cannot take off in x, the square wave flattens"
    square_wave_1_robust:
      4: "the same goal with the robust DMP"
  variants:
    square_wave_1_robust: square_wave_1
