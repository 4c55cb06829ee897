# The youBot QP (wbqp/control/data/qp_youbot.yaml) for the arm-only experiments: the base is locked, so it is not a
# variable and the base tasks and base-obstacle rows are left out; everything else as in the default config.
type: qp
robot: youbot
name: qp
damping: 1.0e-3
lm_damping: 0.1          # lambda_LM [m/rad]: the damping grows to sqrt(lambda^2 + lambda_LM^2 rho^2) while a share rho of the
                         # twist is not realised (blocked arm, held or wedged base): no chatter there (docs/qp.md, issue 27)
joint_weights: [1.0, 1.0, 1.0, 1.0, 1.0]   # arm joints only (the locked base is not a variable)
base: locked
backend: daqp-direct
tasks:
  - type: frame          # priority 0: the end-effector twist from the executor (position only, as the WDLS)
    priority: 0
    Wx: [1.0, 1.0, 1.0, 0.0, 0.0, 0.0]
    weight: 1.0
    gain: 0.0
  - type: posture        # priority 1: joint-centering towards the middle of the limits
    priority: 1
    target: center
    weight: 0.1
    gain: 0.5
  - type: manipulability # priority 1: push away from singular arm configurations
    priority: 1
    weight: 1.0
    gain: 2.0
    m_min: 0.005
constraints:
  velocity: {scale: 1.0, base_axes: true}
  joint_position: {gain: 0.5}
  # acceleration limits [m/s^2, rad/s^2] per joint of the public layout (the locked base's three are unused): 4 v_max, each joint reaches its velocity limit from rest in
  # 0.25 s at the soonest (wbqp's choice: ROBOT_FACTS and the URDFs give no acceleration limit for this robot)
  acceleration:
    max: [1.9, 1.9, 4.92, 6.28, 6.28, 6.28, 6.28, 6.28]   # 4 x [0.475, 0.475, 1.23, 1.5708 x 5]
