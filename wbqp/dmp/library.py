"""Primitive library: one YAML file per primitive, a folder indexed by name and label (SPEC 2.2).

Primitive YAML (floats are written with their shortest exact representation, so a primitive loads back to the
same bits and gives a bit-identical rollout)::

    format: wbqp-dmp-primitive
    version: 1
    name: reach
    labels: [pick]
    kind: discrete                # or pose (adds the 'orientation' block)
    formulation: classic          # classic | robust
    integrator: euler             # euler | exact
    n_bfs: 50
    dt: 0.01
    alpha_y: 25.0
    beta_y: 6.25
    alpha_x: 1.0
    goal_alpha: 0.0
    dof_names: [x, y, z]          # or null
    y0: [0.5, -0.1, 0.05]         # demo start
    goal: [0.5, 0.2, 0.05]        # demo goal (classic: with the thesis's 1e-4 offset where g == y0)
    weights: [[...], [...], [...]]  # one list of n_bfs weights per dof
    orientation: {q0: [x, y, z, w], goal: [x, y, z, w], weights: [[...], [...], [...]]}   # pose only
    source: demos/reach.yaml      # the demo it was learned from
    checksum: sha256:...          # of everything above, required: a mismatch means a corrupted or edited file,
                                  # a missing one a truncated file; 'none' accepts a hand-written file
"""

from __future__ import annotations

import hashlib
import json
import re
from pathlib import Path
from typing import Any

import numpy as np

from wbqp.config import Node, load_yaml
from wbqp.dmp.discrete import FORMULATIONS, INTEGRATORS, DiscreteDMP
from wbqp.dmp.quaternion import PoseDMP
from wbqp.errors import ConfigError, WbqpError
from wbqp.io import write_yaml_atomic
from wbqp.ranges import MAX_BFS

FORMAT = "wbqp-dmp-primitive"
VERSION = 1
KEYS = ("format", "version", "name", "labels", "kind", "formulation", "integrator", "n_bfs", "dt", "alpha_y",
        "beta_y", "alpha_x", "goal_alpha", "dof_names", "y0", "goal", "weights", "orientation", "source",
        "checksum")
_NAME = re.compile(r"^[A-Za-z0-9_][A-Za-z0-9_.-]*$")


def _floats(a: np.ndarray) -> list:
    return np.asarray(a, dtype=float).tolist()


def _checksum(data: dict[str, Any]) -> str:
    body = {k: v for k, v in data.items() if k != "checksum"}
    text = json.dumps(body, sort_keys=True, separators=(",", ":"), allow_nan=True)
    return "sha256:" + hashlib.sha256(text.encode("utf-8")).hexdigest()


def primitive_to_dict(dmp: DiscreteDMP | PoseDMP) -> dict[str, Any]:
    """The YAML mapping of a fitted primitive (see the module docstring)."""
    pos = dmp.position if isinstance(dmp, PoseDMP) else dmp
    pos._require_fit()
    data: dict[str, Any] = {
        "format": FORMAT, "version": VERSION, "name": pos.name, "labels": list(pos.labels),
        "kind": "pose" if isinstance(dmp, PoseDMP) else "discrete", "formulation": pos.formulation,
        "integrator": pos.integrator, "n_bfs": pos.n_bfs, "dt": pos.dt, "alpha_y": pos.alpha_y,
        "beta_y": pos.beta_y, "alpha_x": pos.alpha_x, "goal_alpha": pos.goal_alpha,
        "dof_names": list(pos.dof_names) if pos.dof_names is not None else None,
        "y0": _floats(pos.y0), "goal": _floats(pos.goal), "weights": _floats(pos.weights),
    }
    if isinstance(dmp, PoseDMP):
        ori = dmp.orientation
        ori._require_fit()
        data["orientation"] = {"q0": _floats(ori.q0), "goal": _floats(ori.goal), "weights": _floats(ori.weights)}
    data["source"] = pos.source
    data["checksum"] = _checksum(data)
    return data


def save_primitive(path: str | Path, dmp: DiscreteDMP | PoseDMP) -> None:
    """Write a fitted primitive to ``path`` atomically (never a half-written file)."""
    write_yaml_atomic(path, primitive_to_dict(dmp))


def _matrix(node: Node, key: str, shape: tuple[int, int]) -> np.ndarray:
    value = node.raw(key)
    if not isinstance(value, list) or len(value) != shape[0]:
        got = len(value) if isinstance(value, list) else type(value).__name__
        raise node.error(key, f"{shape[0]} lists of {shape[1]} numbers (one per dof), got {got}")
    for i, row in enumerate(value):
        if (not isinstance(row, list) or len(row) != shape[1]
                or not all(isinstance(v, (int, float)) and not isinstance(v, bool) for v in row)):
            n = len(row) if isinstance(row, list) else type(row).__name__
            raise ConfigError(node.file, f"{node.path + '.' if node.path else ''}{key}[{i}]",
                              f"a list of {shape[1]} numbers (n_bfs), got {n}")
        if not np.all(np.isfinite(row)):
            raise ConfigError(node.file, f"{node.path + '.' if node.path else ''}{key}[{i}]",
                              "finite numbers, got a NaN or infinite weight")
    weights = np.asarray(value, dtype=float)
    node.check_range(key, weights, "dmp_weight")
    return weights


def load_primitive(path: str | Path) -> DiscreteDMP | PoseDMP:
    """Read a primitive YAML; ConfigError (file, key, expected) on any missing, malformed, wrong-dimension,
    NaN or checksum-mismatching content (a truncated file fails one of these)."""
    node = load_yaml(path)
    if not node.data:
        raise node.error(None, "an empty file (expected a primitive)")
    node.check_keys(KEYS)
    if node.raw("format", None) != FORMAT:
        raise node.error("format", f"'{FORMAT}'")
    if node.integer("version") != VERSION:
        raise node.error("version", f"version {VERSION}")
    kind = node.string("kind", choices=("discrete", "pose"))
    n_bfs = node.integer("n_bfs", min=1, max=MAX_BFS)
    dof_names = node.strings("dof_names") if node.raw("dof_names", None) is not None else None
    y0 = node.vector("y0", quantity="demo_position")
    d = y0.size
    goal = node.vector("goal", d, quantity="demo_position")
    weights = _matrix(node, "weights", (d, n_bfs))
    if dof_names is not None and len(dof_names) != d:
        raise node.error("dof_names", f"{d} names (one per dof), got {len(dof_names)}")
    kwargs: dict[str, Any] = {
        "n_bfs": n_bfs, "dt": node.number("dt", min=0.0, strict_min=True, quantity="time_step"),
        "formulation": node.string("formulation", choices=FORMULATIONS),
        "integrator": node.string("integrator", choices=INTEGRATORS),
        "alpha_y": node.number("alpha_y", min=0.0, strict_min=True, quantity="dmp_gain"),
        "beta_y": node.number("beta_y", min=0.0, strict_min=True, quantity="dmp_gain"),
        "alpha_x": node.number("alpha_x", min=0.0, strict_min=True, quantity="dmp_gain"),
        "goal_alpha": node.number("goal_alpha", quantity="dmp_gain"), "dof_names": dof_names,
        "name": node.string("name"),
        "labels": node.strings("labels", []), "source": node.string("source", ""),
    }
    if kind == "pose":
        ori = node.child("orientation")
        ori.check_keys(("q0", "goal", "weights"))
        q0, q_goal = ori.vector("q0", 4), ori.vector("goal", 4)
        q_weights = _matrix(ori, "weights", (3, n_bfs))
    if "checksum" not in node:
        raise node.error("checksum", "a checksum as the last key: the file is truncated or was not written by "
                                     "wbqp (write 'checksum: none' to accept a hand-written file)")
    checksum = node.string("checksum")
    if checksum != "none" and checksum != _checksum(node.data):
        raise node.error("checksum", "the checksum of the content: the file is corrupted or was edited "
                                     "(write 'checksum: none' to accept an edited file)")
    try:
        if kind == "pose":
            dmp = PoseDMP(**kwargs)
            dmp.position.set_parameters(weights, y0, goal)
            dmp.orientation.set_parameters(q_weights, q0, q_goal)
            return dmp
        return DiscreteDMP(**kwargs).set_parameters(weights, y0, goal)
    except WbqpError as exc:
        raise node.error(None, str(exc)) from None


class Library:
    """A folder of primitive YAML files, indexed by primitive name and label.

    ``names()`` sorted names; ``labels()`` label -> sorted names; ``with_label(label)``; ``get(name)`` loads the
    primitive; ``add(dmp)`` saves it as ``<folder>/<name>.yaml``; ``path(name)``. Two files with the same
    primitive name are an error.
    """

    def __init__(self, folder: str | Path):
        self.folder = Path(folder)
        self._paths: dict[str, Path] = {}
        self._labels: dict[str, list[str]] = {}
        self.refresh()

    def refresh(self) -> None:
        """Re-read the folder's index (names and labels of every ``*.yaml``)."""
        self._paths, self._labels = {}, {}
        if not self.folder.exists():
            return
        if not self.folder.is_dir():
            raise ConfigError(self.folder, None, "a library folder, got a file")
        for path in sorted(self.folder.glob("*.yaml")):
            node = load_yaml(path)
            if node.raw("format", None) != FORMAT:
                continue
            name = node.string("name")
            if name in self._paths:
                raise ConfigError(path, "name", f"a unique name; '{name}' is also in {self._paths[name]}")
            self._paths[name] = path
            self._labels[name] = node.strings("labels", [])

    def names(self) -> list[str]:
        return sorted(self._paths)

    def labels(self) -> dict[str, list[str]]:
        out: dict[str, list[str]] = {}
        for name in self.names():
            for label in self._labels[name]:
                out.setdefault(label, []).append(name)
        return out

    def with_label(self, label: str) -> list[str]:
        return self.labels().get(label, [])

    def path(self, name: str) -> Path:
        if name not in self._paths:
            raise WbqpError(f"no primitive named '{name}' in library {self.folder} (have {self.names()})")
        return self._paths[name]

    def get(self, name: str) -> DiscreteDMP | PoseDMP:
        return load_primitive(self.path(name))

    def add(self, dmp: DiscreteDMP | PoseDMP) -> Path:
        """Save ``dmp`` (its ``name`` must be a plain file name) into the folder; returns its path."""
        pos = dmp.position if isinstance(dmp, PoseDMP) else dmp
        if not _NAME.match(pos.name or ""):
            raise WbqpError(f"primitive name {pos.name!r} must be letters, digits, '_', '-' or '.'")
        path = self._paths.get(pos.name, self.folder / f"{pos.name}.yaml")
        save_primitive(path, dmp)
        self._paths[pos.name] = path
        self._labels[pos.name] = list(pos.labels)
        return path
