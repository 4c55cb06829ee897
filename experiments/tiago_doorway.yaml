# TIAGo through a doorway (issue 19): the built-in `tiago` (example-robot-data's URDF on a planar base) with its
# default controllers (wbqp/control/data/baseline_tiago.yaml, qp_tiago.yaml), a 0.9 m doorway 0.8 m ahead and the
# goal 1.8 m ahead, beyond it. Not an experiment of the thesis: the thesis never ran TIAGo. Positions in base_link of
# the robot at its start pose [m]. tests/scenes/ runs the same experiment (and the other scenes) for three robots.
name: tiago_doorway
description: >
  TIAGo drives its tool 1.8 m straight ahead through a 0.9 m doorway; the thesis's follower and split (baseline)
  against the QP with base-obstacle dampers from the laser and arm-obstacle dampers over the known scene, following
  the path by its closest point (path_progress), under mild base slip.
robot: tiago
scene: scenes/doorway.yaml
simulation:
  dt: 0.01
  slip: {multiplicative: 0.02, additive: [0.002, 0.002, 0.005]}
  odometry: measured
start:
  base: [0.0, 0.0, 0.0]
  arm_seed: home             # the tool at [0.142, 0.158, 0.619] in base_link
primitives:
  - name: through_door
    learn: false             # the shape itself: a straight minimum-jerk path to each goal
    demo: {shape: straight, end: [1.8, 0.158, 0.62], duration: 6.0, dt: 0.01}
    goals:
      - [1.8, 0.158, 0.62]
executor:
  # the thesis's follower for the baseline (at 0.1 m/s, twice the thesis's cap, to keep the runs short)
  type: path_follower
  k_ff: 60
  k_fb: 10
  speed_cap: 0.1
  waypoint_tolerance: 0.005
  goal_tolerance: 0.002
  by_controller:
    # the QP follows the path by its closest point: it cannot hold still behind a waypoint (docs/control.md)
    qp: {type: path_progress, k_fb: 10, speed_cap: 0.1, lookahead: 0.01, goal_tolerance: 0.002}
run:
  max_time: 40.0
  goal_tolerance: 0.02
  safety_distance: 0.05
  stall_time: 3.0
controllers: [baseline, qp]
compare:
  trials: 3
  seed: 0
