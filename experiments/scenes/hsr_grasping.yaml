# HSR grasping (SPEC 7): furniture around the robot with six objects on it (their positions are the goals of
# experiments/hsr_grasping.yaml), partly beyond the arm's reach from the start pose; a bin and a chair leg as
# extra obstacles near the base's paths. The counter, the shelf and the low cabinet are solid boxes (the base laser
# sees their sides). A coffee table on legs was tried first: the laser, 0.18 m above the floor, sees only its legs,
# and the QP drove the HSR's torso column (radius 0.23 m up to 0.72 m) under its 0.42 m top, a collision
# no scanner-based constraint can prevent. World = base_link of the HSR at its start pose (floor z = 0).
obstacles:
  - {type: box, name: counter, center: [1.0, 0.0, 0.30], size: [0.6, 0.9, 0.60]}
  - {type: box, name: low_cabinet, center: [0.2, -0.95, 0.21], size: [0.4, 0.4, 0.42]}
  - {type: box, name: shelf, center: [0.1, 1.1, 0.45], size: [0.8, 0.3, 0.9]}
  - {type: cylinder, name: bin, center: [0.65, 0.65, 0.2], radius: 0.15, height: 0.4}
  - {type: cylinder, name: chair_leg, center: [0.55, -0.55, 0.25], radius: 0.03, height: 0.5}
  - {type: box, name: wall_front, center: [1.7, 0.0, 0.7], size: [0.1, 4.0, 1.4]}
