"""The one interface both resolvers implement (the thesis's split + WDLS baseline and the task-priority QP).

A resolver turns the desired end-effector twist into joint velocities for every joint, base included::

    out = resolver.solve(inp)        # ResolverInput -> ResolverOutput, never raises (see safe_solve)

``inp.q`` is the configuration as the controller believes it (odometry for the base), in the public layout
q = [x, y, yaw, arm...]; ``out.qd`` is in the same layout with the base velocity in world (odom) axes. A base
driver wants it in ``base_link`` axes: :func:`base_twist_in_base_axes`.
"""

from __future__ import annotations

import abc
import math
import time
from dataclasses import dataclass, field
from enum import IntEnum

import numpy as np

from wbqp.jit import kernel


class Status(IntEnum):
    """Outcome of one resolver call; stored per tick in run files as the integer code."""

    OK = 0  #: the command realises the desired twist (within the resolver's own damping)
    DEGRADED = 1  #: a safe command that does not fully realise the twist (limits, slack, split scaling)
    STOPPED = 2  #: zero (or braking) command: motion declared impossible, infeasible problem or internal error


STATUS_LEGEND = {int(s): s.name.lower() for s in Status}

#: the status reason of a desired twist scaled down to what the robot can produce (:func:`clamp_twist`)
TWIST_CLAMPED = "twist clamped to what the robot can do"
#: a joint position farther than this beyond its limit [rad or m] is outside it (:class:`InputCheck`, and the
#: joint-limit violations of ``wbqp.experiment.analysis.metrics``)
LIMIT_TOL = 1e-6


@dataclass
class ResolverInput:
    """What a resolver sees at one tick (all arrays are owned by the caller and reused between ticks).

    Attributes:
        t: time [s].
        dt: control period [s].
        q: believed configuration (nq,), public layout.
        qd_prev: previous command (nv,) [m/s, rad/s].
        twist: desired tool-frame twist (6,) = [v (m/s); w (rad/s)], world-aligned, at the tool frame origin.
        x_ref: reference tool position (3,) [m], world (odom) frame.
        R_ref: reference tool orientation (3, 3), world (odom) frame.
        obstacle_points: (n, 2) scanner hit points in the world (odom) frame [m], as the controller believes
            them (hits in the scanner frame mapped through the believed base pose). Empty (0, 2) without a scan.
        scan_angles: (B,) beam angles in the scanner frame [rad] (empty without a scanner).
        scan_ranges: (B,) ranges [m] as REP 117 gives them: +inf = no return within range_max, -inf = nearer than
            range_min, NaN = invalid (:class:`~wbqp.scan.monitor.ScanMonitor`).
        scan_time: time [s] the scan was taken (the loop stamps it); NaN = not stamped, its age is not checked.
        scan_fault: an upstream verdict on the scan, "" when none: the localiser's FAULT (a frozen scan, or one no
            pose near the prediction explains, :mod:`wbqp.scan.localiser`); :class:`ScanMonitor` reports it as the
            tick's scan fault.
    """

    t: float
    dt: float
    q: np.ndarray
    qd_prev: np.ndarray
    twist: np.ndarray
    x_ref: np.ndarray
    R_ref: np.ndarray
    obstacle_points: np.ndarray = field(default_factory=lambda: np.zeros((0, 2)))
    scan_angles: np.ndarray = field(default_factory=lambda: np.zeros(0))
    scan_ranges: np.ndarray = field(default_factory=lambda: np.zeros(0))
    scan_time: float = math.nan
    scan_fault: str = ""


@dataclass(slots=True)
class ResolverOutput:
    """A command and how it was obtained (its four fields only: one is made every tick).

    Attributes:
        qd: joint velocities (nv,), public layout, base in world axes.
        status: :class:`Status`.
        reason: empty when OK; else a short human-readable cause ("m_cap + b_cap < 0.05", "qp infeasible"...).
        info: scalar diagnostics for the run file (e.g. ``s_min``, ``m_cap``, ``b_cap``, ``d_obs``, ``slack``).
    """

    qd: np.ndarray
    status: Status = Status.OK
    reason: str = ""
    info: dict[str, float] = field(default_factory=dict)


class Resolver(abc.ABC):
    """Differential inverse kinematics of the whole body: desired twist -> joint velocities.

    Every resolver derives from it: the shipped ones (baseline, QP, placo), the safety filter, the bench's
    recording proxy and any registered or wrapping one. ``name``: what run files and tables call it. ``kind``: the
    registered controller type it is built from (``baseline`` | ``qp``; a wrapper gives its inner resolver's), the
    executor of ``executor.by_controller`` a resolver object runs with; None for a type that is not registered.
    ``base_locked``: the resolver holds the base (it commands zero base velocity whatever the robot allows)."""

    name: str = "resolver"
    kind: str | None = None
    base_locked: bool = False

    def set_scene(self, scene, localised: bool = False) -> None:
        """The known map (a :class:`~wbqp.world.Scene` in the odom frame the controller believes), for a resolver
        whose constraints use one; the others ignore it. ``localised``: the robot localises in this scene (the
        experiment's ``localisation:`` with the scene as its map, :meth:`wbqp.tasks.base.Term.set_scene`)."""

    @abc.abstractmethod
    def reset(self, q0: np.ndarray) -> None:
        """Prepare for a new run starting at ``q0`` (clear warm starts, filters, latched states)."""

    @abc.abstractmethod
    def solve(self, inp: ResolverInput) -> ResolverOutput:
        """One tick. Must return a safe command and a status; exceptions are a bug (see :func:`safe_solve`)."""


def safe_solve(resolver: Resolver, inp: ResolverInput, check: InputCheck | None = None
               ) -> tuple[ResolverOutput, float]:
    """Call ``resolver.solve`` so that nothing escapes the control loop; returns (output, wall time [us]).

    With ``check`` (:class:`InputCheck`, the loop's and the ROS controller's), an input that is not finite is a
    zero command with ``Status.STOPPED`` before the resolver is called, and a joint beyond its limit makes the
    status at least DEGRADED. An exception, a wrong shape or a non-finite command becomes a zero command with
    ``Status.STOPPED``.
    """
    t0 = time.perf_counter()
    why = check.stop_reason(inp) if check is not None else ""
    if why:
        return ResolverOutput(np.zeros_like(inp.q), Status.STOPPED, why), (time.perf_counter() - t0) * 1e6
    try:
        out = resolver.solve(inp)
        if out.qd.shape != inp.q.shape or not finite_vector(out.qd):
            out = ResolverOutput(np.zeros_like(inp.q), Status.STOPPED, "resolver returned a non-finite command")
    except Exception as exc:  # noqa: BLE001 - the loop never raises: reported as a status
        out = ResolverOutput(np.zeros_like(inp.q), Status.STOPPED, f"resolver error: {type(exc).__name__}: {exc}")
    if check is not None and out.status != Status.STOPPED:
        beyond = check.limit_reason(inp.q)
        if beyond:
            out.status = Status.DEGRADED
            out.reason = f"{out.reason}; {beyond}" if out.reason else beyond
    return out, (time.perf_counter() - t0) * 1e6


class InputCheck:
    """The checks of a resolver input that no resolver may skip, made by :func:`safe_solve` for every resolver
    (the baseline, the QP, a safety filter, any registered one):

    - the believed configuration ``q``, the desired twist, the reference pose, the previous command, ``t`` and
      ``dt`` must be finite: else STOPPED, zero command, a reason that names the input and its entry
      (``"believed configuration q[4] (arm_joint_2) is not finite (nan)"``), and the resolver is not called;
    - a joint beyond a position limit by more than :data:`LIMIT_TOL` is never OK: the status is at least
      DEGRADED, the reason names the joint, its position, the limit and by how much (``"arm_joint_2 beyond its
      limit: 3.14 > 2.62 (+0.52)"``, radians or metres).

    ``robot``: the :class:`~wbqp.robots.RobotModel` (names and limits). The buffers are allocated once: a tick
    that passes both checks allocates nothing."""

    def __init__(self, robot):
        self.names = list(robot.joint_names)
        self.q_lower = np.array(robot.q_lower, dtype=float)
        self.q_upper = np.array(robot.q_upper, dtype=float)
        self._lo = self.q_lower - LIMIT_TOL
        self._hi = self.q_upper + LIMIT_TOL
        self._bad = np.zeros(len(self.names), bool)
        self._tmp = np.zeros(len(self.names), bool)

    def stop_reason(self, inp: ResolverInput) -> str:
        """"" when every input of ``inp`` the resolvers use is finite, else which is not (class docstring)."""
        q = inp.q
        if q.shape != self._bad.shape:
            return f"believed configuration q has shape {q.shape}, expected ({self._bad.shape[0]},)"
        try:  # the usual tick: one call (arrays of other types or shapes: the checks below say what is wrong)
            usual = _finite_inputs(q, inp.twist, inp.x_ref, inp.R_ref, inp.qd_prev)
        except Exception:  # noqa: BLE001 - never escapes the loop
            usual = False
        if usual and math.isfinite(inp.t) and math.isfinite(inp.dt):
            return ""
        np.isfinite(q, out=self._tmp)
        if not self._tmp.all():
            k = int(np.argmin(self._tmp))
            return f"believed configuration q[{k}] ({self.names[k]}) is not finite ({q[k]})"
        for what, arr in (("desired twist", inp.twist), ("reference position x_ref", inp.x_ref),
                          ("reference orientation R_ref", inp.R_ref), ("previous command qd_prev", inp.qd_prev)):
            # the sum is a scalar (no array per tick); it overflows only for entries near 1e308, checked one by one
            if not math.isfinite(float(arr.sum())) and not np.all(np.isfinite(arr)):
                k = int(np.flatnonzero(~np.isfinite(arr.ravel()))[0])
                return f"{what}[{k}] is not finite ({arr.ravel()[k]})"
        if not (math.isfinite(inp.t) and math.isfinite(inp.dt)):
            return f"tick time t = {inp.t} or period dt = {inp.dt} is not finite"
        return ""

    def limit_reason(self, q: np.ndarray) -> str:
        """"" when every joint of ``q`` is within its limits (+- :data:`LIMIT_TOL`), else the first one outside."""
        if _within(q, self._lo, self._hi):
            return ""
        bad = self._bad
        np.less(q, self._lo, out=bad)
        np.greater(q, self._hi, out=self._tmp)
        bad |= self._tmp
        if not bad.any():
            return ""
        k = int(np.argmax(bad))
        n = int(np.count_nonzero(bad))
        more = f" (and {n - 1} more)" if n > 1 else ""
        if q[k] < self.q_lower[k]:
            return (f"{self.names[k]} beyond its limit: {q[k]:.4g} < {self.q_lower[k]:.4g} "
                    f"({q[k] - self.q_lower[k]:+.3g}){more}")
        return f"{self.names[k]} beyond its limit: {q[k]:.4g} > {self.q_upper[k]:.4g} ({q[k] - self.q_upper[k]:+.3g}){more}"


@kernel
def finite_vector(a: np.ndarray) -> bool:
    """Whether every entry of the vector ``a`` is finite."""
    for v in a:
        if not math.isfinite(v):
            return False
    return True


@kernel
def finite_matrix(a: np.ndarray) -> bool:
    """Whether every entry of the matrix ``a`` (2-d) is finite."""
    for i in range(a.shape[0]):
        for j in range(a.shape[1]):
            if not math.isfinite(a[i, j]):
                return False
    return True


@kernel
def _finite_inputs(q: np.ndarray, twist: np.ndarray, x_ref: np.ndarray, R_ref: np.ndarray,
                   qd_prev: np.ndarray) -> bool:
    """Whether every entry of the arrays :meth:`InputCheck.stop_reason` checks is finite (one call)."""
    return (finite_vector(q) and finite_vector(twist) and finite_vector(x_ref) and finite_vector(qd_prev)
            and finite_matrix(R_ref))


@kernel
def _within(q: np.ndarray, lo: np.ndarray, hi: np.ndarray) -> bool:
    """Whether lo <= q <= hi entry by entry (a NaN is within: :meth:`InputCheck.limit_reason` compares as numpy's
    ``less`` and ``greater`` do)."""
    for i in range(q.shape[0]):
        if q[i] < lo[i] or q[i] > hi[i]:
            return False
    return True


def base_twist_in_base_axes(q: np.ndarray, qd: np.ndarray) -> np.ndarray:
    """The base part of ``qd`` (world axes) in ``base_link`` axes: [vx_b, vy_b, wz] = [R(yaw)^T (xdot, ydot), yawdot]."""
    c, s = np.cos(q[2]), np.sin(q[2])
    return np.array([c * qd[0] + s * qd[1], -s * qd[0] + c * qd[1], qd[2]])


def base_twist_in_world_axes(q: np.ndarray, v_base: np.ndarray) -> np.ndarray:
    """Inverse of :func:`base_twist_in_base_axes`: [xdot, ydot, yawdot] = [R(yaw) (vx_b, vy_b), wz]."""
    c, s = np.cos(q[2]), np.sin(q[2])
    return np.array([c * v_base[0] - s * v_base[1], s * v_base[0] + c * v_base[1], v_base[2]])


def twist_caps(robot) -> tuple[float, float]:
    """Upper bounds (linear [m/s], angular [rad/s]) of the tool twist the robot can produce within its velocity
    limits, from the kinematic chain alone: |w| <= sum of the revolute joints' limits, |v| <= the base's
    hypot(vx_max, vy_max) + the prismatic joints' limits + each revolute joint's limit times an upper bound of its
    distance to the tool (the sum of the joint-origin offsets and the tool offset after it along the chain). A
    locked joint (limit 0, as everywhere in wbqp) adds nothing; a joint without a limit (inf: a continuous URDF
    joint without ``<limit>``) makes the bound infinite. Loose, but what lies beyond it is impossible."""
    model = robot.pin_model
    fid = robot.frame_id(robot.tool_frame)
    frame = model.frames[fid]
    chain = [j for j in model.supports[frame.parentJoint] if j > 0]
    dist_after = [0.0] * len(chain)
    acc = float(np.linalg.norm(frame.placement.translation))
    for i in range(len(chain) - 1, -1, -1):
        dist_after[i] = acc
        acc += float(np.linalg.norm(model.jointPlacements[chain[i]].translation))
    v_max = np.asarray(robot.v_max, dtype=float)
    lin = ang = 0.0
    for i, j in enumerate(chain):
        jm = model.joints[j]
        vm = v_max[jm.idx_v:jm.idx_v + jm.nv]
        if jm.nv == 3:  # the planar base: PX, PY, RZ
            lin += math.hypot(vm[0], vm[1]) + vm[2] * dist_after[i]
            ang += vm[2]
        elif jm.nv == 1 and jm.shortname().startswith("JointModelP"):  # prismatic
            lin += vm[0]
        elif jm.nv == 1:
            lin += vm[0] * dist_after[i]
            ang += vm[0]
        else:
            return math.inf, math.inf
    return lin, ang


def clamp_twist(twist: np.ndarray, caps: tuple[float, float], out: np.ndarray) -> bool:
    """``twist`` (6,) = [v; w] with |v| and |w| scaled down to ``caps`` (:func:`twist_caps`) into ``out``;
    True when it had to be clamped (``out`` is then the command to use), False when it is within the caps
    (``out`` untouched) or not finite (left to the resolver's own checks)."""
    a, b, c, d, e, f = twist.tolist()  # one call for the six floats
    v = math.hypot(a, b, c)
    w = math.hypot(d, e, f)
    if not (v > caps[0] or w > caps[1]) or not (math.isfinite(v) and math.isfinite(w)):
        return False
    out[:] = twist
    if v > caps[0]:
        out[:3] *= caps[0] / v
    if w > caps[1]:
        out[3:] *= caps[1] / w
    return True
