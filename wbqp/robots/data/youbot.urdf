<?xml version="1.0"?>
<!-- KUKA youBot (mecanum base + 5-DOF arm + 2-finger gripper), written for wbqp from the numbers of
     ROBOT_FACTS.md section 1 (joint origins, axes and limits of mas-group/youbot_description [YB]).
     Primitive shapes only. No base joint: wbqp adds the planar (x, y, yaw) root.
     base_link is 0.0815 above the floor (wheel centre z -0.034, radius 0.0475). -->
<robot name="youbot">
  <material name="orange"><color rgba="1.0 0.55 0.0 1.0"/></material>
  <material name="grey"><color rgba="0.35 0.35 0.38 1.0"/></material>
  <material name="black"><color rgba="0.1 0.1 0.1 1.0"/></material>

  <link name="base_footprint"/>
  <joint name="base_footprint_joint" type="fixed">
    <parent link="base_footprint"/><child link="base_link"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
  </joint>
  <link name="base_link">
    <inertial><mass value="22.0"/><inertia ixx="0.3" ixy="0" ixz="0" iyy="0.6" iyz="0" izz="0.8"/></inertial>
    <visual><origin xyz="-0.0014 0.0006 -0.0235"/><geometry><box size="0.570 0.357 0.090"/></geometry>
      <material name="orange"/></visual>
    <collision><origin xyz="-0.0014 0.0006 -0.0235"/><geometry><box size="0.570 0.357 0.090"/></geometry></collision>
  </link>
  <link name="plate_link">
    <visual><origin xyz="0 0 0.003"/><geometry><box size="0.22 0.30 0.006"/></geometry><material name="grey"/></visual>
  </link>
  <joint name="plate_joint" type="fixed">
    <parent link="base_link"/><child link="plate_link"/><origin xyz="-0.159 0 0.046" rpy="0 0 0"/>
  </joint>
  <link name="wheel_fl"><visual><origin rpy="1.5707963267948966 0 0"/><geometry><cylinder radius="0.0475" length="0.05"/></geometry><material name="black"/></visual></link>
  <link name="wheel_fr"><visual><origin rpy="1.5707963267948966 0 0"/><geometry><cylinder radius="0.0475" length="0.05"/></geometry><material name="black"/></visual></link>
  <link name="wheel_bl"><visual><origin rpy="1.5707963267948966 0 0"/><geometry><cylinder radius="0.0475" length="0.05"/></geometry><material name="black"/></visual></link>
  <link name="wheel_br"><visual><origin rpy="1.5707963267948966 0 0"/><geometry><cylinder radius="0.0475" length="0.05"/></geometry><material name="black"/></visual></link>
  <joint name="wheel_fl_joint" type="fixed"><parent link="base_link"/><child link="wheel_fl"/><origin xyz="0.228 0.158 -0.034"/></joint>
  <joint name="wheel_fr_joint" type="fixed"><parent link="base_link"/><child link="wheel_fr"/><origin xyz="0.228 -0.158 -0.034"/></joint>
  <joint name="wheel_bl_joint" type="fixed"><parent link="base_link"/><child link="wheel_bl"/><origin xyz="-0.228 0.158 -0.034"/></joint>
  <joint name="wheel_br_joint" type="fixed"><parent link="base_link"/><child link="wheel_br"/><origin xyz="-0.228 -0.158 -0.034"/></joint>

  <!-- front laser (Hokuyo URG-04LX), 0.0515 above the floor -->
  <link name="base_laser_front_link">
    <visual><geometry><box size="0.05 0.05 0.07"/></geometry><material name="black"/></visual>
  </link>
  <joint name="base_laser_front_joint" type="fixed">
    <parent link="base_link"/><child link="base_laser_front_link"/><origin xyz="0.3 0 -0.03" rpy="0 0 0"/>
  </joint>

  <!-- arm -->
  <link name="arm_link_0">
    <visual><origin xyz="0 0 0.032"/><geometry><cylinder radius="0.07" length="0.128"/></geometry><material name="orange"/></visual>
    <collision><origin xyz="0 0 0.032"/><geometry><cylinder radius="0.07" length="0.128"/></geometry></collision>
  </link>
  <joint name="arm_joint_0" type="fixed">
    <parent link="base_link"/><child link="arm_link_0"/><origin xyz="0.143 0 0.046" rpy="0 0 0"/>
  </joint>
  <link name="arm_link_1">
    <visual><origin xyz="0.012 0 0.005"/><geometry><box size="0.10 0.09 0.04"/></geometry><material name="orange"/></visual>
    <collision><origin xyz="0.012 0 0.005"/><geometry><box size="0.10 0.09 0.04"/></geometry></collision>
  </link>
  <joint name="arm_joint_1" type="revolute">
    <parent link="arm_link_0"/><child link="arm_link_1"/>
    <origin xyz="0.024 0 0.096" rpy="0 0 2.9670597283903604"/><axis xyz="0 0 -1"/>
    <limit lower="0.0" upper="5.899212871740834" velocity="1.5707963267948966" effort="9.5"/>
  </joint>
  <link name="arm_link_2">
    <visual><origin xyz="0 0 0.0775"/><geometry><box size="0.05 0.07 0.20"/></geometry><material name="orange"/></visual>
    <collision><origin xyz="0 0 0.0775"/><geometry><box size="0.05 0.07 0.20"/></geometry></collision>
  </link>
  <joint name="arm_joint_2" type="revolute">
    <parent link="arm_link_1"/><child link="arm_link_2"/>
    <origin xyz="0.033 0 0.019" rpy="0 -1.1344640137963142 0"/><axis xyz="0 1 0"/>
    <limit lower="0.0" upper="2.705260340591211" velocity="1.5707963267948966" effort="9.5"/>
  </joint>
  <link name="arm_link_3">
    <visual><origin xyz="0 0 0.0675"/><geometry><box size="0.045 0.06 0.17"/></geometry><material name="orange"/></visual>
    <collision><origin xyz="0 0 0.0675"/><geometry><box size="0.045 0.06 0.17"/></geometry></collision>
  </link>
  <joint name="arm_joint_3" type="revolute">
    <parent link="arm_link_2"/><child link="arm_link_3"/>
    <origin xyz="0 0 0.155" rpy="0 2.548180707911721 0"/><axis xyz="0 1 0"/>
    <limit lower="-5.183627878423159" upper="0.0" velocity="1.5707963267948966" effort="6.0"/>
  </joint>
  <link name="arm_link_4">
    <visual><origin xyz="0 0 0.065"/><geometry><box size="0.04 0.055 0.15"/></geometry><material name="orange"/></visual>
    <collision><origin xyz="0 0 0.065"/><geometry><box size="0.04 0.055 0.15"/></geometry></collision>
  </link>
  <joint name="arm_joint_4" type="revolute">
    <parent link="arm_link_3"/><child link="arm_link_4"/>
    <origin xyz="0 0 0.135" rpy="0 -1.7889624832941877 0"/><axis xyz="0 1 0"/>
    <limit lower="0.0" upper="3.5779249665883754" velocity="1.5707963267948966" effort="2.0"/>
  </joint>
  <link name="arm_link_5">
    <visual><origin xyz="0 0 0.01"/><geometry><cylinder radius="0.03" length="0.02"/></geometry><material name="grey"/></visual>
    <collision><origin xyz="0 0 0.01"/><geometry><cylinder radius="0.03" length="0.02"/></geometry></collision>
  </link>
  <joint name="arm_joint_5" type="revolute">
    <parent link="arm_link_4"/><child link="arm_link_5"/>
    <origin xyz="-0.002 0 0.130" rpy="0 0 2.923426497090502"/><axis xyz="0 0 -1"/>
    <limit lower="0.0" upper="5.846852994181004" velocity="1.5707963267948966" effort="1.0"/>
  </joint>
  <link name="gripper_palm_link">
    <visual><origin xyz="0 0 0.035"/><geometry><box size="0.03 0.09 0.03"/></geometry><material name="black"/></visual>
    <collision><origin xyz="0 0 0.035"/><geometry><box size="0.03 0.09 0.03"/></geometry></collision>
  </link>
  <joint name="gripper_palm_joint" type="fixed">
    <parent link="arm_link_5"/><child link="gripper_palm_link"/><origin xyz="0 0 0" rpy="0 0 0"/>
  </joint>
  <link name="gripper_finger_link_l">
    <visual><origin xyz="0 0 0.0165"/><geometry><box size="0.01 0.01 0.033"/></geometry><material name="black"/></visual>
    <collision><origin xyz="0 0 0.0165"/><geometry><box size="0.01 0.01 0.033"/></geometry></collision>
  </link>
  <joint name="gripper_finger_joint_l" type="prismatic">
    <parent link="gripper_palm_link"/><child link="gripper_finger_link_l"/>
    <origin xyz="0.004 0.008 0.046" rpy="0 0 3.141592653589793"/><axis xyz="0 -1 0"/>
    <limit lower="0.0" upper="0.0115" velocity="0.1" effort="1.0"/>
  </joint>
  <link name="gripper_finger_link_r">
    <visual><origin xyz="0 0 0.0165"/><geometry><box size="0.01 0.01 0.033"/></geometry><material name="black"/></visual>
    <collision><origin xyz="0 0 0.0165"/><geometry><box size="0.01 0.01 0.033"/></geometry></collision>
  </link>
  <joint name="gripper_finger_joint_r" type="prismatic">
    <parent link="gripper_palm_link"/><child link="gripper_finger_link_r"/>
    <origin xyz="0.004 -0.008 0.046" rpy="0 0 0"/><axis xyz="0 -1 0"/>
    <limit lower="0.0" upper="0.0115" velocity="0.1" effort="1.0"/>
  </joint>
  <!-- fingertip centre TCP (not in the source URDF): finger origin z 0.046 + finger top 0.0329 -->
  <link name="gripper_tcp"/>
  <joint name="gripper_tcp_joint" type="fixed">
    <parent link="gripper_palm_link"/><child link="gripper_tcp"/><origin xyz="0.004 0 0.079" rpy="0 0 0"/>
  </joint>
</robot>
