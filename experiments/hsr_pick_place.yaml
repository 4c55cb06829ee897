# HSR pick and place (SPEC 7; thesis: two primitives in sequence, n_bfs 50, tau 30, 13 trials, a table in front of
# the robot restricting the base). Part 1: a straight reach to the object on the low table; part 2: an inverted
# parabola (an arc over the chord) placing it on the 0.78 m table; part 2 starts at the end position and velocity
# of part 1. Positions in base_link of the robot at its start pose [m].
name: hsr_pick_place
description: >
  HSR pick and place (thesis): reach an object on a low table whose legs the base laser sees in front of the
  robot, then place it on a high table to the left; the obstacle-aware linear split (baseline) against the QP with
  base-obstacle velocity dampers, under base slip and the HSR's pseudo velocity control.
robot: hsr
scene: scenes/hsr_pick_place.yaml
simulation:
  dt: 0.01
  pseudo_velocity: {latency_ticks: 2, quantum: 0.0005}   # HSR-like velocity on a position loop (SPEC 6)
  slip: {multiplicative: 0.03, additive: [0.003, 0.003, 0.005]}
  odometry: measured
start:
  base: [0.0, 0.0, 0.0]
  tool_position: [0.45, 0.078, 0.60]   # hand forward, 0.2 m above the low table's top
  arm_seed: reach
primitives:
  - name: pick_place
    # part 1: straight reach to the object (5 cm above the low table's top), 4 s demo
    demo: {shape: straight, end: [0.75, 0.0, 0.45], duration: 4.0, dt: 0.01, shake: 0.001, seed: 31}
    # n_bfs 50 as in the thesis; tau 1 instead of 30 (tau 30 at dt 0.01 leaves 3 rollout steps and diverges)
    dmp: {n_bfs: 50, tau: 1.0, dt: 0.01, formulation: classic}
    via: [0.75, 0.0, 0.45]
    then:
      # part 2: inverted parabola to the high table, the arc rising 0.15 m above the chord (bulge -0.15 in z,
      # inverted), 6 s demo to goal 1
      demo: {shape: inverted_parabola, end: [0.35, 0.95, 0.88], bulge: [0.0, 0.0, -0.15], duration: 6.0,
             dt: 0.01, shake: 0.001, seed: 32}
    goals:                # place positions above the high table (SPEC 7 gives none: wbqp's choice)
      - [0.35, 0.95, 0.88]   # 10 cm above the top: neither controller avoids obstacles with the arm, so the
      - [0.20, 1.00, 0.88]   # references keep the arm's links clear of the table (at 5 cm the upper arm
      - [0.50, 0.92, 0.88]   # touched the top in 1 of 13 trials)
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
  max_time: 50.0
  goal_tolerance: 0.01
  safety_distance: 0.05
  stall_time: 3.0        # end a run whose tool moved < 1 mm in 3 s (stuck): it counts as a failure
controllers: [baseline, qp]
compare:
  trials: 13
  seed: 0
