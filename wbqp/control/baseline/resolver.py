"""The baseline resolver: the thesis's linear split (SPEC 4.2) + WDLS for the arm (SPEC 4.1).

The obstacle distance d of the split (:func:`~wbqp.control.baseline.split.front_distance`) reads the finite ranges, each -inf
beam at the place its obstacle can be and no beam whose hit lies inside the footprint (the robot itself; info
``own_points``): :class:`~wbqp.scan.beams.BeamGeometry`.

Per tick, with the believed configuration q and the desired tool twist [v; w] (world axes)::

    s      = singular values of Wx J_arm Wq,  s_min over the weighted rows            (wdls)
    split  = split_velocity(s_min, params, d)   -> v_ee = a v, v_b = b v                  (split)
    base   : qd_base = [v_b,x, v_b,y, 0]        (translation only, world axes; the base does not rotate; the z share
             of v_b, which a planar base cannot realise, is handed back to the arm)
    arm    : qd_arm  = WDLS(J_arm, [v; w] - J_base qd_base)   (v_ee relative to the moving base, rotation to the arm)

With the base locked (``robot.base_locked`` or ``base: locked``, or both translation limits 0) the whole twist goes to
the arm (no split). A joint whose velocity limit is 0 is locked, as everywhere in wbqp: a locked arm joint's column
of J_arm is zeroed before the SVD (the WDLS and s_min use the other joints; its command is 0), and a locked base
axis (a differential drive's vy = 0) is taken out of the base command in base axes before the arm gets the rest.
Optionally (``scale_to_velocity_limits``) the command is scaled uniformly so that no joint exceeds its velocity limit
(the base's in base axes, as the robot YAML gives them; direction kept; status DEGRADED). Aborted split -> zero command, STOPPED.

With the obstacle-aware split, the scan's health is checked first (:class:`~wbqp.scan.monitor.ScanMonitor`,
``split.max_scan_age`` [s] and ``split.max_invalid``): a missing, stale, blind (NaN), blocked (-inf), implausible
or frozen scan is unknown space, not free space (an all-+inf scan, REP 117's no return within range, is free space), so
b_cap = 0 for the tick (the base stops, the arm takes the twist while m_cap allows it) -> DEGRADED with
the fault as the reason; a fault before the first usable scan -> STOPPED. A desired twist beyond what the robot
can produce (:func:`~wbqp.control.interface.twist_caps`) is scaled down to it -> DEGRADED.

Controller YAML (``type: baseline``; see ``data/baseline_youbot.yaml`` for a documented example)::

    type: baseline
    robot: youbot                 # optional; must match the experiment's robot when given
    name: baseline_youbot         # optional
    base: mobile                  # mobile | locked
    wdls: {Wx: [1, 1, 1, 0, 0, 0], Wq: [1, 1, 1, 1, 1], lambda: 0.01,   # diagonals or full matrices
           damping: all, eps: 1.0e-12}   # all (SPEC 4.1) | kdl (KDL's CartToJnt: damp only s < eps, eps 1e-5)
    split: {s_low: 0.01, s_high: 0.085, obstacles: false, d_low: 0.05, d_high: 0.15, abort_threshold: 0.05,
            front_half_angle: 1.5708, corridor_half_width: 0.0, max_scan_age: 0.2, max_invalid: 0.95}
    scale_to_velocity_limits: true
"""

from __future__ import annotations

import numpy as np

from wbqp.config import Node
from wbqp.control.baseline.split import SplitParams, front_distance, split_velocity
from wbqp.control.baseline.wdls import DAMPING_MODES, WDLSSolver
from wbqp.control.interface import (
    TWIST_CLAMPED,
    Resolver,
    ResolverInput,
    ResolverOutput,
    Status,
    base_twist_in_base_axes,
    base_twist_in_world_axes,
    clamp_twist,
    twist_caps,
)
from wbqp.scan.beams import BeamGeometry, own_intervals
from wbqp.scan.monitor import ScanMonitor


class BaselineResolver(Resolver):
    """Split + WDLS (see the module doc). ``robot``: a :class:`~wbqp.robots.RobotModel`."""

    kind = "baseline"

    def __init__(self, robot, wdls: WDLSSolver, split: SplitParams, base_locked: bool = False,
                 scale_to_velocity_limits: bool = True, name: str = "baseline", max_scan_age: float = 0.2,
                 max_invalid: float = 0.95):
        self.robot = robot
        self.name = name
        self.wdls = wdls
        self.split = split
        vmax = np.asarray(robot.v_max, dtype=float)
        self.base_locked = bool(base_locked or robot.base_locked or (vmax[0] == 0.0 and vmax[1] == 0.0))
        #: arm joints (indices into the arm's columns) and base translation axes (base axes x, y) that are locked
        self._arm_locked = np.flatnonzero(vmax[3:] == 0.0)
        self._base_axis_locked = [k for k in (0, 1) if vmax[k] == 0.0]
        self.scale_to_velocity_limits = scale_to_velocity_limits
        self._fid = robot.frame_id(robot.tool_frame)
        self._qd_base = np.zeros(3)
        self._twist_arm = np.zeros(6)
        self._v_cap = np.where(robot.v_max > 0, robot.v_max, np.inf)
        self._axes = np.zeros(robot.nv)
        self._caps = twist_caps(robot)
        self._twist = np.zeros(6)
        self.monitor = self.beams = None
        if split.obstacles and robot.scanner is not None and not self.base_locked:
            self.monitor = ScanMonitor(robot.scanner, max_scan_age, max_invalid, inside=own_intervals(robot))
            self.beams = BeamGeometry(robot)

    def reset(self, q0: np.ndarray) -> None:
        """A new run: no usable scan seen yet (the split itself is stateless)."""
        if self.monitor is not None:
            self.monitor.reset()

    def solve(self, inp: ResolverInput) -> ResolverOutput:
        """One tick (module doc)."""
        robot = self.robot
        robot.update(inp.q)
        J = robot.frame_jacobian_cached(self._fid)
        J_arm = J[:, 3:]
        if self._arm_locked.size:
            J_arm[:, self._arm_locked] = 0.0  # a locked joint takes no part (the Jacobian is the resolver's copy)
        twist = inp.twist
        clamped = clamp_twist(twist, self._caps, self._twist)
        if clamped:
            twist = self._twist
        s = self.wdls.decompose(J_arm)
        s_min = self.wdls.s_min(s)
        info = {"s_min": s_min, "m_cap": 1.0, "b_cap": float("nan"), "d_obs": float("nan")}
        qd = np.zeros(robot.nv)
        qb = self._qd_base
        qb[:] = 0.0
        fault = ""
        if not self.base_locked:
            d = float("inf")
            if self.monitor is not None:
                fault = self.monitor.check(inp)
                if fault and not self.monitor.started:
                    return ResolverOutput(qd, Status.STOPPED,
                                          f"{fault} since the start: no usable scan yet", info)
            if fault:
                d = float("nan")  # unknown: b_cap = 0
            elif self.split.obstacles:
                ranges = inp.scan_ranges
                if self.beams is not None and ranges.shape[0] == self.beams.beams:
                    own = self.beams.own(ranges)
                    info["own_points"] = float(np.count_nonzero(own))
                    ranges = self.beams.effective(ranges, own)
                d = front_distance(inp.scan_angles, ranges, self.split.front_half_angle,
                                   self.split.corridor_half_width)
                info["d_obs"] = d
            sp = split_velocity(s_min, self.split, d)
            info["m_cap"], info["b_cap"] = sp.m_cap, sp.b_cap
            if sp.aborted:
                why = f"m_cap + b_cap < {self.split.abort_threshold:g}: motion impossible"
                return ResolverOutput(qd, Status.STOPPED, f"{fault}: {why}" if fault else why, info)
            qb[0] = sp.base_share * twist[0]
            qb[1] = sp.base_share * twist[1]
            if self._base_axis_locked:  # out of the command in base axes, back to world axes (the arm takes the rest)
                v_base = base_twist_in_base_axes(inp.q, qb)
                v_base[self._base_axis_locked] = 0.0
                qb[:] = base_twist_in_world_axes(inp.q, v_base)
        ta = self._twist_arm
        np.subtract(twist, J[:, :3] @ qb, out=ta)
        qd[3:] = self.wdls.apply(ta)
        if self._arm_locked.size:
            qd[3 + self._arm_locked] = 0.0  # exact already for a diagonal Wq; a full Wq could mix it in
        qd[:3] = qb
        status, reason = Status.OK, ""
        if self.scale_to_velocity_limits:
            axes = self._axes
            axes[:3] = base_twist_in_base_axes(inp.q, qd)  # the base limits act in base axes (vx, vy, wz)
            axes[3:] = qd[3:]
            ratio = np.max(np.abs(axes) / self._v_cap)
            if ratio > 1.0:
                qd /= ratio
                status, reason = Status.DEGRADED, f"scaled by 1/{ratio:.3g} to the velocity limits"
        for why in (f"{fault}: base stopped" if fault else "", TWIST_CLAMPED if clamped else ""):
            if why:
                status, reason = Status.DEGRADED, f"{reason}; {why}" if reason else why
        return ResolverOutput(qd, status, reason, info)


def baseline_from_node(node: Node, robot) -> BaselineResolver:
    """Build a :class:`BaselineResolver` from a controller YAML node (format in the module doc)."""
    node.check_keys(["type", "robot", "name", "base", "wdls", "split", "scale_to_velocity_limits", "description"])
    w = node.child("wdls")
    w.check_keys(["Wx", "Wq", "lambda", "damping", "eps"])
    damping = w.string("damping", "all", choices=DAMPING_MODES)
    solver = WDLSSolver(w.weight("Wx", 6, definite=False), w.weight("Wq", robot.n_arm, definite=True),
                        w.number("lambda", 0.0, quantity="damping"),
                        damping, w.number("eps", 1e-5 if damping == "kdl" else 1e-12, min=0.0, strict_min=True,
                                          quantity="singular_value"))
    sp = node.child("split")
    sp.check_keys(["s_low", "s_high", "obstacles", "d_low", "d_high", "abort_threshold", "front_half_angle",
                   "corridor_half_width", "max_scan_age", "max_invalid"])
    s_low = sp.number("s_low", quantity="singular_value")
    s_high = sp.number("s_high", quantity="singular_value")
    if s_high <= s_low:
        raise sp.error("s_high", f"expected a number > s_low = {s_low}, got {s_high}")
    d_low = sp.number("d_low", 0.05, quantity="length")
    d_high = sp.number("d_high", 0.15, quantity="length")
    if d_high <= d_low:
        raise sp.error("d_high", f"expected a number > d_low = {d_low}, got {d_high}")
    params = SplitParams(s_low, s_high, sp.boolean("obstacles", False), d_low, d_high,
                         sp.number("abort_threshold", 0.05, min=0.0, max=2.0),  # m_cap + b_cap is in [0, 2]
                         sp.number("front_half_angle", float(np.pi / 2), min=0.0, max=float(np.pi), quantity="angle"),
                         sp.number("corridor_half_width", 0.0, quantity="length"))
    if node.raw("base", None) == "fixed":  # the old name of locked
        raise node.error("base", "renamed: the value fixed is now locked")
    base = node.string("base", "mobile", choices=("mobile", "locked"))
    return BaselineResolver(robot, solver, params, base_locked=base == "locked",
                            scale_to_velocity_limits=node.boolean("scale_to_velocity_limits", True),
                            name=node.string("name", "baseline"),
                            max_scan_age=sp.number("max_scan_age", 0.2, min=0.0, strict_min=True, quantity="duration"),
                            max_invalid=sp.number("max_invalid", 0.95, quantity="ratio"))
