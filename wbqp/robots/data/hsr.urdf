<?xml version="1.0"?>
<!-- Toyota HSR-B (hsrb4s), written for wbqp from the numbers of ROBOT_FACTS.md section 2 (joint origins, axes
     and limits of hsr-project/hsrb_description [HSR]). Primitive shapes only (the source meshes are CC BY-NC-ND).
     No base joint: wbqp adds the planar (x, y, yaw) root. base_link is on the floor. The torso lift (a mimic of
     arm_lift x 0.5 on the robot) and the head are fixed at zero. -->
<robot name="hsrb">
  <material name="white"><color rgba="0.92 0.92 0.92 1.0"/></material>
  <material name="dark"><color rgba="0.2 0.2 0.22 1.0"/></material>

  <link name="base_footprint"/>
  <joint name="base_footprint_joint" type="fixed">
    <parent link="base_footprint"/><child link="base_link"/><origin xyz="0 0 0" rpy="0 0 0"/>
  </joint>
  <!-- round base plus torso column: radius 0.23, z 0.024 to 0.7175 (bounding box of the source collision mesh) -->
  <link name="base_link">
    <inertial><mass value="11.018"/><inertia ixx="0.3" ixy="0" ixz="0" iyy="0.3" iyz="0" izz="0.3"/></inertial>
    <visual><origin xyz="0 0 0.1215"/><geometry><cylinder radius="0.23" length="0.195"/></geometry><material name="white"/></visual>
    <collision><origin xyz="0 0 0.1215"/><geometry><cylinder radius="0.23" length="0.195"/></geometry></collision>
    <visual><origin xyz="-0.04 0 0.4675"/><geometry><box size="0.14 0.18 0.5"/></geometry><material name="white"/></visual>
    <collision><origin xyz="-0.04 0 0.4675"/><geometry><box size="0.14 0.18 0.5"/></geometry></collision>
  </link>
  <link name="base_range_sensor_link">
    <visual><geometry><cylinder radius="0.025" length="0.05"/></geometry><material name="dark"/></visual>
  </link>
  <joint name="base_range_sensor_joint" type="fixed">
    <parent link="base_link"/><child link="base_range_sensor_link"/><origin xyz="0.1675 0 0.1844" rpy="0 0 0"/>
  </joint>
  <link name="torso_lift_link">
    <visual><origin xyz="0 0 0.05"/><geometry><box size="0.14 0.18 0.1"/></geometry><material name="white"/></visual>
  </link>
  <joint name="torso_lift_joint" type="fixed">
    <parent link="base_link"/><child link="torso_lift_link"/><origin xyz="0 0 0.752" rpy="0 0 0"/>
  </joint>
  <link name="head_link">
    <visual><origin xyz="0.02 0 0.2"/><geometry><box size="0.12 0.22 0.14"/></geometry><material name="dark"/></visual>
  </link>
  <joint name="head_joint" type="fixed">
    <parent link="torso_lift_link"/><child link="head_link"/><origin xyz="0 0 0" rpy="0 0 0"/>
  </joint>

  <link name="arm_lift_link">
    <visual><origin xyz="0.07 0.039 0"/><geometry><box size="0.14 0.12 0.06"/></geometry><material name="white"/></visual>
    <collision><origin xyz="0.07 0.039 0"/><geometry><box size="0.14 0.12 0.06"/></geometry></collision>
  </link>
  <joint name="arm_lift_joint" type="prismatic">
    <parent link="base_link"/><child link="arm_lift_link"/>
    <origin xyz="0 0 0.340" rpy="0 0 0"/><axis xyz="0 0 1"/>
    <limit lower="0.0" upper="0.69" velocity="0.2" effort="300"/>
  </joint>
  <link name="arm_flex_link">
    <visual><origin xyz="0 0 0.1"/><geometry><cylinder radius="0.045" length="0.2"/></geometry><material name="white"/></visual>
    <collision><origin xyz="0 0 0.1"/><geometry><cylinder radius="0.045" length="0.2"/></geometry></collision>
  </link>
  <joint name="arm_flex_joint" type="revolute">
    <parent link="arm_lift_link"/><child link="arm_flex_link"/>
    <origin xyz="0.141 0.078 0" rpy="0 0 0"/><axis xyz="0 -1 0"/>
    <limit lower="-2.62" upper="0.0" velocity="1.2" effort="100"/>
  </joint>
  <link name="arm_roll_link">
    <visual><origin xyz="0 0 -0.07"/><geometry><cylinder radius="0.04" length="0.14"/></geometry><material name="white"/></visual>
    <collision><origin xyz="0 0 -0.07"/><geometry><cylinder radius="0.04" length="0.14"/></geometry></collision>
  </link>
  <joint name="arm_roll_joint" type="revolute">
    <parent link="arm_flex_link"/><child link="arm_roll_link"/>
    <origin xyz="0.005 0 0.345" rpy="0 0 0"/><axis xyz="0 0 1"/>
    <limit lower="-2.09" upper="3.84" velocity="2.0" effort="100"/>
  </joint>
  <link name="wrist_flex_link">
    <visual><geometry><sphere radius="0.04"/></geometry><material name="dark"/></visual>
    <collision><geometry><sphere radius="0.04"/></geometry></collision>
  </link>
  <joint name="wrist_flex_joint" type="revolute">
    <parent link="arm_roll_link"/><child link="wrist_flex_link"/>
    <origin xyz="0 0 0" rpy="0 0 0"/><axis xyz="0 -1 0"/>
    <limit lower="-1.92" upper="1.22" velocity="1.5" effort="100"/>
  </joint>
  <link name="wrist_roll_link">
    <visual><origin xyz="0 0 0.07"/><geometry><cylinder radius="0.035" length="0.08"/></geometry><material name="dark"/></visual>
    <collision><origin xyz="0 0 0.07"/><geometry><cylinder radius="0.035" length="0.08"/></geometry></collision>
  </link>
  <joint name="wrist_roll_joint" type="revolute">
    <parent link="wrist_flex_link"/><child link="wrist_roll_link"/>
    <origin xyz="0 0 0" rpy="0 0 0"/><axis xyz="0 0 1"/>
    <limit lower="-1.92" upper="3.67" velocity="1.5" effort="100"/>
  </joint>
  <link name="hand_palm_link">
    <visual><origin xyz="0 0 -0.01"/><geometry><box size="0.05 0.12 0.03"/></geometry><material name="dark"/></visual>
    <collision><origin xyz="0 0 -0.01"/><geometry><box size="0.05 0.12 0.03"/></geometry></collision>
  </link>
  <joint name="hand_palm_joint" type="fixed">
    <parent link="wrist_roll_link"/><child link="hand_palm_link"/>
    <origin xyz="0.012 0 0.1405" rpy="0 0 3.141592653589793"/>
  </joint>
  <link name="hand_camera_frame"/>
  <joint name="hand_camera_frame_joint" type="fixed">
    <parent link="hand_palm_link"/><child link="hand_camera_frame"/><origin xyz="0.039 0 -0.0045" rpy="0 0 0"/>
  </joint>
</robot>
