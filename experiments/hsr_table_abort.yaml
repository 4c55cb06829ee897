# HSR reaching over a table in front of it (SPEC 7: "a table in front of the robot restricting the base"): the goal
# lies beyond the arm's reach, so the base must drive towards the table, whose legs the base laser sees. The
# obstacle-aware split (baseline_hsr.yaml) hands the motion from the base to the arm as the legs come closer and
# declares the motion impossible when m_cap + b_cap < 0.05. Positions in base_link at the start pose [m].
name: hsr_table_abort
robot: hsr
scene:
  obstacles:
    # a 0.4 x 0.4 m table, 0.45 m high: its top is above the scan plane (0.184 m), only the legs are seen; the
    # front legs stand at x = 0.68, y = +-0.17 (inside the base's forward corridor of +-0.23 m)
    - {type: table, name: table, center: [0.85, 0.0], size: [0.4, 0.4], height: 0.45, leg_radius: 0.03}
simulation:
  dt: 0.01
start:
  base: [0.0, 0.0, 0.0]
  tool_position: [0.45, 0.078, 0.60]   # hand forward, 15 cm above the table top
  arm_seed: reach
primitives:
  - name: reach_over_table
    demo: {shape: straight, end: [1.20, 0.078, 0.60], duration: 4.0, dt: 0.01}
    learn: false          # the straight line itself is the reference (no DMP needed to show the split)
    goals:
      - [1.20, 0.078, 0.60]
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
  max_time: 30.0
  goal_tolerance: 0.005
controllers: [baseline, qp]
