"""Demonstrations: the demo YAML shared with the recorder (SPEC 2, 3).

Format (one file per demonstration)::

    frame: base_link               # frame of the positions (string)
    dt: 0.01                       # constant sample period (s) ... or
    timestamps: [0.0, 0.01, ...]   # ... strictly increasing sample times (s), n entries (exactly one of the two)
    positions: [[x, y, z], ...]    # n x d (d >= 1), metres (or radians for joint-space demos)
    orientations: [[qx, qy, qz, qw], ...]   # optional, n x 4 unit quaternions (x, y, z, w)
    dof_names: [x, y, z]           # optional, d names
    dropped_frames: [12, 13]       # optional, written by the recorder: source frames without a board
    interpolated: [12, 13]         # optional, written by the recorder: samples filled across short gaps
    meta: {...}                    # optional, free-form (recorder settings, flags); kept, not interpreted
"""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from wbqp.config import check_range, load_yaml
from wbqp.errors import ConfigError, InputError
from wbqp.io import write_yaml_atomic

DEMO_KEYS = ("frame", "dt", "timestamps", "positions", "orientations", "dof_names", "dropped_frames", "interpolated",
             "meta")
#: Orientation quaternions whose norm differs from 1 by more than this are rejected (they are renormalised).
UNIT_TOLERANCE = 1e-3


@dataclass
class Demo:
    """One demonstration: ``timestamps`` (n,) s, ``positions`` (n, d), ``orientations`` (n, 4) xyzw or None.

    ``dt`` is the constant sample period when the demo was given by one (then ``timestamps = k dt``), else
    None. Checked on construction: n >= 3, finite values, strictly increasing timestamps, unit quaternions.
    """

    timestamps: np.ndarray
    positions: np.ndarray
    orientations: np.ndarray | None = None
    frame: str = "base_link"
    dof_names: list[str] | None = None
    dt: float | None = None
    meta: dict[str, Any] = field(default_factory=dict)
    source: Path | None = None
    dropped_frames: list[int] = field(default_factory=list)
    interpolated: list[int] = field(default_factory=list)

    def __post_init__(self) -> None:
        self.timestamps = np.asarray(self.timestamps, dtype=float).ravel()
        pos = np.asarray(self.positions, dtype=float)
        self.positions = pos[:, None] if pos.ndim == 1 else pos
        n = self.positions.shape[0]
        if self.positions.ndim != 2 or self.positions.shape[1] < 1:
            raise InputError(f"demo positions must be n x d, got shape {self.positions.shape}")
        if n < 3:
            raise InputError(f"a demo needs at least 3 samples, got {n}")
        if self.timestamps.size != n:
            raise InputError(f"demo has {self.timestamps.size} timestamps for {n} positions")
        if not (np.all(np.isfinite(self.timestamps)) and np.all(np.isfinite(self.positions))):
            raise InputError("demo timestamps and positions must be finite (no NaN)")
        if np.any(np.diff(self.timestamps) <= 0):
            raise InputError("demo timestamps must be strictly increasing")
        if self.orientations is not None:
            q = np.asarray(self.orientations, dtype=float)
            if q.shape != (n, 4):
                raise InputError(f"demo orientations must be {n} x 4 (x, y, z, w), got shape {q.shape}")
            if not np.all(np.isfinite(q)):
                raise InputError("demo orientations must be finite (no NaN)")
            norm = np.linalg.norm(q, axis=1)
            if np.any(np.abs(norm - 1.0) > UNIT_TOLERANCE):
                raise InputError("demo orientations must be unit quaternions")
            self.orientations = q / norm[:, None]
        if self.dof_names is not None:
            self.dof_names = [str(s) for s in self.dof_names]
            if len(self.dof_names) != self.positions.shape[1]:
                raise InputError(f"{len(self.dof_names)} dof names for {self.positions.shape[1]} dofs")

    @classmethod
    def sampled(cls, positions: np.ndarray, dt: float, **kwargs: Any) -> Demo:
        """A demo sampled every ``dt`` s from t = 0."""
        if not dt > 0:
            raise InputError(f"dt must be > 0, got {dt!r}")
        n = np.asarray(positions).shape[0]
        return cls(np.arange(n) * float(dt), positions, dt=float(dt), **kwargs)

    @property
    def n_samples(self) -> int:
        return self.positions.shape[0]

    @property
    def duration(self) -> float:
        """Time from the first to the last sample (s)."""
        return float(self.timestamps[-1] - self.timestamps[0])



def load_demo(path: str | Path) -> Demo:
    """Read a demo YAML (format in this module's docstring); ConfigError naming the file and key when wrong."""
    node = load_yaml(path)
    node.check_keys(DEMO_KEYS)
    positions_raw = node.raw("positions")
    if isinstance(positions_raw, list) and positions_raw and not isinstance(positions_raw[0], list):
        positions_raw = [[v] for v in positions_raw]
    positions = _matrix(node, "positions", positions_raw, None)
    check_range(positions, "demo_position", node.file, "positions")
    n = positions.shape[0]
    if n < 3:
        raise node.error("positions", f"at least 3 samples, got {n}")
    has_dt, has_ts = node.raw("dt", None) is not None, node.raw("timestamps", None) is not None
    if has_dt == has_ts:
        raise node.error("dt", "exactly one of 'dt' (sample period, s) or 'timestamps' (list of n times)")
    dt = None
    if has_dt:
        dt = node.number("dt", min=0.0, strict_min=True, quantity="time_step")
        timestamps = np.arange(n) * dt
    else:
        timestamps = node.vector("timestamps", n, quantity="time")
        if np.any(np.diff(timestamps) <= 0):
            bad = int(np.argmax(np.diff(timestamps) <= 0)) + 1
            raise node.error("timestamps", f"strictly increasing times; entry {bad} is not after entry {bad - 1}")
    orientations = None
    if node.raw("orientations", None) is not None:
        orientations = _matrix(node, "orientations", node.raw("orientations"), (n, 4))
        norm = np.linalg.norm(orientations, axis=1)
        if np.any(np.abs(norm - 1.0) > UNIT_TOLERANCE):
            row = int(np.argmax(np.abs(norm - 1.0)))
            raise node.error("orientations", f"unit quaternions (x, y, z, w); row {row} has norm {norm[row]:.6g}")
    dof_names = node.strings("dof_names") if node.raw("dof_names", None) is not None else None
    if dof_names is not None and len(dof_names) != positions.shape[1]:
        raise node.error("dof_names", f"{positions.shape[1]} names (one per column of positions), "
                                      f"got {len(dof_names)}")
    meta = node.raw("meta", {})
    if not isinstance(meta, dict):
        raise node.error("meta", "a mapping")
    flags = {}
    for key in ("dropped_frames", "interpolated"):
        value = node.raw(key, [])
        if not isinstance(value, list) or not all(isinstance(v, int) and not isinstance(v, bool) for v in value):
            raise node.error(key, "a list of integer indices")
        flags[key] = list(value)
    return Demo(timestamps, positions, orientations, frame=node.string("frame", "base_link"), dof_names=dof_names,
                dt=dt, meta=meta, source=Path(path), **flags)


def _matrix(node, key: str, value: Any, shape: tuple[int | None, int | None] | None) -> np.ndarray:
    """A finite matrix from ``value``, with an error naming the first bad row (NaN, ragged rows)."""
    if not isinstance(value, list) or not value or not all(isinstance(r, list) for r in value):
        raise node.error(key, "a list of rows (n x d list of numbers)")
    width = len(value[0]) if shape is None or shape[1] is None else shape[1]
    for i, row in enumerate(value):
        if len(row) != width or not all(isinstance(v, (int, float)) and not isinstance(v, bool) for v in row):
            raise ConfigError(node.file, f"{key}[{i}]", f"a row of {width} numbers, got {row!r}"[:120])
        if not all(np.isfinite(row)):
            raise ConfigError(node.file, f"{key}[{i}]", f"finite numbers, got a NaN or infinite entry in {row!r}")
    arr = np.asarray(value, dtype=float)
    if shape is not None and shape[0] is not None and arr.shape[0] != shape[0]:
        raise node.error(key, f"{shape[0]} rows (one per sample), got {arr.shape[0]}")
    return arr


def save_demo(path: str | Path, demo: Demo) -> None:
    """Write ``demo`` as demo YAML, atomically (a failed write leaves no file and keeps an existing one)."""
    data: dict[str, Any] = {"frame": demo.frame}
    if demo.dt is not None:
        data["dt"] = float(demo.dt)
    else:
        data["timestamps"] = [float(v) for v in demo.timestamps]
    data["positions"] = [[float(v) for v in row] for row in demo.positions]
    if demo.orientations is not None:
        data["orientations"] = [[float(v) for v in row] for row in demo.orientations]
    if demo.dof_names is not None:
        data["dof_names"] = list(demo.dof_names)
    for key in ("dropped_frames", "interpolated"):
        if getattr(demo, key):
            data[key] = [int(v) for v in getattr(demo, key)]
    if demo.meta:
        data["meta"] = demo.meta
    write_yaml_atomic(path, data)
