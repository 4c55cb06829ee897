"""Metrics of one run (SPEC section 8), computed from the arrays of a run file alone.

Every metric is a pure function over arrays; :func:`run_metrics` evaluates all of them on one loaded run file
(``wbqp.control.runfile`` format, docs/runfile.md) and returns a flat ``dict[str, float]``. Lengths in the keys
ending ``_mm`` are millimetres, ``_m`` metres, ``_s`` seconds, ``_us`` microseconds; everything else is a count or
a ratio. Keys the metrics read beyond the required run-file keys (the sweep writes them, see docs/experiment.md):

========================  ==========  ===================================================================
key                       shape       meaning
========================  ==========  ===================================================================
``planned_path``          (M, 3)      planned tool path (the DMP rollout), odom frame = world at t = 0 [m]
                                      (``path_planned`` is read when ``planned_path`` is absent)
``path_demo``             (K, 3)      demonstrated path mapped to the same frame [m]
``goal``                  (3,)        goal of the primitive [m]
``q_min``, ``q_max``      (nq,)       joint position limits (base entries +-inf)
``v_max``                 (nv,)       velocity limits (base entries in base axes: vx, vy, wz)
``clearance_base``        (T,)        true distance footprint-obstacles [m] (NaN = not measured)
``clearance_arm``         (T,)        true distance arm links-obstacles [m]
``s_min_arm``             (T,)        smallest singular value of the arm's position Jacobian at q_true (the sweep
                                      computes it for every controller; ``s_min``, the resolver's own, otherwise)
``goal_tolerance``        ()          success radius around the goal [m]
``safety_distance``       ()          clearance below which time is counted [m]
``contact_count``         (T,)        robot-scene contacts in the engine (MuJoCo runs): when present, the
                                      collision ticks are the ticks with a contact instead of clearance <= 0
``q_believed``            (T, nq)     the believed configuration of a run with localisation (then also
``loc_status``            (T,)        the localiser's status): the :data:`LOCALISATION_METRICS`
========================  ==========  ===================================================================

A key that is absent gives NaN for the metrics that need it (never a made-up number).
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import NamedTuple

import numpy as np

from wbqp.control.interface import LIMIT_TOL

#: the joint-limit tolerance is LIMIT_TOL [rad or m], the controllers' own (wbqp.control.interface.InputCheck);
#: the relative velocity-limit tolerance (solver round-off is not a violation):
VELOCITY_REL_TOL = 1e-6
#: a joint closer than this to a limit counts as "at the limit" [rad or m]
AT_LIMIT_MARGIN = 1e-3


class PathErrorsMM(NamedTuple):
    """Path error of an executed path P against a reference path Q [mm] (thesis eq. 3.14, both directions)."""

    forward: float  #: E(P, Q): mean over P of the distance to the nearest point of Q
    reverse: float  #: E(Q, P): catches a path that stops short
    hausdorff: float  #: max of both directed max distances


def path_errors_mm(executed: np.ndarray, reference: np.ndarray) -> PathErrorsMM:
    """E(P, Q) = mean_{p in P} min_{q in Q} |p - q|, both directions and the Hausdorff distance, in mm.

    Uses :func:`wbqp.dmp.path_errors` (thesis eq. 3.14); NaN when either path is empty or not finite.
    """
    from wbqp.dmp import path_errors

    P = np.asarray(executed, dtype=float)
    Q = np.asarray(reference, dtype=float)
    if P.size == 0 or Q.size == 0 or not (np.all(np.isfinite(P)) and np.all(np.isfinite(Q))):
        return PathErrorsMM(np.nan, np.nan, np.nan)
    e = path_errors(P, Q)
    return PathErrorsMM(1e3 * float(e.forward), 1e3 * float(e.reverse), 1e3 * float(e.hausdorff))


def arc_progress(path: np.ndarray) -> np.ndarray:
    """Normalised arc length s_k = L(p_0..p_k) / L(path) in [0, 1] (index fraction when the path has no length)."""
    p = np.asarray(path, dtype=float)
    seg = np.linalg.norm(np.diff(p, axis=0), axis=1)
    total = float(seg.sum())
    if p.shape[0] < 2 or total == 0.0:
        return np.linspace(0.0, 1.0, p.shape[0])
    return np.concatenate([[0.0], np.cumsum(seg)]) / total


def goal_adapted_demo(demo: np.ndarray, start: np.ndarray, goal: np.ndarray) -> np.ndarray:
    """The demonstration moved to a new start and goal with its shape kept (the ideal generalisation):
    d'(s) = d(s) + (1 - s) (start - d(0)) + s (goal - d(1)), s = :func:`arc_progress` of the demo."""
    d = np.asarray(demo, dtype=float)
    s = arc_progress(d)[:, None]
    return d + (1.0 - s) * (np.asarray(start, float) - d[0]) + s * (np.asarray(goal, float) - d[-1])


def goal_error_m(final_position: np.ndarray, goal: np.ndarray) -> float:
    """Final goal error |p_ee(T) - g| [m]."""
    return float(np.linalg.norm(np.asarray(final_position, float) - np.asarray(goal, float)))


def clearance_summary(clearance: np.ndarray, safety_distance: float, dt: float) -> tuple[float, float, int]:
    """(min clearance [m], time below the safety distance [s], ticks in collision (clearance <= 0)).

    time_below = dt * #{k : d_k < d_safe}. NaN entries (not measured) are ignored; all NaN -> (NaN, NaN, 0).
    """
    d = np.asarray(clearance, dtype=float)
    d = d[~np.isnan(d)]
    if d.size == 0:
        return np.nan, np.nan, 0
    return float(np.min(d)), float(dt * np.count_nonzero(d < safety_distance)), int(np.count_nonzero(d <= 0.0))


def joint_limit_violations(q: np.ndarray, q_min: np.ndarray, q_max: np.ndarray, tol: float = LIMIT_TOL) -> int:
    """Ticks where some joint leaves [q_min - tol, q_max + tol] (true configuration)."""
    q = np.asarray(q, dtype=float)
    bad = (q < np.asarray(q_min) - tol) | (q > np.asarray(q_max) + tol)
    return int(np.count_nonzero(bad.any(axis=1)))


def base_axes_command(q_odom: np.ndarray, qd_cmd: np.ndarray) -> np.ndarray:
    """Commands with the base part rotated into base axes: [R(yaw)^T (xdot, ydot), yawdot, arm...] (T, nv)."""
    out = np.array(qd_cmd, dtype=float, copy=True)
    c, s = np.cos(q_odom[:, 2]), np.sin(q_odom[:, 2])
    out[:, 0] = c * qd_cmd[:, 0] + s * qd_cmd[:, 1]
    out[:, 1] = -s * qd_cmd[:, 0] + c * qd_cmd[:, 1]
    return out


def at_limit_share(q: np.ndarray, q_min: np.ndarray, q_max: np.ndarray, margin: float = AT_LIMIT_MARGIN) -> float:
    """Share of ticks with some joint within ``margin`` of a position limit (finite limits only)."""
    q = np.asarray(q, dtype=float)
    if q.shape[0] == 0:
        return np.nan
    near = (q < np.asarray(q_min) + margin) | (q > np.asarray(q_max) - margin)
    return float(np.count_nonzero(near.any(axis=1)) / q.shape[0])


def velocity_limit_violations(qd_base_axes: np.ndarray, v_max: np.ndarray, rel_tol: float = VELOCITY_REL_TOL) -> int:
    """Ticks where some commanded velocity exceeds its limit: |qd_i| > v_max_i (1 + rel_tol) (base in base axes).

    The simulator saturates what it receives; a violation means the controller asked for more than the robot can.
    """
    v = np.abs(np.asarray(qd_base_axes, dtype=float))
    bad = v > np.asarray(v_max, dtype=float) * (1.0 + rel_tol)
    return int(np.count_nonzero(bad.any(axis=1)))


def peak_derivatives(qd: np.ndarray, dt: float) -> tuple[float, float]:
    """Peak joint acceleration and jerk of the command: max |diff(qd)/dt|, max |diff(qd, 2)/dt^2| (SI units)."""
    qd = np.asarray(qd, dtype=float)
    if qd.shape[0] < 3:
        return np.nan, np.nan
    acc = np.diff(qd, axis=0) / dt
    jerk = np.diff(acc, axis=0) / dt
    return float(np.max(np.abs(acc))), float(np.max(np.abs(jerk)))


#: a commanded velocity counts towards a reversal only beyond this fraction of its joint's limit (both signs)
REVERSAL_FRACTION = 0.1


def velocity_reversals(qd_base_axes: np.ndarray, v_max: np.ndarray, dt: float,
                       fraction: float = REVERSAL_FRACTION) -> np.ndarray:
    """Reversals per second of each joint's command (nv,) [1/s]: the number of sign changes of qd_j between
    beyond +f v_max_j and beyond -f v_max_j (a Schmitt trigger: the command must cross the whole band
    |qd_j| < f v_max_j, so noise around zero and a slow drift do not count), over the run's duration (T - 1) dt.
    Base entries in base axes, as their limits. A joint without a limit (0) uses an absolute band of f [unit/s].
    A chattering joint (the command flipping between opposite limits every tick) reaches 1 / (2 dt): 50 per second
    at 100 Hz; a smooth motion reverses once per real change of direction."""
    qd = np.asarray(qd_base_axes, dtype=float)
    T, n = qd.shape
    if T < 2:
        return np.zeros(n)
    band = fraction * np.where(np.asarray(v_max, dtype=float) > 0, v_max, 1.0)
    state = np.where(qd > band, 1, np.where(qd < -band, -1, 0))
    out = np.zeros(n)
    for j in range(n):
        s = state[state[:, j] != 0, j]
        out[j] = np.count_nonzero(s[1:] != s[:-1]) / ((T - 1) * dt)
    return out


def polyline_length(points: np.ndarray) -> float:
    """Length of a polyline sum_k |p_{k+1} - p_k| [m]."""
    p = np.asarray(points, dtype=float)
    if p.shape[0] < 2:
        return 0.0
    return float(np.sum(np.linalg.norm(np.diff(p, axis=0), axis=1)))


def tool_in_base(q: np.ndarray, ee: np.ndarray, base_height: float = 0.0) -> np.ndarray:
    """Tool positions in base_link axes: R(yaw)^T (p - [x, y, h]) for each tick (T, 3)."""
    c, s = np.cos(q[:, 2]), np.sin(q[:, 2])
    dx = ee[:, 0] - q[:, 0]
    dy = ee[:, 1] - q[:, 1]
    return np.column_stack([c * dx + s * dy, -s * dx + c * dy, ee[:, 2] - base_height])


def base_travel_share(q: np.ndarray, ee: np.ndarray) -> float:
    """Share of the motion done by the base: L_base / (L_base + L_arm), L_base the length of the base's (x, y)
    path, L_arm the length of the tool path relative to the base (in base axes); NaN when nothing moved."""
    l_base = polyline_length(q[:, :2])
    l_arm = polyline_length(tool_in_base(q, ee))
    total = l_base + l_arm
    return float(l_base / total) if total > 0 else np.nan


def tick_stats_us(tick_us: np.ndarray) -> tuple[float, float]:
    """(median, 95th percentile) of the per-tick resolver time [us]."""
    t = np.asarray(tick_us, dtype=float)
    if t.size == 0:
        return np.nan, np.nan
    return float(np.median(t)), float(np.percentile(t, 95))


def _get(run: Mapping[str, np.ndarray], key: str) -> np.ndarray | None:
    return np.asarray(run[key]) if key in run else None


def _scalar(run: Mapping[str, np.ndarray], key: str, default: float) -> float:
    return float(run[key]) if key in run else default


#: metric names that are wall-clock measurements (not reproducible bit for bit)
TIMING_METRICS = ("tick_median_us", "tick_p95_us")


def run_metrics(run: Mapping[str, np.ndarray], goal_tolerance: float | None = None,
                safety_distance: float | None = None) -> dict[str, float]:
    """Every SPEC 8 metric of one run (see the module doc for the keys read and the units of the results).

    success = finished (last status not STOPPED) and goal_err <= goal_tolerance and no true collision.
    The executed path is the true tool path ``ee_true[:, :3]``; ``*_believed`` metrics use ``ee_believed``.
    """
    t = np.asarray(run["t"], dtype=float)
    dt = float(np.median(np.diff(t))) if t.size > 1 else np.nan
    q_true = np.asarray(run["q_true"], dtype=float)
    q_odom = np.asarray(run["q_odom"], dtype=float)
    q_bel = np.asarray(run["q_believed"], dtype=float) if "q_believed" in run else q_odom  # qd_cmd's base axes
    qd = np.asarray(run["qd_cmd"], dtype=float)
    ee_true = np.asarray(run["ee_true"], dtype=float)[:, :3]
    ee_bel = np.asarray(run["ee_believed"], dtype=float)[:, :3]
    status = np.asarray(run["status"])
    tol = goal_tolerance if goal_tolerance is not None else _scalar(run, "goal_tolerance", 0.01)
    d_safe = safety_distance if safety_distance is not None else _scalar(run, "safety_distance", 0.05)

    m: dict[str, float] = {"ticks": float(t.size), "duration_s": float(t[-1] - t[0]) if t.size else 0.0}
    finite = bool(np.all(np.isfinite(q_true)) and np.all(np.isfinite(ee_true)))
    m["finite"] = float(finite)
    planned = _get(run, "planned_path")
    if planned is None:
        planned = _get(run, "path_planned")
    demo = _get(run, "path_demo")
    goal = _get(run, "goal")
    for name, ref in (("path", planned), ("demo", demo)):
        e = path_errors_mm(ee_true, ref) if ref is not None else PathErrorsMM(np.nan, np.nan, np.nan)
        m[f"{name}_err_mean_mm"], m[f"{name}_err_rev_mm"], m[f"{name}_err_max_mm"] = e
    if demo is not None and goal is not None and t.size:
        adapted = goal_adapted_demo(demo, ee_true[0], goal)
        m["shape_err_mean_mm"], _, m["shape_err_max_mm"] = path_errors_mm(ee_true, adapted)
    else:
        m["shape_err_mean_mm"] = m["shape_err_max_mm"] = np.nan
    e_bel = path_errors_mm(ee_bel, planned) if planned is not None else PathErrorsMM(np.nan, np.nan, np.nan)
    m["path_err_believed_mm"] = e_bel.forward
    if goal is not None and t.size:
        m["goal_err_mm"] = 1e3 * goal_error_m(ee_true[-1], goal)
        m["goal_err_believed_mm"] = 1e3 * goal_error_m(ee_bel[-1], goal)
    else:
        m["goal_err_mm"] = m["goal_err_believed_mm"] = np.nan
    m["plan_end_err_mm"] = (1e3 * goal_error_m(planned[-1], goal) if planned is not None and goal is not None
                            and len(planned) else np.nan)
    m["odom_drift_mm"] = 1e3 * float(np.linalg.norm(q_true[-1, :2] - q_odom[-1, :2])) if t.size else np.nan
    if "q_believed" in run:
        m.update(localisation_metrics(q_true, q_bel, np.asarray(run["loc_status"])))

    collision_ticks = 0
    clear = []
    for part in ("base", "arm"):
        d = _get(run, f"clearance_{part}")
        if d is None:
            m[f"min_clearance_{part}_m"] = np.nan
            m[f"time_below_safety_{part}_s"] = np.nan
            continue
        dmin, below, hits = clearance_summary(d, d_safe, dt)
        m[f"min_clearance_{part}_m"], m[f"time_below_safety_{part}_s"] = dmin, below
        collision_ticks += hits
        clear.append(np.asarray(d, dtype=float))
    if clear:
        both = np.fmin.reduce(clear)
        m["min_clearance_m"], m["time_below_safety_s"], _ = clearance_summary(both, d_safe, dt)
    else:
        m["min_clearance_m"] = m["time_below_safety_s"] = np.nan
    contacts = _get(run, "contact_count")
    if contacts is not None:  # a MuJoCo run: a collision is an engine contact between a robot and a scene geom
        collision_ticks = int(np.count_nonzero(np.asarray(contacts) > 0))
    m["collision_ticks"] = float(collision_ticks)

    q_min, q_max, v_max = _get(run, "q_min"), _get(run, "q_max"), _get(run, "v_max")
    m["joint_limit_ticks"] = float(joint_limit_violations(q_true, q_min, q_max)) if q_min is not None else np.nan
    m["at_limit_share"] = at_limit_share(q_true, q_min, q_max) if q_min is not None else np.nan
    qd_axes = base_axes_command(q_bel, qd)
    m["velocity_limit_ticks"] = float(velocity_limit_violations(qd_axes, v_max)) if v_max is not None else np.nan
    m["peak_acc"], m["peak_jerk"] = peak_derivatives(qd, dt)
    if v_max is not None and t.size > 1:
        rev = velocity_reversals(qd_axes, v_max, dt)
        m["reversals_per_s"], m["reversal_joint"] = float(rev.max()), float(np.argmax(rev))
    else:
        m["reversals_per_s"] = m["reversal_joint"] = np.nan
    s_min = _get(run, "s_min_arm")
    if s_min is None:
        s_min = _get(run, "s_min")
    if s_min is not None and np.any(np.isfinite(s_min)):
        m["s_min_min"], m["s_min_mean"] = float(np.nanmin(s_min)), float(np.nanmean(s_min))
    else:
        m["s_min_min"] = m["s_min_mean"] = np.nan
    m["base_share"] = base_travel_share(q_true, ee_true)
    m["stopped_ticks"] = float(np.count_nonzero(status == 2))
    m["degraded_ticks"] = float(np.count_nonzero(status == 1))
    finished = bool(t.size) and int(status[-1]) != 2 and finished_flag(run)
    m["finished"] = float(finished)
    goal_ok = bool(np.isfinite(m["goal_err_mm"]) and m["goal_err_mm"] <= 1e3 * tol)
    m["success"] = float(finished and finite and goal_ok and collision_ticks == 0)
    m["tick_median_us"], m["tick_p95_us"] = tick_stats_us(_get(run, "tick_us"))
    return m


#: the metrics of a run with localisation (:func:`localisation_metrics`), only in such runs
LOCALISATION_METRICS = ("loc_err_median_mm", "loc_err_p99_mm", "loc_err_max_mm", "loc_err_final_mm",
                        "loc_yaw_err_median_deg", "loc_degraded_share", "loc_fault_ticks")


def localisation_metrics(q_true: np.ndarray, q_believed: np.ndarray, status: np.ndarray) -> dict[str, float]:
    """The localisation error per tick, estimate vs truth: position |xy_believed - xy_true| [mm] (median, 99th
    percentile, max, at the last tick), |yaw error| [deg] (median); the share of ticks DEGRADED and the FAULT
    ticks."""
    if not q_true.shape[0]:
        return dict.fromkeys(LOCALISATION_METRICS, np.nan)
    pos = 1e3 * np.hypot(q_believed[:, 0] - q_true[:, 0], q_believed[:, 1] - q_true[:, 1])
    yaw = np.abs((q_believed[:, 2] - q_true[:, 2] + np.pi) % (2 * np.pi) - np.pi)
    return {"loc_err_median_mm": float(np.median(pos)), "loc_err_p99_mm": float(np.percentile(pos, 99)),
            "loc_err_max_mm": float(pos.max()), "loc_err_final_mm": float(pos[-1]),
            "loc_yaw_err_median_deg": float(np.degrees(np.median(yaw))),
            "loc_degraded_share": float(np.mean(status == 1)), "loc_fault_ticks": float(np.count_nonzero(status == 2))}


def finished_flag(run: Mapping[str, np.ndarray]) -> bool:
    """True unless the run file says the reference was not completed (optional key ``completed``, bool)."""
    return bool(run["completed"]) if "completed" in run else True
