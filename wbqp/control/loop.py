"""The closed loop: reference -> executor -> resolver -> simulator -> scanner, recorded every tick.

One tick at time t = k dt (:func:`run_loop`)::

    scan     = scanner.scan(q_true)                           stamped t (inp.scan_time: the resolvers check its age)
    q        = q_odom, or with a localiser (wbqp.scan.localiser) q_odom with the base pose it believes in the map:
               est = localiser.update(t, q_odom[:3], scan)    (odometry predicts, the scan corrects); its FAULT is
                                                              the tick's scan fault (inp.scan_fault)
               hits mapped to the believed frame through scanner.pose(q)
    p, R     = tool pose from q                               (what the controller believes)
    cmd      = executor.command(t, p, R)                      desired twist, reference pose, done? (Executor protocol)
    out, us  = safe_solve(resolver, input)                    input: cmd's twist and reference copied in;
                                                              never raises; a NaN reference -> STOPPED
                                                              (both steps: :func:`control_tick`)
    record   (true, odometry and believed poses, command, status, diagnostics, localisation, scan every
             ``scan_every`` ticks)
    stop when cmd.done ("reached") or, with ``end_on_stop``, when the status is STOPPED ("stopped: reason");
             an executor exception or a non-finite reference or pose is a STOPPED tick too
    sim.step(out.qd)                                          the base part from the believed axes to odom's:
                                                              R(yaw_odom - yaw) [qd_x, qd_y] (the same base-axis
                                                              command, :func:`to_odom_axes`)

Recording arrays are allocated once for the whole run (``max_time / dt + 1`` rows) and trimmed at the end
(:class:`Recorder`); the keys are the required and optional keys of ``docs/runfile.md``. Nothing is allocated per
tick by the loop itself (the localiser's match allocates its result).
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np
import pinocchio as pin

from wbqp.control.executors import Command, Executor
from wbqp.control.interface import InputCheck, ResolverInput, ResolverOutput, Status, safe_solve
from wbqp.jit import kernel
from wbqp.scan.polar import beams_to_points

#: the localiser's status codes (wbqp.scan.localiser.LocalisationStatus) recorded per tick: OK 0, DEGRADED 1, FAULT 2
LOC_FAULT = 2

KNOWN_INFO = ("s_min", "m_cap", "b_cap", "d_obs")


@dataclass
class LoopResult:
    """``arrays``: the run-file arrays (without ``meta``); ``outcome``: "reached", "timeout" or "stopped: <reason>"."""

    arrays: dict[str, np.ndarray]
    outcome: str
    ticks: int


class Recorder:
    """Preallocated per-tick arrays (T_max rows) of the run-file keys; :meth:`tick` records one tick."""

    def __init__(self, T: int, nq: int, beams: int, scan_rows: int, localised: bool = False):
        self.a = {"t": np.zeros(T), "q_true": np.zeros((T, nq)), "q_odom": np.zeros((T, nq)),
                  "qd_cmd": np.zeros((T, nq)), "ee_true": np.zeros((T, 7)), "ee_believed": np.zeros((T, 7)),
                  "ee_ref": np.zeros((T, 7)), "status": np.zeros(T, np.int8), "tick_us": np.zeros(T),
                  "twist_cmd": np.zeros((T, 6)), "reason_code": np.zeros(T, np.int16),
                  "ref_valid": np.zeros(T, bool), "waypoint": np.full(T, -1, np.int32),
                  "clearance_base": np.full(T, np.nan), "clearance_arm": np.full(T, np.nan), "scan_t": np.zeros(scan_rows),
                  "scan_points": np.full((scan_rows, beams, 2), np.nan, np.float32)}
        for key in KNOWN_INFO:
            self.a[key] = np.full(T, np.nan)
        if localised:  # the believed configuration (the localised base), its standard deviations and status
            self.a.update({"q_believed": np.zeros((T, nq)), "loc_std": np.full((T, 3), np.nan),
                           "loc_status": np.zeros(T, np.int8), "loc_reason_code": np.zeros(T, np.int16),
                           "loc_inliers": np.full(T, np.nan), "loc_residual": np.full(T, np.nan)})
        self.T = T
        self.extra: dict[str, np.ndarray] = {}
        self.reasons = {"": 0}
        self.loc_reasons = {"": 0}

    def tick(self, k: int, t: float, q_true: np.ndarray, q_odom: np.ndarray, cmd: Command, out: ResolverOutput,
             us: float) -> None:
        """Row ``k``: time, configurations, the command (twist, reference, waypoint) and the resolver's output (the
        tool poses ``ee_true``, ``ee_believed`` are written by the caller with :func:`pose7`)."""
        a = self.a
        a["t"][k], a["q_true"][k], a["q_odom"][k], a["qd_cmd"][k] = t, q_true, q_odom, out.qd
        a["ee_ref"][k, :3] = cmd.x_ref
        quaternion_xyzw(cmd.R_ref, a["ee_ref"][k, 3:])
        a["status"][k], a["tick_us"][k], a["twist_cmd"][k], a["ref_valid"][k] = int(out.status), us, cmd.twist, cmd.valid
        a["waypoint"][k] = cmd.waypoint
        self.info(k, out.info)
        self.reason(k, out.reason)

    def info(self, k: int, info: dict[str, float]) -> None:
        for key, value in info.items():
            arr = self.a.get(key) if key in KNOWN_INFO else self.extra.get(key)
            if arr is None:
                arr = self.extra[key] = np.full(self.T, np.nan)
            arr[k] = value

    def reason(self, k: int, text: str) -> None:
        code = self.reasons.setdefault(text, len(self.reasons))
        self.a["reason_code"][k] = code

    def localisation(self, k: int, q: np.ndarray, est) -> None:
        """Row ``k`` of the localisation arrays: the believed configuration ``q`` and the estimate ``est``."""
        a = self.a
        a["q_believed"][k] = q
        a["loc_std"][k] = np.sqrt(np.maximum(np.diagonal(est.covariance), 0.0))
        a["loc_status"][k] = int(est.status)
        a["loc_reason_code"][k] = self.loc_reasons.setdefault(est.reason, len(self.loc_reasons))
        if est.match is not None:  # a new scan matched this tick: its quality
            a["loc_inliers"][k], a["loc_residual"][k] = est.match.inlier_share, est.match.residual

    def arrays(self, n: int, n_scans: int) -> dict[str, np.ndarray]:
        out = {k: (v[:n_scans] if k.startswith("scan_") else v[:n]) for k, v in self.a.items()}
        out["reasons"] = np.array(list(self.reasons), dtype=str)
        if "loc_status" in self.a:
            out["loc_reasons"] = np.array(list(self.loc_reasons), dtype=str)
        names = sorted(self.extra)
        out["info_names"] = np.array(names, dtype=str)
        out["info"] = np.column_stack([self.extra[k][:n] for k in names]) if names else np.zeros((n, 0))
        return out


def pose7(M: pin.SE3, out: np.ndarray) -> None:
    """SE3 -> [x, y, z, qx, qy, qz, qw] into ``out``."""
    out[:3] = M.translation
    quaternion_xyzw(M.rotation, out[3:])


@kernel
def quaternion_xyzw(R: np.ndarray, out: np.ndarray) -> None:
    """The unit quaternion [qx, qy, qz, qw] of the rotation matrix ``R`` into ``out`` (4,): Eigen's conversion,
    which ``pin.Quaternion(R)`` runs, in its arithmetic. With t = trace R = R00 + (R11 + R22): t > 0:
    w = sqrt(t + 1) / 2, (x, y, z) = (R21 - R12, R02 - R20, R10 - R01) / (4 w); else, i the largest diagonal entry
    and (i, j, k) cyclic: q_i = sqrt(R_ii - R_jj - R_kk + 1) / 2, w = (R_kj - R_jk) / (4 q_i),
    q_j = (R_ji + R_ij) / (4 q_i), q_k = (R_ki + R_ik) / (4 q_i)."""
    t = R[0, 0] + (R[1, 1] + R[2, 2])
    if t > 0.0:
        t = math.sqrt(t + 1.0)
        out[3] = 0.5 * t
        t = 0.5 / t
        out[0] = (R[2, 1] - R[1, 2]) * t
        out[1] = (R[0, 2] - R[2, 0]) * t
        out[2] = (R[1, 0] - R[0, 1]) * t
        return
    i = 0
    if R[1, 1] > R[0, 0]:
        i = 1
    if R[2, 2] > R[i, i]:
        i = 2
    j = (i + 1) % 3
    k = (j + 1) % 3
    t = math.sqrt(R[i, i] - R[j, j] - R[k, k] + 1.0)
    out[i] = 0.5 * t
    t = 0.5 / t
    out[3] = (R[k, j] - R[j, k]) * t
    out[j] = (R[j, i] + R[i, j]) * t
    out[k] = (R[k, i] + R[i, k]) * t


def tick_count(max_time: float, dt: float) -> int:
    """The most ticks a run of ``max_time`` [s] at ``dt`` [s] records (t = 0 included)."""
    return math.floor(max_time / dt + 1e-9) + 1


def run_loop(robot, resolver, executor: Executor, sim, scanner=None, *, max_time: float, scan_every: int = 10,
             end_on_stop: bool = True,
             clearance: Callable[[np.ndarray], tuple[float, float]] | None = None,
             stall_time: float = 0.0, stall_distance: float = 0.001, localiser=None) -> LoopResult:
    """Run one closed loop from the simulator's current state until reached, stopped or ``max_time`` [s].

    ``sim``: a ``wbqp.sim.simulator.Simulator`` (reset by the caller); ``scanner``: a
    ``wbqp.sim.scanner.RobotScanner`` (the base laser on this robot) or None; ``clearance(q_true) -> (base, arm)``: ground-truth clearances [m] for the record, or None.
    ``stall_time`` > 0 [s]: end the run as ``"stalled"`` when the true tool position has stayed within
    ``stall_distance`` [m] of where it was ``stall_time`` ago (a stuck controller; saves the rest of ``max_time``).
    ``localiser``: a :class:`wbqp.scan.localiser.Localiser` on the map (world frame), started at the true start
    pose: the controller then believes its base where the localiser puts it (module docstring); None: odometry.
    """
    dt = sim.config.dt
    T = tick_count(max_time, dt)
    beams = scanner.scanner.spec.beams if scanner is not None else 0
    rec = Recorder(T, robot.nq, beams, T // scan_every + 1, localised=localiser is not None)
    a = rec.a
    q0 = sim.q_odom.copy()
    q_bel, qd_sim = q0.copy(), np.zeros(robot.nq)
    if localiser is not None:
        localiser.reset(sim.q_true[:3])
    resolver.reset(q0)
    M0 = robot.frame_placement(q0, robot.tool_frame)
    executor.reset(M0.translation.copy(), M0.rotation.copy())
    inp = ResolverInput(0.0, dt, q0.copy(), np.zeros(robot.nq), np.zeros(6), np.zeros(3), np.eye(3))
    scan = None
    if scanner is not None:
        scan = scanner.scanner.new_scan()
        inp.scan_angles = scanner.scanner.angles
        inp.scan_ranges = scan.ranges
    hits = BelievedHits()
    outcome, n, n_scans = "timeout", 0, 0
    stall = StallWatch(M0.translation, stall_time, stall_distance, dt)
    check = InputCheck(robot)
    for k in range(T):
        t = k * dt
        q_true, q_odom = sim.q_true, sim.q_odom
        q = q_odom
        if scanner is not None:
            scan.stamp = t
            scanner.scan(q_true, out=scan)
            inp.scan_time = scan.stamp
        if localiser is not None:
            q = q_bel
            est = localise(localiser, t, q_odom, scan.ranges if scan is not None else None,
                           scan.angles if scan is not None else None, t, q, inp)
            rec.localisation(k, q, est)
        if scanner is not None:
            inp.obstacle_points = hits(scan, scanner.pose(q))
            if k % scan_every == 0:
                a["scan_t"][n_scans] = t
                a["scan_points"][n_scans] = scan.points_world[:, :2]
                n_scans += 1
        M = robot.frame_placement(q, robot.tool_frame)
        pose7(M, a["ee_believed"][k])
        cmd, out, us = control_tick(executor, resolver, inp, t, q, M, check)
        M_true = robot.frame_placement(q_true, robot.tool_frame)  # (pinocchio's buffer: M is overwritten)
        pose7(M_true, a["ee_true"][k])
        rec.tick(k, t, q_true, q_odom, cmd, out, us)
        if clearance is not None:
            a["clearance_base"][k], a["clearance_arm"][k] = clearance(q_true)
        n = k + 1
        if cmd.done:
            outcome = "reached"
            break
        if end_on_stop and out.status == Status.STOPPED:
            outcome = f"stopped: {out.reason}"
            break
        if stall.stalled(M_true.translation, k):
            outcome = stall.outcome
            break
        if localiser is not None:
            sim.step(to_odom_axes(out.qd, q[2], q_odom[2], qd_sim))
        else:
            sim.step(out.qd)
        inp.qd_prev[:] = out.qd
    return LoopResult(rec.arrays(n, n_scans), outcome, n)


def localise(localiser, t: float, q_odom: np.ndarray, ranges: np.ndarray | None, angles: np.ndarray | None,
             scan_stamp: float, q: np.ndarray, inp: ResolverInput):
    """The localisation step of a tick (module docstring; the ROS controller core runs the same function):
    ``localiser.update(t, odometry base pose, scan)`` (a :class:`wbqp.scan.localiser.Localiser`, or anything with
    its ``update``), the believed configuration written into ``q`` (odometry's, with the estimate's base pose), and
    the estimate's FAULT as the tick's scan fault (``inp.scan_fault``, "" otherwise). Returns the estimate."""
    est = localiser.update(t, q_odom[:3], ranges, angles, scan_stamp=scan_stamp)
    q[:] = q_odom
    q[:3] = est.pose
    inp.scan_fault = est.reason if est.status == LOC_FAULT else ""
    return est


def to_odom_axes(qd: np.ndarray, yaw: float, yaw_odom: float, out: np.ndarray) -> np.ndarray:
    """The command ``qd`` (base part in the axes of the frame the controller believes its base yaw ``yaw`` in) with
    its base part in odom's axes, where the base's yaw is ``yaw_odom``: [qd_x, qd_y] <- R(yaw_odom - yaw)
    [qd_x, qd_y], so that the base-axis command R(yaw_odom)^T [qd_x, qd_y] the simulator sends is the one the
    controller meant, R(yaw)^T [qd_x, qd_y]. Written into ``out``."""
    out[:] = qd
    d = yaw_odom - yaw
    c, s = math.cos(d), math.sin(d)
    out[0] = c * qd[0] - s * qd[1]
    out[1] = s * qd[0] + c * qd[1]
    return out


def control_tick(executor: Executor, resolver, inp: ResolverInput, t: float, q: np.ndarray, M: pin.SE3,
                 check: InputCheck) -> tuple[Command, ResolverOutput, float]:
    """One tick of reference -> executor -> resolver at time t [s] for the believed configuration ``q`` and tool
    pose ``M``: the command, the resolver's output and its wall time [us]. The command's twist and reference are
    copied into ``inp`` (the executor's buffers are its own); an invalid command is a STOPPED zero output; the
    resolver is called through :func:`~wbqp.control.interface.safe_solve` with ``check`` (the robot's
    :class:`~wbqp.control.interface.InputCheck`: a non-finite input stops, a joint beyond its limit is never OK).
    Never raises (the ROS controller core runs the same function)."""
    cmd, why = safe_command(executor, t, M)
    if not cmd.valid:
        return cmd, ResolverOutput(np.zeros(q.shape[0]), Status.STOPPED, why), 0.0
    inp.t, inp.q[:], inp.twist[:], inp.x_ref[:], inp.R_ref[:] = t, q, cmd.twist, cmd.x_ref, cmd.R_ref
    out, us = safe_solve(resolver, inp, check)
    return cmd, out, us


class StallWatch:
    """``stall_time`` > 0 [s]: the run is stalled when the tool position has stayed within ``distance`` [m] of where
    it was ``stall_time`` ago (checked every tick by :meth:`stalled`); ``stall_time`` = 0: never."""

    def __init__(self, p0: np.ndarray, stall_time: float, distance: float, dt: float):
        self.ticks = math.ceil(stall_time / dt) if stall_time > 0.0 else 0
        self.distance = distance
        self.anchor, self.anchor_k = np.array(p0, dtype=float), 0
        self.outcome = f"stalled: the tool moved less than {distance} m in {stall_time} s"

    def stalled(self, p: np.ndarray, k: int) -> bool:
        if not self.ticks:
            return False
        if math.dist(p.tolist(), self.anchor.tolist()) > self.distance:  # lists: 0.3 us, arrays 1 us
            self.anchor[:], self.anchor_k = p, k
            return False
        return k - self.anchor_k >= self.ticks


#: the command of a failed executor call (its arrays are never written)
_INVALID = Command(np.full(3, np.nan), np.eye(3), False, False)


def safe_command(executor: Executor, t: float, M: pin.SE3) -> tuple[Command, str]:
    """The executor's command for the tool pose ``M``; an exception becomes an invalid command (zero twist), never
    an escape. Returns (command, the reason an invalid command stops the tick)."""
    try:
        return executor.command(t, M.translation, M.rotation), "non-finite reference or pose"
    except Exception as exc:  # noqa: BLE001 - the loop never raises: reported as a status
        return _INVALID, f"executor error: {type(exc).__name__}: {exc}"


class BelievedHits:
    """A scan's hits in the believed frame, every tick: :meth:`__call__` gives the hits (n, 2), the beams with a
    range within [range_min, range_max] (REP 117: +inf, -inf and NaN have no point), mapped from the scanner frame to
    odom through the believed scanner pose (x, y, yaw) (:func:`~wbqp.scan.polar.beams_to_points`; the scan's
    ``range_min`` and ``range_max`` when it has them, else every finite range).

    The beams' cosines and sines and the output buffers are kept between calls (computed again only for other beam
    angles), so a tick allocates nothing; the result is a view of the buffer, valid until the next call."""

    def __init__(self) -> None:
        self._angles = np.zeros(0)
        self._cos = self._sin = self._angles
        self._out, self._beam = np.zeros((0, 2)), np.zeros(0, np.int64)

    def __call__(self, scan, pose: tuple[float, float, float]) -> np.ndarray:
        ang = scan.angles
        if ang is not self._angles and (ang.shape != self._angles.shape or not np.array_equal(ang, self._angles)):
            self._cos, self._sin = np.cos(ang), np.sin(ang)
            self._out, self._beam = np.empty((ang.shape[0], 2)), np.empty(ang.shape[0], np.int64)
        self._angles = ang
        k = beams_to_points(scan.ranges, self._cos, self._sin, float(getattr(scan, "range_min", 0.0)),
                            float(getattr(scan, "range_max", math.inf)), float(pose[0]), float(pose[1]),
                            float(pose[2]), self._out, self._beam)
        return self._out[:k]
