# Task-priority QP resolver for the KUKA youBot (SPEC 5; format: docs/qp.md). Units: m, rad, s.
type: qp
name: qp
damping: 1.0e-3          # lambda: cost + lambda^2 ||Wq^-1 qd||^2 (the baseline's WDLS uses 0.01)
lm_damping: 0.1          # lambda_LM [m/rad]: the damping grows to sqrt(lambda^2 + lambda_LM^2 rho^2) while a share rho of the
                         # twist is not realised (blocked arm, held or wedged base): no chatter there (docs/qp.md, issue 27)
# Wq of the WDLS, one value per variable [x, y, yaw, arm_joint_1..5] (diagonal; a 8 x 8 list of lists is a full
# matrix). Larger = that joint is cheaper to move; the QP regularises with Wr = Wq^-1.
joint_weights: [1.0, 1.0, 1.0, 1.0, 1.0, 1.0, 1.0, 1.0]
base: free               # free | locked (locked: the base is not a variable; the command's base part is 0)
backend: daqp-direct     # daqp-direct | qpsolvers:<daqp|proxqp|osqp|quadprog> | placo
tasks:
  - type: frame          # priority 0: the end-effector twist from the executor
    priority: 0
    # Wx: the WDLS's 6x6 task weight (diagonal here): position rows 1, orientation rows 0 as in the thesis on
    # the 5-DOF arm (position only). A list of 6 lists gives a full matrix.
    Wx: [1.0, 1.0, 1.0, 0.0, 0.0, 0.0]
    weight: 1.0          # scales Wx (cost weight^2)
    gain: 0.0            # extra pose feedback [1/s] on top of the executor's twist (0: the executor closes the loop)
  - type: base_regularization   # priority 1: among the solutions of level 0, prefer the arm
    priority: 1
    weight: 0.3          # cost 0.09 ||qd_base||^2 [1/(m/s)^2]
    base_weights: [1.0, 1.0, 0.5]   # x, y [per m/s], yaw [per rad/s]: turning is cheaper than translating
  - type: posture        # priority 1: joint-centering towards the middle of the limits
    priority: 1
    target: center
    weight: 0.1
    gain: 0.5            # [1/s]: 50 % of the posture error per second
  - type: manipulability # priority 1: push away from singular arm configurations
    priority: 1
    weight: 1.0
    gain: 2.0            # [1/s] on (m_min - m)
    m_min: 0.005         # [m^3]: threshold of the position manipulability sqrt(det(Jv Jv^T))
constraints:
  velocity: {scale: 1.0, base_axes: true}   # |qd| <= scale v_max (robot YAML); base x, y limits in base axes
  joint_position: {gain: 0.5}               # (q_min - q)/dt*gain <= qd <= (q_max - q)/dt*gain
  # acceleration limits [m/s^2, rad/s^2] per variable: 4 v_max, each joint reaches its velocity limit from rest in
  # 0.25 s at the soonest (wbqp's choice: ROBOT_FACTS and the URDFs give no acceleration limit for this robot)
  acceleration:
    max: [1.9, 1.9, 4.92, 6.28, 6.28, 6.28, 6.28, 6.28]   # 4 x [0.475, 0.475, 1.23, 1.5708 x 5]
  base_obstacles:
    d_s: 0.05            # safety distance [m] footprint -> scanner point
    d_i: 0.30            # influence distance [m]: rows only for points closer than this
    xi: 0.20             # damper gain [m/s]: approach speed allowed at d_i, 0 at d_s
    sectors: 8           # at most one row per 45 degree sector around the base
    # the obstacle memory: an occupancy grid in odom (nav2's obstacle layer; docs/qp.md): each scan marks its hits'
    # cells, clears what its beams saw through and the footprint
    resolution: 0.025    # [m] cell side: one exact hit kept per cell
    window: 5.0          # [m] side of the square kept around the base
    decay: 10.0          # [s] a cell not seen again is forgotten (the front laser is blind behind the base: the rear
                         # is guarded by what the laser saw there before)
    clear_no_return: false  # a +inf beam (no return) does not clear a remembered obstacle (a black or glossy surface)
    extrapolate: 0.8     # [m] a surface seen at the edge of the view is assumed to go on this far, for the tick:
                         # the rear beside a wall the laser never saw (the start of a run, driving backwards)
    max_scan_age: 0.2    # [s] an older scan is a fault: the base stops (on_scan_fault: stop), the arm goes on
    max_invalid: 0.95    # share of beams NaN (invalid) or -inf (blocked) above which the scan is a fault (REP 117:
                         # +inf, no return within range, is free space and usable)
  arm_obstacles:         # the arm's collision shapes against what the base laser sees (no map on the youBot)
    source: scan         # each obstacle-grid point near the base as a vertical prism from the floor
    scan_height: 1.0     # [m] ... to this height: the laser cannot tell how tall what it sees is (when the robot
                         # localises in the scene, the points the map explains take its true heights instead)
    d_s: 0.02            # [m]
    d_i: 0.15            # [m]
    xi: 0.10             # [m/s] approach speed allowed at d_i
    max_rows: 12
