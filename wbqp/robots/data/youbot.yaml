# KUKA youBot, numbers from ROBOT_FACTS.md section 1 (sources [YB], [YD]).
name: youbot
urdf: youbot.urdf
base:
  type: planar            # wbqp adds x, y, yaw (world axes) as the root
  height: 0.0815          # base_link above the floor: wheel centre z -0.034 + radius 0.0475
  # No base speed limit exists in the URDF or the driver; the wheel joint limit 10 rad/s x r 0.0475 m gives
  # 0.475 m/s at the rim. Yaw rate of a mecanum base: r w / (lx + ly) = 0.475 / (0.228 + 0.158) = 1.23 rad/s.
  velocity_limits: [0.475, 0.475, 1.23]
tool_frame: gripper_palm_link
tcp_frame: gripper_tcp    # fingertip centre (0.004, 0, 0.079) from gripper_palm_link (derived, not in the source)
arm_joints: [arm_joint_1, arm_joint_2, arm_joint_3, arm_joint_4, arm_joint_5]
footprint: {type: rectangle, size: [0.570, 0.360]}   # base_size of [YB]
scanner:                  # Hokuyo URG-04LX as simulated in [YB]
  frame: base_laser_front_link
  angle_min: -1.57
  angle_max: 1.57
  beams: 150
  range_min: 0.05
  range_max: 5.6
  noise: 0.0              # the Gazebo model uses 0.005; experiments switch it on
configurations:
  home: [2.949606435870417, 1.1344640137963142, -2.548180707911721, 1.7889624832941877, 2.923426497090502]  # = candle
  candle: [2.949606435870417, 1.1344640137963142, -2.548180707911721, 1.7889624832941877, 2.923426497090502]  # arm straight up
  folded: [0.0, 0.0, 0.0, 0.0, 0.0]                          # URDF zero, at the mechanical stops
mujoco:                   # MuJoCo backend (docs/sim.md; wbqp's choice, no source gives the servo gains)
  arm:
    # gains for a ~3 ms time constant on each joint's inertia at home incl. the armature (0.05-0.15 kg m^2),
    # each below M / timestep (no chatter at the force limit; the URDF's effort limits are 1-9.5 N m)
    kv: [20.0, 60.0, 30.0, 20.0, 20.0]
