# The youBot QP (wbqp/control/data/qp_youbot.yaml) for the arm-only experiments: the base is locked, so it is not a
# variable and the base tasks and base-obstacle rows are left out; everything else as in the default config.
type: qp
robot: youbot
name: qp
damping: 1.0e-3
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
