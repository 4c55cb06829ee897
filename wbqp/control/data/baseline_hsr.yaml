# The thesis's controller on the HSR, obstacle-aware split (SPEC 4.1, 4.2). Every number: where it comes from.
type: baseline
robot: hsr
name: baseline_hsr
base: mobile
wdls:
  # Position only, as for the youBot: the HSR arm has 5 joints (SPEC 4.1: rotation rows 0 on the 5-DOF arms).
  Wx: [1, 1, 1, 0, 0, 0]
  # Identity joint weight (KDL default; the thesis set none). Units mix m (arm_lift) and rad (the others).
  Wq: [1, 1, 1, 1, 1]
  lambda: 0.01            # not in the thesis (KDL default 0); same choice as the youBot config
split:
  s_low: 0.15             # s_l, thesis code for the HSR (SPEC 4.2)
  s_high: 0.25            # s_h, thesis code for the HSR (SPEC 4.2)
  obstacles: true         # the HSR used the obstacle-aware split (SPEC 4.2)
  d_low: 0.05             # d_l [m], thesis code (SPEC 4.2)
  d_high: 0.15            # d_h [m], thesis code (SPEC 4.2)
  abort_threshold: 0.05   # abort when m_cap + b_cap < 0.05, thesis code (SPEC 4.2)
  # "Front beams" (SPEC 4.2: d = min over the front beams of range * cos(angle)) is not defined further by the
  # thesis; wbqp's reading: beams within +-90 deg whose hit lies in the base's forward corridor, |r sin a| <= the
  # footprint radius 0.23 m (robot YAML), so that objects beside the robot do not count as "in front".
  front_half_angle: 1.5707963267948966
  corridor_half_width: 0.23
scale_to_velocity_limits: true   # not in the thesis (see baseline_youbot.yaml)
