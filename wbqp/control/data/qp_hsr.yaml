# Task-priority QP resolver for the Toyota HSR (SPEC 5; format: docs/qp.md). Units: m, rad, s.
type: qp
name: qp
damping: 1.0e-3          # lambda: cost + lambda^2 ||Wq^-1 qd||^2 (the baseline's WDLS uses 0.01)
lm_damping: 0.1          # lambda_LM [m/rad]: the damping grows to sqrt(lambda^2 + lambda_LM^2 rho^2) while a share rho of the
                         # twist is not realised (blocked arm, held or wedged base): no chatter there (docs/qp.md, issue 27)
# Wq of the WDLS per variable [x, y, yaw, arm_lift, arm_flex, arm_roll, wrist_flex, wrist_roll] (diagonal).
joint_weights: [1.0, 1.0, 1.0, 1.0, 1.0, 1.0, 1.0, 1.0]
base: free               # free | locked
backend: daqp-direct     # daqp-direct | qpsolvers:<daqp|proxqp|osqp|quadprog> | placo
tasks:
  - type: frame          # priority 0: the end-effector twist from the executor
    priority: 0
    # position rows 1 as in the WDLS's Wx (baseline_hsr.yaml); orientation rows 0.03 where the thesis has 0: with
    # 0 the hand's orientation drifts freely and the wrist met the low table in hsr_pick_place; with 0.3 the QP
    # traded position for orientation at the wrist-flex limit and the hand ran 30 cm off the path (measured)
    Wx: [1.0, 1.0, 1.0, 0.03, 0.03, 0.03]
    weight: 1.0
    gain: 0.0            # [1/s]
  - type: base_orientation   # priority 1: face the reference (the HSR's arm reaches forward)
    priority: 1
    weight: 0.2
    gain: 1.0            # [1/s] on the heading error
    mode: reference
    offset: 0.0          # [rad]
  - type: base_regularization
    priority: 1
    weight: 0.3
    base_weights: [1.0, 1.0, 0.5]
  - type: posture
    priority: 1
    target: home         # the HSR "go" pose
    weight: 0.1
    gain: 0.5            # [1/s]
constraints:
  velocity: {scale: 1.0, base_axes: true}
  joint_position: {gain: 0.5}
  # acceleration limits [m/s^2, rad/s^2] per variable: 4 v_max, each joint reaches its velocity limit from rest in
  # 0.25 s at the soonest (wbqp's choice: ROBOT_FACTS and the URDFs give no acceleration limit for this robot)
  acceleration:
    max: [0.888, 0.888, 6.68, 0.8, 4.8, 8.0, 6.0, 6.0]   # 4 x [0.222, 0.222, 1.67, 0.2, 1.2, 2.0, 1.5, 1.5]
  base_obstacles:
    d_s: 0.05            # [m]
    d_i: 0.30            # [m]
    xi: 0.15             # [m/s] (the HSR's base tops out at 0.222 m/s)
    sectors: 8           # at most one row per 45 degree sector
    # the obstacle memory: an occupancy grid in odom (nav2's obstacle layer; docs/qp.md): each scan marks its hits'
    # cells, clears what its beams saw through and the footprint
    resolution: 0.025    # [m] cell side: one exact hit kept per cell
    window: 5.0          # [m] side of the square kept around the base
    decay: 10.0          # [s] a cell not seen again is forgotten (the front laser is blind behind the base: the rear
                         # is guarded by what the laser saw there before)
    clear_no_return: false  # a +inf beam (no return) does not clear a remembered obstacle (a black or glossy surface)
    extrapolate: 0.8     # [m] a surface seen at the edge of the view is assumed to go on this far, for the tick:
                         # the rear beside a wall the laser never saw (the start of a run, driving backwards)
  arm_obstacles:         # the arm's collision shapes against the known scene (the experiment's map; not SPEC 5)
    d_s: 0.02            # [m] the hand picks 3.3 cm above the low table's top; odometry drift is a few mm
    d_i: 0.15            # [m] (0.08 measured: the upper arm then met the high table's edge too late and stuck under it)
    xi: 0.10             # [m/s] approach speed allowed at d_i
    max_rows: 12         # the closest support points (a box face parallel to a table top holds 4)
