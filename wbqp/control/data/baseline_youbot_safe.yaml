# The thesis's controller on the youBot (baseline_youbot.yaml, with the obstacle-aware split of SPEC 4.2) inside the
# safety filter (wbqp/control/safety.py, issue 18): each command is projected onto the hard safety rows, the same
# rows as the QP's (qp_youbot.yaml). Not the thesis's controller: the shipped comparisons use baseline_youbot.yaml;
# this one is the baseline a robot could run (the fault-injection suite, tests/control/test_fault_injection.py).
type: baseline
robot: youbot
name: baseline_youbot_safe
base: mobile
wdls:                     # as baseline_youbot.yaml
  Wx: [1, 1, 1, 0, 0, 0]
  Wq: [1, 1, 1, 1, 1]
  lambda: 0.01
split:
  s_low: 0.01             # s_l, s_h as baseline_youbot.yaml
  s_high: 0.085
  obstacles: true         # the split reads the scan (b_cap from the front distance; a scan fault gives b_cap = 0)
scale_to_velocity_limits: true
safety_filter:
  tolerance: 1.0e-6       # [m/s, rad/s] a larger change of the baseline's command is reported (DEGRADED)
  constraints:            # the format and the numbers of qp_youbot.yaml's constraints (docs/qp.md)
    velocity: {scale: 1.0, base_axes: true}
    joint_position: {gain: 0.5}
    base_obstacles: {d_s: 0.05, d_i: 0.30, xi: 0.20, sectors: 8, resolution: 0.025, window: 5.0, decay: 10.0,
                     clear_no_return: false, extrapolate: 0.8, max_scan_age: 0.2,
                     max_invalid: 0.95}
    arm_obstacles:        # the arm against what the base laser sees: scan points as 1 m vertical prisms
      {source: scan, scan_height: 1.0, d_s: 0.02, d_i: 0.15, xi: 0.10, max_rows: 12}
