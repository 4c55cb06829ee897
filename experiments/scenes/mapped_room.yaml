# A 6 x 5 m room (issue 23): four walls, a pillar and two boxes, all 1 m or 0.6 m tall, so that every base laser
# here (scan planes 0.1-0.2 m above the floor) sees them. The world frame is the room's: the robot starts in its
# south-west corner (experiments/youbot_mapped_room.yaml). `wbqp map experiments/scenes/mapped_room.yaml --robot
# youbot -o map.yaml` writes the map the robot localises in as a nav2 map_server YAML + PGM.
obstacles:
  - {type: box, name: wall_n, center: [0.0, 2.55, 0.5], size: [6.2, 0.1, 1.0]}
  - {type: box, name: wall_s, center: [0.0, -2.55, 0.5], size: [6.2, 0.1, 1.0]}
  - {type: box, name: wall_e, center: [3.05, 0.0, 0.5], size: [0.1, 5.0, 1.0]}
  - {type: box, name: wall_w, center: [-3.05, 0.0, 0.5], size: [0.1, 5.0, 1.0]}
  - {type: cylinder, name: pillar, center: [0.9, 1.1, 0.5], radius: 0.12, height: 1.0}
  - {type: box, name: box_a, center: [1.6, -1.2, 0.3], size: [0.5, 0.4, 0.6], yaw: 0.35}
  - {type: box, name: box_b, center: [-1.7, 1.0, 0.3], size: [0.4, 0.6, 0.6], yaw: -0.5}
