"""Run files (``.npz``): save and load one closed-loop run, with a format version and key checks.

The keys are documented in ``docs/runfile.md`` (required keys) and in :data:`OPTIONAL_KEYS` (the loop's extras).
:func:`run_record` assembles one run's arrays and meta from the :class:`~wbqp.control.loop.Recorder` arrays and the
plan (``wbqp run`` and the ROS controller); :func:`run_meta` is the identity of a run every record of it carries (also
the states file of ``wbqp bench``).
Files hold numeric arrays and unicode strings only (no pickles); ``meta`` is a JSON string. Writing is atomic
(:func:`wbqp.io.atomic_path`): a failed run never leaves a half-written file or replaces an existing one.
"""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

import numpy as np

from wbqp import __version__
from wbqp.errors import ConfigError, InputError
from wbqp.io import atomic_path, read_npz, write_npz

#: Format version stored in every run file (key ``version``); bump on incompatible changes.
RUNFILE_VERSION = 1

#: Required keys -> (number of dimensions, description); T ticks, nq = nv joints.
REQUIRED_KEYS: dict[str, tuple[int, str]] = {
    "t": (1, "time [s] (T,)"),
    "q_true": (2, "true configuration (T, nq)"),
    "q_odom": (2, "odometry configuration (T, nq): what the controller believes unless it localises (q_believed)"),
    "qd_cmd": (2, "commanded joint velocities, base in world axes (T, nv)"),
    "ee_true": (2, "tool pose from q_true, position + quaternion xyzw, world (T, 7)"),
    "ee_believed": (2, "tool pose from the believed configuration (q_believed, else q_odom) (T, 7)"),
    "ee_ref": (2, "reference tool pose, odom frame (T, 7)"),
    "status": (1, "resolver status code (T,) int8: 0 ok, 1 degraded, 2 stopped"),
    "tick_us": (1, "resolver wall time per tick [us] (T,)"),
    "meta": (0, "JSON string"),
}

#: Keys the loop adds (all present in files written by ``wbqp run``).
OPTIONAL_KEYS: dict[str, tuple[int, str]] = {
    "version": (0, "run-file format version (int)"),
    "twist_cmd": (2, "desired tool twist from the executor [v; w] (T, 6), world axes [m/s, rad/s]"),
    "s_min": (1, "smallest singular value of the weighted arm Jacobian (T,), NaN if the resolver gives none"),
    "m_cap": (1, "split policy manipulability cap (T,), NaN if not a split resolver"),
    "b_cap": (1, "split policy obstacle cap (T,), NaN without the obstacle variant"),
    "d_obs": (1, "front obstacle distance the resolver used [m] (T,), NaN if none"),
    "reason_code": (1, "index into `reasons` of the status reason (T,) int16; 0 = ''"),
    "reasons": (1, "distinct status reasons (R,) str; reasons[0] = ''"),
    "ref_valid": (1, "executor reference finite (T,) bool"),
    "waypoint": (1, "path follower waypoint index i (T,) int32; -1 for the other executors"),
    "path_planned": (2, "planned tool path (P, 3), odom frame = world at t = 0 [m]"),
    "planned_t": (1, "time stamps of path_planned (P,) [s]"),
    "path_demo": (2, "the demonstration mapped to the same frame (K, 3) [m]"),
    "goal": (1, "goal of the primitive (3,), world [m]"),
    "q_min": (1, "joint position limits (nq,), base entries -inf"),
    "q_max": (1, "joint position limits (nq,), base entries +inf"),
    "v_max": (1, "velocity limits (nv,), base entries in base axes (vx, vy, wz); 0 = locked"),
    "goal_tolerance": (0, "success radius around the goal [m]"),
    "safety_distance": (0, "clearance below which time is counted [m]"),
    "completed": (0, "bool: the executor reported the goal reached"),
    "scan_t": (1, "time of the recorded scans (S,) [s]"),
    "scan_points": (3, "scanner hit points in world (S, B, 2) float32 [m], NaN = no return"),
    "clearance_base": (1, "ground-truth distance footprint-obstacles (T,) [m], NaN without obstacles"),
    "clearance_arm": (1, "ground-truth distance arm links-obstacles (T,) [m], NaN without obstacles"),
    "contact_count": (1, "robot-scene contacts in the engine (T,) int32, MuJoCo runs only (wbqp.sim.physics)"),
    "contact_depth": (1, "deepest robot-scene penetration (T,) [m], 0 without contact, MuJoCo runs only"),
    "contact_force": (1, "largest robot-scene normal contact force (T,) [N], MuJoCo runs only"),
    "q_believed": (2, "believed configuration (T, nq): odometry with the localised base; runs with localisation"),
    "loc_std": (2, "localisation standard deviations of x [m], y [m], yaw [rad] (T, 3); runs with localisation"),
    "loc_status": (1, "localisation status (T,) int8: 0 ok, 1 degraded, 2 fault; runs with localisation"),
    "loc_inliers": (1, "inlier share of the scan matched at each tick (T,), NaN without a new scan; localisation"),
    "loc_residual": (1, "RMS residual of its inliers [m] (T,), NaN without a new scan; runs with localisation"),
    "loc_reason_code": (1, "index into `loc_reasons` of the localisation status reason (T,) int16; 0 = ''"),
    "loc_reasons": (1, "distinct localisation reasons (L,) str; loc_reasons[0] = ''"),
    "info_names": (1, "names of any further resolver diagnostics recorded in `info` (K,) str"),
    "info": (2, "further resolver diagnostics (T, K), NaN when a tick did not report one"),
}

STATUS_CODES = {0: "ok", 1: "degraded", 2: "stopped"}


def run_meta(robot, *, experiment: str, experiment_file: str | None, config: Any, controller: str, primitive: str,
             primitive_index: int | None, goal_index: int, seed: int | None, outcome: str,
             **fields: Any) -> dict[str, Any]:
    """The identity of one run: the robot's name, the experiment (name and file), the controller's config and name,
    the primitive (name and 0-based index), the 0-based goal, the seed and the outcome; then ``fields`` and the wbqp
    version."""
    return {"robot": robot.name, "experiment": experiment, "experiment_file": experiment_file, "config": config,
            "controller": controller, "primitive": primitive, "primitive_index": primitive_index,
            "goal_index": goal_index, "seed": seed, "outcome": outcome, **fields, "wbqp_version": __version__}


def run_record(arrays: dict[str, np.ndarray], plan, robot, *, goal_tolerance: float, safety_distance: float,
               outcome: str, base_locked: bool, **meta: Any) -> tuple[dict[str, np.ndarray], dict[str, Any]]:
    """The arrays and the meta of one run's file: the recorded ``arrays`` (copied) with the plan (planned path, its
    times, the demonstration, the goal), the robot's limits, the run's tolerances and whether it completed; the meta
    of :func:`run_meta` (``meta``: its keywords and the run's further keys) with the plan's DMP parameters (None
    without a DMP), ``base_locked`` and the status legend."""
    out = dict(arrays)
    out.update(path_planned=plan.path, planned_t=plan.t, path_demo=plan.demo, goal=plan.goal, q_min=robot.q_lower,
               q_max=robot.q_upper, v_max=robot.v_max, goal_tolerance=np.array(goal_tolerance),
               safety_distance=np.array(safety_distance), completed=np.array(outcome == "reached"))
    return out, run_meta(robot, outcome=outcome, **meta, dmp=plan.dmp_params if plan.dmp is not None else None,
                         base_locked=base_locked, status_legend={str(k): v for k, v in STATUS_CODES.items()})


def save_run(path: str | Path, arrays: dict[str, Any], meta: dict[str, Any]) -> Path:
    """Write a run file atomically; checks the required keys and that every (T, ...) array has T rows."""
    data = {k: np.asarray(v) for k, v in arrays.items() if k != "meta"}
    missing = [k for k in REQUIRED_KEYS if k != "meta" and k not in data]
    if missing:
        raise InputError(f"run file {path}: missing keys {missing}")
    data["meta"] = np.array(json.dumps(meta, sort_keys=True))
    data["version"] = np.array(RUNFILE_VERSION)
    _check(data, str(path))
    with atomic_path(path, suffix=".npz") as tmp, open(tmp, "wb") as fh:
        write_npz(fh, data)
    return Path(path)


def load_run(path: str | Path) -> dict[str, Any]:
    """Read a run file: arrays by key, ``meta`` parsed to a dict. Raises :class:`ConfigError` for a file that is not
    a run file, has another version or lacks a required key."""
    p = Path(path)
    data = read_npz(p, "a run file")
    raw = data.get("version")
    if raw is None or raw.shape != () or not np.issubdtype(raw.dtype, np.integer) or int(raw) != RUNFILE_VERSION:
        got = None if raw is None else (int(raw) if raw.shape == () and np.issubdtype(raw.dtype, np.integer)
                                        else f"an array of shape {raw.shape} and dtype {raw.dtype}")
        raise ConfigError(p, "version", f"run-file version {RUNFILE_VERSION}, got {got}")
    _check(data, str(p))
    try:
        data["meta"] = json.loads(str(data["meta"]))
    except json.JSONDecodeError as exc:
        raise ConfigError(p, "meta", f"a JSON string ({exc})") from None
    meta = data["meta"]
    if isinstance(meta, dict) and "base_fixed" in meta:  # a run file written before the key was named base_locked
        meta.setdefault("base_locked", meta.pop("base_fixed"))
    return data


def _check(data: dict[str, Any], where: str) -> None:
    for key, (ndim, what) in REQUIRED_KEYS.items():
        if key not in data:
            raise ConfigError(where, key, f"missing required key ({what})")
        if data[key].ndim != ndim:
            raise ConfigError(where, key, f"{ndim} dimensions ({what}), got shape {data[key].shape}")
        if key != "meta" and not np.issubdtype(data[key].dtype, np.number):
            raise ConfigError(where, key, f"numbers ({what}), got dtype {data[key].dtype}")
    if not np.all(np.isin(data["status"], list(STATUS_CODES))):
        raise ConfigError(where, "status", f"status codes {sorted(STATUS_CODES)} ({REQUIRED_KEYS['status'][1]}), "
                                           f"got {sorted(set(np.unique(data['status']).tolist()) - set(STATUS_CODES))}")
    T = data["t"].shape[0]
    per_tick = [k for k, (nd, what) in {**REQUIRED_KEYS, **OPTIONAL_KEYS}.items()
                if k in data and nd >= 1 and "(T" in what]
    for key in per_tick:
        if data[key].shape[0] != T:
            raise ConfigError(where, key, f"{T} rows (one per tick), got shape {data[key].shape}")
    for key in ("ee_true", "ee_believed", "ee_ref"):
        if data[key].shape[1] != 7:
            raise ConfigError(where, key, f"7 columns (position + quaternion xyzw), got {data[key].shape}")
    nq = data["q_true"].shape[1]
    for key in ("q_odom", "qd_cmd"):
        if data[key].shape[1] != nq:
            raise ConfigError(where, key, f"{nq} columns like q_true, got {data[key].shape}")
