# Camera 1.3 m in front of base_link, 0.1 m to its left and 0.45 m up, looking back at the robot's workspace
# (at the point [0.5, 0.1, -0.05]), i.e. along -x and pitched 32 deg down.
# Camera axes (OpenCV): x right (= +y of base_link), y down, z forward.
T_base_camera:
  position: [1.3, 0.1, 0.45]
  quaternion: [0.61846563, 0.61846563, -0.342783117, -0.342783117]
