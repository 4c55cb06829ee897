# HSR grasping (SPEC 7): six object poses on furniture, partly out of the arm's reach from the start pose, obstacles
# around. One primitive (an approach arc from the start hand pose, lifting 8 cm at mid-path) learned from a demo to
# object 1 and generalised to all six. Positions in base_link of the robot at its start pose [m].
name: hsr_grasping
description: >
  HSR grasping (thesis): six objects on a table, a shelf, a low cabinet and a bin, some beyond the arm's reach so
  that the base has to move among the furniture; the obstacle-aware split (baseline) against the QP.
robot: hsr
scene: scenes/hsr_grasping.yaml
simulation:
  dt: 0.01
  pseudo_velocity: {latency_ticks: 2, quantum: 0.0005}
  slip: {multiplicative: 0.03, additive: [0.003, 0.003, 0.005]}
  odometry: measured
start:
  base: [0.0, 0.0, 0.0]
  arm: [0.3, -1.0, 0.0, -0.57, 0.0]   # hand forward and level at (0.575, 0.078, 0.81), above the counter's top (0.6 m)
primitives:
  - name: approach
    demo: {shape: parabola, end: [0.85, 0.10, 0.74], bulge: [0.0, 0.0, 0.08], duration: 4.0, dt: 0.01,
           shake: 0.001, seed: 41}
    # robust formulation: goals 3-5 lie across the robot from the demo's goal; the classic form scales the
    # forcing by (g - y0) / (g_demo - y0), up to 40x in y here, and sends the hand into the furniture
    # duration 1.5: the robust form's phase (alpha_x = ln 100) has decayed to 1 % at t = 1 but its forcing, scaled
    # up for the goals across the robot, still holds the path 10-26 mm short of goals 2-5 there; by 1.5 the planned
    # path ends within 2.9 mm of every goal (measured; the classic form diverges past t = 1, so the others keep 1)
    dmp: {n_bfs: 50, tau: 1.0, dt: 0.01, formulation: robust, duration: 1.5}
    goals:                    # objects 0.12-0.14 m above their support (SPEC 7 gives none: wbqp's choice)
      - [0.85, 0.10, 0.74]    # 1 counter, within reach
      - [1.00, -0.25, 0.74]   # 2 counter, far side: the base must approach the counter
      - [0.10, 0.98, 1.05]    # 3 on top of the shelf to the left (0.15 m above it: the forearm clears its edge)
      - [0.20, -0.85, 0.52]   # 4 low cabinet to the right, low, past the chair leg
      - [0.65, 0.65, 0.50]    # 5 on the bin
      - [0.77, 0.35, 0.74]    # 6 counter, near corner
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
  goal_tolerance: 0.01
  safety_distance: 0.05
  stall_time: 3.0        # end a run whose tool moved < 1 mm in 3 s (stuck): it counts as a failure
controllers: [baseline, qp]
compare:
  trials: 5
  seed: 0
