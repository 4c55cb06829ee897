# The thesis's controller on PAL's TIAGo (built-in robot `tiago`; the thesis never ran it): the obstacle-aware
# split of the HSR (SPEC 4.1, 4.2) with wbqp's choice of thresholds for this arm. Every number: where it comes from.
type: baseline
robot: tiago
name: baseline_tiago
base: mobile
wdls:
  # Position only, as on the thesis's robots (SPEC 4.1); TIAGo's arm has 7 joints plus the torso lift.
  Wx: [1, 1, 1, 0, 0, 0]
  # Identity joint weight (KDL default) over [torso_lift, arm_1..arm_7]; units mix m (torso) and rad.
  Wq: [1, 1, 1, 1, 1, 1, 1, 1]
  lambda: 0.01            # as the youBot and HSR configs (not in the thesis)
split:
  # s_l, s_h: wbqp's choice. The smallest position singular value of TIAGo's arm is 0.24 m/rad at `home` and
  # 0.10 / 0.30 / 0.49 m/rad at the 5th / 50th / 95th percentile of random configurations (margin 0.2 rad):
  # the HSR's thresholds (0.15, 0.25) sit in the same place of that range.
  s_low: 0.15
  s_high: 0.25
  obstacles: true         # obstacle-aware split, as the thesis's HSR (SPEC 4.2)
  d_low: 0.05             # d_l [m], thesis code for the HSR (SPEC 4.2)
  d_high: 0.15            # d_h [m], thesis code for the HSR (SPEC 4.2)
  abort_threshold: 0.05   # abort when m_cap + b_cap < 0.05, thesis code (SPEC 4.2)
  # front beams: within +-90 deg and inside the base's forward corridor, |r sin a| <= the footprint radius 0.27 m
  front_half_angle: 1.5707963267948966
  corridor_half_width: 0.27
scale_to_velocity_limits: true   # not in the thesis (see baseline_youbot.yaml)
