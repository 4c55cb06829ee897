# Toyota HSR-B (hsrb4s), numbers from ROBOT_FACTS.md section 2 (sources [HSR], [HSR-CTL], [HSR-PUB]).
name: hsr
urdf: hsr.urdf
base:
  type: planar
  height: 0.0             # base_link is on the floor
  # design maximum speed 0.8 km/h = 0.222 m/s [HSR-PUB]; yaw: the same rim speed over the half tread
  # 0.222 / 0.133 = 1.67 rad/s (derived; the controller caps wheels at 8.5 rad/s = 0.34 m/s [HSR-CTL]).
  velocity_limits: [0.222, 0.222, 1.67]
tool_frame: hand_palm_link
arm_joints: [arm_lift_joint, arm_flex_joint, arm_roll_joint, wrist_flex_joint, wrist_roll_joint]
footprint: {type: circle, radius: 0.23}   # bounding circle of the collision mesh [HSR-MESH]
scanner:                  # as simulated in [HSR] (721 beams over +-2.1 rad); range capped at 10 m here
  frame: base_range_sensor_link
  angle_min: -2.1
  angle_max: 2.1
  beams: 721
  range_min: 0.05
  range_max: 10.0
  noise: 0.0
configurations:
  home: [0.0, 0.0, -1.57, -1.57, 0.0]      # the HSR "go" pose: arm folded down, hand forward
  neutral: [0.0, 0.0, 0.0, 0.0, 0.0]        # arm straight up
  reach: [0.2, -1.5707963267948966, 0.0, 0.0, 0.0]
mujoco:                   # MuJoCo backend (docs/sim.md; wbqp's choice, no source gives the servo gains)
  arm:
    # gains for a ~3 ms time constant on each joint's inertia at home incl. the armature (lift 3.8 kg, flex
    # 0.21 kg m^2, the others 0.05), each below M / timestep (no chatter at the force limit)
    kv: [1000.0, 80.0, 20.0, 20.0, 20.0]
