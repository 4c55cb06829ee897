# Camera 1.3 m in front of base_link and 0.45 m up, looking back at the robot (along -x), pitched 20 deg down.
# Camera axes (OpenCV): x right (= +y of base_link), y down, z forward.
T_base_camera:
  position: [1.3, 0.0, 0.45]
  quaternion: [0.579227965, 0.579227965, -0.405579788, -0.405579788]
