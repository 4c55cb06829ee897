# youBot arm-only repetition (SPEC 7; thesis: base fixed, n_bfs 50, tau 10, dt 0.01, 10 trials per goal): three
# parabolas, a step in the Y-Z plane and a square wave in the X-Y plane, each learned from one synthetic
# demonstration and generalised to five goals; plus robust-DMP re-runs of the two cases where the thesis's classic
# DMP misbehaves (parabola 3 goal 2 mirrors, step goal 2 swaps weights). Positions in base_link [m].
name: youbot_arm_repetition
description: >
  youBot arm-only repetition (thesis "repeatability" experiments): base locked, every shape generalised to five
  goals; the baseline (WDLS, the split inactive with the base locked) against the QP (joint limits as hard
  constraints). Without base slip the only noise is the simulated sensor noise, so trials repeat closely.
robot: youbot
tool_frame: gripper_tcp   # see youbot_whole_body.yaml
scene: scenes/open_room.yaml
simulation:
  dt: 0.01
start:
  base: [0.0, 0.0, 0.0]
  base_locked: true       # arm only
  tool_position: [0.522, -0.058, 0.042]          # parabola 1 initial position (SPEC 7)
  arm_seed: [2.95, 2.2, -1.5, 2.2, 2.923]
primitives:
  - name: parabola_1
    # demo to g1 bulging 4 cm forward (+x), recorded end to end: rendered as a synthetic ArUco video (640 x 400
    # camera 1.3 m in front of the base) and recorded back by wbqp.record (detection, PnP, Savitzky-Golay), so the
    # DMP learns what the recorder measured; n_bfs 50; tau 1 (tau 10 at dt 0.01 diverges, docs/experiment.md)
    demo: {shape: parabola, end: [0.537, 0.161, 0.044], bulge: [0.04, 0.0, 0.0], duration: 4.0, dt: 0.01,
           shake: 0.0005, seed: 21, recorded: true}
    dmp: {n_bfs: 50, tau: 1.0, dt: 0.01, formulation: classic}
    goals:
      - [0.537, 0.161, 0.044]
      - [0.508, 0.161, 0.044]
      - [0.538, 0.131, 0.044]
      - [0.508, 0.181, 0.044]
      - [0.568, 0.141, 0.044]
  - name: parabola_2
    start: [0.456, -0.234, 0.121]
    demo: {shape: parabola, end: [0.496, 0.100, 0.089], bulge: [0.0, 0.0, 0.04], duration: 4.0, dt: 0.01,
           shake: 0.0005, seed: 22}
    dmp: {n_bfs: 50, tau: 1.0, dt: 0.01, formulation: classic}
    goals:
      - [0.496, 0.100, 0.089]
      - [0.476, 0.119, 0.058]
      - [0.451, 0.149, 0.043]
      - [0.493, 0.179, 0.074]
      - [0.493, 0.228, 0.089]
  - name: parabola_3
    start: [0.446, 0.230, 0.063]
    demo: {shape: parabola, end: [0.470, 0.023, 0.074], bulge: [0.04, 0.0, 0.0], duration: 4.0, dt: 0.01,
           shake: 0.0005, seed: 23}
    dmp: {n_bfs: 50, tau: 1.0, dt: 0.01, formulation: classic}
    goals:                # g2 flips the sign of g - y0 in x (the mirroring case)
      - [0.470, 0.023, 0.074]
      - [0.434, 0.023, 0.074]
      - [0.470, 0.003, 0.074]
      - [0.470, 0.023, 0.092]
      - [0.488, 0.023, 0.068]
  - name: parabola_3_robust
    start: [0.446, 0.230, 0.063]
    demo: {shape: parabola, end: [0.470, 0.023, 0.074], bulge: [0.04, 0.0, 0.0], duration: 4.0, dt: 0.01,
           shake: 0.0005, seed: 23}
    dmp: {n_bfs: 50, tau: 1.0, dt: 0.01, formulation: robust}
    goals:
      - [0.470, 0.023, 0.074]
      - [0.434, 0.023, 0.074]
      - [0.470, 0.003, 0.074]
      - [0.470, 0.023, 0.092]
      - [0.488, 0.023, 0.068]
  - name: step
    start: [0.5, -0.137, 0.05]
    # Y-Z plane: travel along y, a smooth 7.9 cm step up in z at mid-travel; x constant (g - y0 = 0 in x: the
    # classic form adds 1e-4 to g, SPEC 2.1).
    demo: {shape: step, end: [0.500, 0.172, 0.129], axis: 1, duration: 4.0, dt: 0.01, shake: 0.0005, seed: 24}
    dmp: {n_bfs: 50, tau: 1.0, dt: 0.01, formulation: classic}
    goals:                # g2 [0.561, 0.000, 0.129]: the thesis made it by swapping the x and y weights; here the
      - [0.500, 0.172, 0.129]     # same primitive is sent there (x now has a goal separation the demo never had)
      - [0.561, 0.000, 0.129]
      - [0.500, 0.172, 0.153]
      - [0.500, 0.204, 0.145]
      - [0.500, 0.118, 0.089]
  - name: step_robust
    start: [0.5, -0.137, 0.05]
    demo: {shape: step, end: [0.500, 0.172, 0.129], axis: 1, duration: 4.0, dt: 0.01, shake: 0.0005, seed: 24}
    dmp: {n_bfs: 50, tau: 1.0, dt: 0.01, formulation: robust}
    goals:
      - [0.500, 0.172, 0.129]
      - [0.561, 0.000, 0.129]
      - [0.500, 0.172, 0.153]
      - [0.500, 0.204, 0.145]
      - [0.500, 0.118, 0.089]
  - name: square_wave
    # SPEC 7 gives no positions for the arm-only square wave (X-Y plane, z constant, n_bfs 500): wbqp's choice,
    # 0.25 m along y with two periods of a 2.5 cm wave in x, inside the arm's workspace.
    start: [0.46, -0.10, 0.08]
    demo: {shape: square_wave, end: [0.46, 0.15, 0.08], amplitude: 0.025, periods: 2, normal: [1.0, 0.0, 0.0],
           duration: 6.0, dt: 0.01, shake: 0.0005, seed: 25}
    dmp: {n_bfs: 500, tau: 1.0, dt: 0.01, formulation: classic}
    goals:
      - [0.46, 0.15, 0.08]
      - [0.48, 0.15, 0.08]
      - [0.44, 0.17, 0.08]
      - [0.46, 0.12, 0.10]
      - [0.50, 0.13, 0.07]
  - name: square_wave_robust
    start: [0.46, -0.10, 0.08]
    demo: {shape: square_wave, end: [0.46, 0.15, 0.08], amplitude: 0.025, periods: 2, normal: [1.0, 0.0, 0.0],
           duration: 6.0, dt: 0.01, shake: 0.0005, seed: 25}
    # robust re-run: the demo has no x separation (start and end x equal), so the classic form divides the x forcing
    # by 1e-4 and multiplies it by the new goal's x separation (2 cm at g2: 200x the hand shake)
    dmp: {n_bfs: 500, tau: 1.0, dt: 0.01, formulation: robust}
    goals:
      - [0.46, 0.15, 0.08]
      - [0.48, 0.15, 0.08]
      - [0.44, 0.17, 0.08]
      - [0.46, 0.12, 0.10]
      - [0.50, 0.13, 0.07]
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
  max_time: 25.0
  goal_tolerance: 0.005   # success: final error <= 5 mm
  safety_distance: 0.05
  stall_time: 3.0        # end a run whose tool moved < 1 mm in 3 s (stuck): it counts as a failure
controllers: [baseline, controllers/youbot_arm/qp.yaml]   # the QP without base variables (base locked)
compare:
  trials: 10
  seed: 0
  notes:
    parabola_3:
      2: "g - y0 changes sign in x: the thesis's classic DMP mirrors the shape in x"
    square_wave:
      2: "the demo has no x separation: the classic DMP scales its x forcing by (g - y0) / 1e-4 (SPEC 2.1), the path leaves the workspace"
      3: "as goal 2"
      5: "as goal 2"
    step:
      2: "the thesis obtained this goal by swapping the x and y weights; the demo has no x separation, so the classic DMP scales the x forcing by 0.061 / 1e-4"
  variants:
    parabola_3_robust: parabola_3
    step_robust: step
    square_wave_robust: square_wave
