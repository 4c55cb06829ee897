# PAL TIAGo (no hand) from the example-robot-data package, to show that any URDF works. The PMB2 base has
# differential drive; wbqp models it as a planar root (holonomic), like the other robots. The wheel, head and
# torso joints are locked at their neutral values.
name: tiago
urdf: {package: example-robot-data, path: robots/tiago_description/robots/tiago_no_hand.urdf}
base:
  type: planar
  height: 0.0             # base_footprint on the floor (base_link 0.0985 above it, inside the URDF)
  velocity_limits: [0.5, 0.5, 1.0]   # assumed (PMB2 nominal 1 m/s is not verified here)
tool_frame: arm_tool_link
arm_joints: [torso_lift_joint, arm_1_joint, arm_2_joint, arm_3_joint, arm_4_joint, arm_5_joint, arm_6_joint, arm_7_joint]
footprint: {type: circle, radius: 0.27}   # assumed PMB2 radius
frames:                   # the no-hand URDF has no base laser: a mount is added (assumed position)
  - {name: base_laser_link, parent: base_link, xyz: [0.202, 0.0, -0.004], rpy: [0.0, 0.0, 0.0]}
scanner:
  frame: base_laser_link
  angle_min: -1.92
  angle_max: 1.92
  beams: 666
  range_min: 0.05
  range_max: 10.0
configurations:
  home: [0.15, 0.2, -1.34, -0.2, 1.94, -1.57, 1.37, 0.0]
