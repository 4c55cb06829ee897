# The thesis's controller on the youBot (SPEC 4.1, 4.2). Every number: where it comes from.
type: baseline
robot: youbot
name: baseline_youbot
base: mobile              # the arm-only experiments lock the base in the experiment (start.base_locked: true)
wdls:
  # Task-space weight: position rows 1, rotation rows 0 ("rotation rows 0 on the 5-DOF arms, i.e. position only",
  # SPEC 4.1 / the thesis).
  Wx: [1, 1, 1, 0, 0, 0]
  # Joint-space weight: identity (KDL's default weight_js; the thesis set no joint weight).
  Wq: [1, 1, 1, 1, 1]
  # Damping: not given by the thesis. KDL's default is 0 (undamped pseudo-inverse); wbqp uses 0.01 m so that the arm
  # stays bounded if s_min falls below s_l before the base has taken over (at s_min = s_l = 0.01 the gain
  # s / (s^2 + lambda^2) is halved).
  lambda: 0.01
split:
  s_low: 0.01             # s_l, thesis code (SPEC 4.2)
  s_high: 0.085           # s_h, thesis code (SPEC 4.2); a later production version used 0.07 / 0.12
  obstacles: false        # the youBot experiments of the thesis used the singular-value split only
# Uniform scaling of the command into the joint and base velocity limits (robot YAML): not in the thesis (its
# robot drivers clipped per joint); scaling keeps the direction of the motion.
scale_to_velocity_limits: true
