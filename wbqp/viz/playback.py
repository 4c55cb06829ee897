"""What the viewer draws of one run: a :class:`Playback`, read from a run file (``docs/runfile.md``).

A run file is read with :func:`wbqp.control.runfile.load_run` (key, shape and version checks). Then the viewer
picks, for the chosen ``source``:

- ``ground-truth`` (default): the robot at ``q_true``, the executed tool path ``ee_true`` (world);
- ``odometry``: what the controller believed: the robot at ``q_odom`` (``q_believed``, the localised base, in a run
  with localisation), the executed tool path ``ee_believed``.

The planned tool path is ``path_planned`` when the file has it, else the reference positions ``ee_ref``; both are
in the odom frame, which is the world frame at the start of the run. The goal marker is at ``goal`` (else the
planned path's last point), the start marker at the planned path's first point. Scan hits are ``scan_points``
(S, B, 2) at times ``scan_t``, drawn at the scanner height of the robot. The obstacles come from ``meta["scene"]``:

- a scene mapping (``{obstacles: [...]}``, the format of ``wbqp.world.scene``);
- ``"inline"``: the ``scene`` section of the experiment YAML ``meta["experiment_file"]``;
- any other string: the path (as given, else relative to the run file's folder) of a scene YAML, or of an
  experiment YAML whose ``scene`` section is used (the loop names the experiment file for an inline scene);
- ``None``: no obstacles.

Every optional item that is absent (or whose file is gone) is not drawn, and :attr:`Playback.notes` says so; what
makes the replay unlike a run (a single tick: nothing moves) is in :attr:`Playback.warnings`, which ``wbqp play``
prints.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from wbqp.errors import ConfigError

#: Configuration / executed tool path keys for each ``source``.
SOURCES = {"ground-truth": ("q_true", "ee_true"), "odometry": ("q_odom", "ee_believed")}


@dataclass
class Playback:
    """One run prepared for drawing (arrays in metres, seconds, radians; T ticks, nq = 3 + n_arm).

    ``t`` (T,), ``q`` (T, nq) public configurations, ``ee`` (T, 3) executed tool positions, ``planned`` (P, 3)
    planned tool positions, ``goal`` (3,) or None, ``scan_t`` (S,) and ``scan_points`` (S, B, 2) or None, ``scene`` a
    :class:`wbqp.world.scene.Scene` or None, ``notes`` what could not be drawn and why, ``warnings`` what the user
    should be told (module doc).
    """

    name: str
    robot: str
    t: np.ndarray
    q: np.ndarray
    ee: np.ndarray
    planned: np.ndarray
    goal: np.ndarray | None = None
    source: str = "ground-truth"
    scan_t: np.ndarray | None = None
    scan_points: np.ndarray | None = None
    scene: Any = None
    meta: dict[str, Any] = field(default_factory=dict)
    notes: list[str] = field(default_factory=list)
    warnings: list[str] = field(default_factory=list)

    @property
    def duration(self) -> float:
        """Run length [s] (last minus first time stamp)."""
        return float(self.t[-1] - self.t[0])

    @property
    def label(self) -> str:
        """A short legend text: controller, experiment, trial when the metadata names them, else the file name."""
        parts = [str(self.meta[k]) for k in ("controller", "experiment") if self.meta.get(k) is not None]
        if self.meta.get("trial") is not None:
            parts.append(f"trial {self.meta['trial']}")
        return " / ".join(parts) if parts else self.name


def load_playback(run: str | Path | Mapping[str, Any], source: str = "ground-truth",
                  name: str | None = None) -> Playback:
    """A :class:`Playback` from a run file path or from the mapping :func:`~wbqp.control.runfile.load_run` returns.

    Raises :class:`~wbqp.errors.ConfigError` naming the file and the key for a missing, unreadable or foreign file.
    """
    from wbqp.control.runfile import load_run

    if source not in SOURCES:
        raise ConfigError(None, "source", f"one of {sorted(SOURCES)}, got {source!r}")
    if isinstance(run, Mapping):
        data, where, folder = dict(run), name or "<run>", Path.cwd()
    else:
        path = Path(run)
        data = load_run(path)
        where, folder = str(path), path.resolve().parent
    meta = data.get("meta")
    if not isinstance(meta, Mapping):
        raise ConfigError(where, "meta", "a JSON object with at least 'robot'")
    robot = meta.get("robot")
    if not isinstance(robot, str) or not robot:
        raise ConfigError(where, "meta", f"a 'robot' entry (youbot, hsr, tiago or a robot YAML), got {robot!r}")
    q_key, ee_key = SOURCES[source]
    if source == "odometry" and "q_believed" in data:  # a localised run: the pose the controller believed
        q_key = "q_believed"
    t = _finite(data, "t", where)
    q = _finite(data, q_key, where)
    _check_robot(robot, q, q_key, where)
    ee = _finite(data, ee_key, where)[:, :3]
    if t.shape[0] < 1:
        raise ConfigError(where, "t", "at least one tick, got an empty run")
    if np.any(np.diff(t) < 0):
        raise ConfigError(where, "t", "non-decreasing time stamps")
    notes: list[str] = []
    if "path_planned" in data and np.asarray(data["path_planned"]).size:
        planned = _finite(data, "path_planned", where, allow_nan=True).reshape(-1, 3)
    else:
        planned = _finite(data, "ee_ref", where, allow_nan=True)[:, :3]
        notes.append("no path_planned key: the planned path is ee_ref")
    planned = planned[np.all(np.isfinite(planned), axis=1)]
    goal = None
    if "goal" in data:
        goal = _finite(data, "goal", where, allow_nan=True).reshape(-1)[:3]
        if goal.shape != (3,) or not np.all(np.isfinite(goal)):
            goal = None
    if goal is None and planned.shape[0]:
        goal = planned[-1]
    scan_t = scan_points = None
    if "scan_points" in data and "scan_t" in data:
        scan_t = np.asarray(data["scan_t"], dtype=float)
        scan_points = np.asarray(data["scan_points"], dtype=float)
        if scan_points.ndim != 3 or scan_points.shape[0] != scan_t.shape[0] or scan_points.shape[2] != 2:
            raise ConfigError(where, "scan_points", f"shape (S, B, 2) (x, y of each beam's hit) with S = len(scan_t) "
                                                    f"= {scan_t.shape[0]}, got {scan_points.shape}")
    else:
        notes.append("no scan_points/scan_t keys: no scan hits drawn")
    scene = _scene(meta, where, folder, notes)
    label = name or (Path(where).stem if where != "<run>" else "run")
    warnings = []
    if t.shape[0] == 1:
        outcome = meta.get("outcome")
        warnings.append(f"{where}: the run has one tick (t = {t[0]:g} s{f', {outcome}' if outcome else ''}): "
                        f"the replay shows the robot standing still")
    return Playback(label, robot, t, q, ee, planned, goal, source, scan_t, scan_points, scene, dict(meta), notes,
                    warnings)


def _check_robot(robot: str, q: np.ndarray, q_key: str, where: str) -> None:
    """ConfigError unless ``robot`` (the run's ``meta.robot``) is a robot wbqp knows and ``q`` has its width."""
    from wbqp.robots.loader import BUILTIN, read_description, robot_yaml_path

    if robot not in BUILTIN and not Path(robot).is_file():
        raise ConfigError(where, "meta.robot", f"a robot wbqp knows ({', '.join(sorted(BUILTIN))} or a robot YAML "
                                               f"file), got {robot!r}")
    nq = 3 + len(read_description(robot_yaml_path(robot)).arm_joints)
    if q.ndim != 2 or q.shape[1] != nq:
        raise ConfigError(where, q_key, f"{nq} columns (x, y, yaw and the arm joints of {robot}), got shape {q.shape}")


def _finite(data: Mapping[str, Any], key: str, where: str, allow_nan: bool = False) -> np.ndarray:
    if key not in data:
        raise ConfigError(where, key, "missing key (a run file of another wbqp version?)")
    arr = np.asarray(data[key], dtype=float)
    if not allow_nan and not np.all(np.isfinite(arr)):
        raise ConfigError(where, key, "finite values, got NaN or infinity")
    return arr


def _scene(meta: Mapping[str, Any], where: str, folder: Path, notes: list[str]) -> Any:
    from wbqp.world.scene import Scene

    spec = meta.get("scene")
    if spec is None:
        notes.append("no scene in meta: no obstacles drawn")
        return None
    if isinstance(spec, Mapping):
        return Scene.from_dict(dict(spec), f"{where}: meta.scene")
    if not isinstance(spec, str):
        raise ConfigError(where, "meta", f"'scene' as a mapping or a scene YAML path, got {type(spec).__name__}")
    if spec == "inline":
        exp = meta.get("experiment_file")
        if isinstance(exp, str) and Path(exp).is_file():
            return _scene_file(Path(exp))
        notes.append(f"inline scene of experiment file {exp} not readable: no obstacles drawn")
        return None
    for p in (Path(spec), folder / spec):
        if p.is_file():
            return _scene_file(p)
    notes.append(f"scene file {spec} not found: no obstacles drawn")
    return None


def _scene_file(path: Path) -> Any:
    """A scene YAML, or the ``scene`` section of an experiment YAML (inline mapping or scene file path)."""
    from wbqp.config import load_yaml
    from wbqp.world.scene import Scene

    node = load_yaml(path)
    if "scene" not in node:
        return Scene.from_node(node)
    raw = node.raw("scene", None)
    if raw is None:
        return None
    return Scene.from_yaml(node.path_value("scene")) if isinstance(raw, str) else Scene.from_node(node.child("scene"))
