# Task-priority QP resolver for PAL's TIAGo (built-in robot `tiago`; format: docs/qp.md). Units: m, rad, s.
# The HSR's configuration (qp_hsr.yaml) with TIAGo's sizes; where a number differs, the comment says why.
type: qp
name: qp
damping: 1.0e-3          # lambda, as the other robots
lm_damping: 0.1          # lambda_LM [m/rad]: the damping grows to sqrt(lambda^2 + lambda_LM^2 rho^2) while a share rho of the
                         # twist is not realised (blocked arm, held or wedged base): no chatter there (docs/qp.md, issue 27)
# Wq per variable [x, y, yaw, torso_lift, arm_1..arm_7] (diagonal)
joint_weights: [1.0, 1.0, 1.0, 1.0, 1.0, 1.0, 1.0, 1.0, 1.0, 1.0, 1.0]
base: free
backend: daqp-direct
tasks:
  - type: frame          # priority 0: the end-effector twist from the executor
    priority: 0
    # position rows 1 as in the baseline's Wx; orientation rows 0.03 as on the HSR (keeps the hand from drifting
    # freely; the 7-joint arm holds it without trading position)
    Wx: [1.0, 1.0, 1.0, 0.03, 0.03, 0.03]
    weight: 1.0
    gain: 0.0
  - type: base_orientation   # priority 1: face the reference (TIAGo's arm reaches forward and to the right)
    priority: 1
    weight: 0.2
    gain: 1.0
    mode: reference
    offset: 0.0
  - type: base_regularization
    priority: 1
    weight: 0.3
    base_weights: [1.0, 1.0, 0.5]
  - type: posture
    priority: 1
    target: home
    weight: 0.1
    gain: 0.5
constraints:
  velocity: {scale: 1.0, base_axes: true}
  joint_position: {gain: 0.5}
  # acceleration limits [m/s^2, rad/s^2] per variable: 4 v_max, each joint reaches its velocity limit from rest in
  # 0.25 s at the soonest (wbqp's choice: ROBOT_FACTS and the URDFs give no acceleration limit for this robot)
  acceleration:
    max: [2.0, 2.0, 4.0, 0.28, 10.8, 14.64, 18.32, 18.32, 7.8, 7.04, 7.04]   # 4 x v_max (tiago.yaml, URDF)
  base_obstacles:
    d_s: 0.05            # [m]
    d_i: 0.30            # [m]
    xi: 0.20             # [m/s] as the youBot (TIAGo's base limit here is 0.5 m/s, robot YAML)
    sectors: 8
    resolution: 0.025    # [m] the obstacle grid as the youBot's (qp_youbot.yaml)
    window: 5.0          # [m]
    decay: 10.0          # [s]
    clear_no_return: false
    extrapolate: 0.8     # [m] as the shipped configs
  arm_obstacles:         # the arm's collision shapes (meshes) against the known scene, as on the HSR
    d_s: 0.02
    d_i: 0.15
    xi: 0.10
    max_rows: 12
