# The thesis's controller on the youBot with the split thresholds of the later production version (SPEC 4.2:
# s 0.07 / 0.12). Everything else as baseline_youbot.yaml. With the thesis code's 0.01 / 0.085 the youBot's
# arm_joint_2 reaches its limit (2.705 rad) before s_min falls below s_h on the far whole-body goals, so the base
# never takes over (docs/control.md); with 0.07 / 0.12 the base starts earlier.
type: baseline
robot: youbot
name: baseline_youbot_production
base: mobile              # the arm-only experiments lock the base in the experiment (start.base_locked: true)
wdls:
  # Task-space weight: position rows 1, rotation rows 0 ("rotation rows 0 on the 5-DOF arms, i.e. position only",
  # SPEC 4.1 / the thesis).
  Wx: [1, 1, 1, 0, 0, 0]
  # Joint-space weight: identity (KDL's default weight_js; the thesis set no joint weight).
  Wq: [1, 1, 1, 1, 1]
  # Damping: not given by the thesis (KDL default 0); the same 0.01 as baseline_youbot.yaml.
  lambda: 0.01
split:
  s_low: 0.07             # s_l, later production version (SPEC 4.2)
  s_high: 0.12            # s_h, later production version (SPEC 4.2)
  obstacles: false        # the youBot experiments of the thesis used the singular-value split only
# Uniform scaling of the command into the joint and base velocity limits (robot YAML): not in the thesis (its
# robot drivers clipped per joint); scaling keeps the direction of the motion.
scale_to_velocity_limits: true
