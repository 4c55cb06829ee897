# Ten boxes of random size, height and yaw (numpy default_rng(19), drawn 0.6 m apart, none within 0.85 m of the
# start or 0.6 m of (1.45, 0)); box8 and box9 moved apart by hand to leave a 0.9 m gap on the way ahead (as drawn
# they left 0.5 m, narrower than TIAGo). World frame = base_link of the robot at its start.
# Open space (issue 27): no room around it, so most beams of the base lasers return nothing within range (REP
# 117: +inf, free space). Until then a room closed it so that every beam ended on a wall, only for the scan
# check of issue 18, which took no return for a fault.
obstacles:
  - {type: box, name: box0, center: [1.47, 1.19, 0.40], size: [0.20, 0.16, 0.80], yaw: -0.38}
  - {type: box, name: box1, center: [2.30, 0.11, 0.30], size: [0.21, 0.33, 0.61], yaw: 0.86}
  - {type: box, name: box2, center: [0.61, -1.15, 0.34], size: [0.30, 0.24, 0.68], yaw: 0.55}
  - {type: box, name: box3, center: [1.75, -1.09, 0.39], size: [0.18, 0.31, 0.78], yaw: 0.05}
  - {type: box, name: box4, center: [0.80, 0.93, 0.16], size: [0.25, 0.26, 0.33], yaw: 0.02}
  - {type: box, name: box5, center: [2.64, -0.79, 0.22], size: [0.34, 0.27, 0.45], yaw: 0.69}
  - {type: box, name: box6, center: [2.75, 1.37, 0.24], size: [0.29, 0.19, 0.48], yaw: 0.75}
  - {type: box, name: box7, center: [2.49, 0.71, 0.47], size: [0.31, 0.23, 0.94], yaw: 0.62}
  - {type: box, name: box8, center: [0.77, -0.62, 0.43], size: [0.27, 0.25, 0.86], yaw: 0.29}
  - {type: box, name: box9, center: [0.88, 0.48, 0.42], size: [0.32, 0.16, 0.83], yaw: -0.70}
