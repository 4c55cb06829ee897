"""The QP resolver from YAML (``type: qp`` controllers; format in docs/qp.md).

``qp_from_node(node, robot)`` / ``qp_from_mapping(data, robot, file)`` build a :class:`QPResolver` (or the placo
resolver with ``backend: placo``) from the mapping. The shipped files are ``wbqp/control/data/qp_youbot.yaml`` and
``qp_hsr.yaml`` (every weight and gain documented there).
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

import wbqp.tasks  # noqa: F401  (registers every task and constraint type)
from wbqp.config import Node, load_yaml
from wbqp.errors import InputError, ModelError
from wbqp.tasks.base import CONSTRAINT_TYPES, TASK_TYPES, variable_columns

DATA = Path(__file__).resolve().parent.parent / "data"

TOP_KEYS = ("type", "name", "robot", "damping", "lm_damping", "joint_weights", "base", "backend", "tasks",
            "constraints")
#: the constraint sections present without being written (``joint_position: false`` switches one off)
DEFAULT_CONSTRAINTS = ("velocity", "joint_position")


def _task(node: Node, robot, cols: slice, base: str) -> Any:
    """One entry of ``tasks``, by its registered ``type`` (:data:`wbqp.tasks.base.TASK_TYPES`)."""
    kind = node.string("type", choices=tuple(TASK_TYPES))
    try:
        return TASK_TYPES[kind].from_node(node, robot, cols, [])
    except (InputError, ModelError) as exc:  # a task its robot cannot have (unknown frame, base locked)
        key = "frame" if "frame" in node and "frame" in str(exc) else None
        hint = " (the experiment locks the base: give it a QP config with base: locked)" if base == "free" else ""
        raise node.error(key, f"{exc}{hint if robot.base_locked else ''}") from None


@dataclass
class QPParts:
    """A ``type: qp`` mapping parsed (:func:`qp_parts`): what a QP resolver is built from.

    Attributes:
        tasks: the tasks (:class:`~wbqp.tasks.base.Task`).
        bounds: the bound constraints, in precedence order.
        rows: the row constraints.
        damping: lambda of the damping lambda^2 ||Wr qd||^2.
        lm_damping: lambda_LM of the Levenberg-Marquardt term (0: off).
        Wr: the regularisation weight over the variables, Wq^-1.
        Wq: the joint weight ``joint_weights`` (identity by default).
        base_locked: the base is not a variable (``base: locked`` or a robot whose base is locked).
        backend: the backend name (``daqp-direct``, ``qpsolvers:<solver>``, ``placo``).
        name: the controller's name.
    """

    tasks: list
    bounds: list
    rows: list
    damping: float
    lm_damping: float
    Wr: np.ndarray
    Wq: np.ndarray
    base_locked: bool
    backend: str
    name: str


@dataclass
class ConstraintParts:
    """The hard constraints of a ``constraints:`` section (:func:`constraint_parts`)."""

    bounds: list
    rows: list
    base_locked: bool


def qp_parts(node: Node, robot) -> QPParts:
    """Parse a ``type: qp`` mapping into the resolver's parts (tasks, bounds, rows, weights, backend name): each
    task and constraint section by the registered type of that name (:mod:`wbqp.tasks.base`)."""
    node.check_keys(TOP_KEYS)
    base = node.string("base", "free", choices=("free", "locked"))
    locked = base == "locked" or robot.base_locked
    cols = variable_columns(robot.nv, locked)
    n = len(range(*cols.indices(robot.nv)))
    tasks = [_task(t, robot, cols, base) for t in node.children("tasks")]
    if not tasks:
        raise node.error("tasks", "at least one task")
    cons = node.child("constraints", {})
    cons.check_keys(tuple(CONSTRAINT_TYPES))
    built: list = []
    for kind, cls in sorted(CONSTRAINT_TYPES.items(), key=lambda kv: kv[1].precedence):
        raw = cons.raw(kind, None)
        if raw is False or (raw is None and kind not in DEFAULT_CONSTRAINTS):
            continue  # absent (or switched off with ``false``)
        made = cls.from_node(cons.child(kind, {}), robot, cols, built)
        built.extend(made if isinstance(made, list) else [made])
    from wbqp.tasks.base import BoundConstraint, RowConstraint

    bounds = [c for c in built if isinstance(c, BoundConstraint)]
    rows = [c for c in built if isinstance(c, RowConstraint)]
    Wq = node.weight("joint_weights", n, definite=True) if "joint_weights" in node else np.eye(n)
    Wr = np.linalg.inv(Wq)
    return QPParts(tasks, bounds, rows, damping=node.number("damping", 1e-3, quantity="damping"),
                   lm_damping=node.number("lm_damping", 0.0, quantity="damping"), Wr=Wr, Wq=Wq, base_locked=locked,
                   backend=node.string("backend", "daqp-direct"), name=node.string("name", "qp"))


def constraint_parts(parent: Node, robot, base: str = "free") -> ConstraintParts:
    """The hard constraints of ``parent``'s ``constraints:`` section, in the format of a QP config's (e.g. a safety
    filter's, :mod:`wbqp.control.safety`), parsed by :func:`qp_parts` itself: one parser, the same defaults, and
    errors that name ``parent``'s keys. ``base``: free | locked, as a QP config's ``base``."""
    outer = Node({"base": base, "tasks": [{"type": "posture"}], "constraints": parent.raw("constraints", {})},
                 parent.file, parent.path)
    parts = qp_parts(outer, robot)
    return ConstraintParts(parts.bounds, parts.rows, parts.base_locked)


def qp_from_node(node: Node, robot, backend: str | None = None):
    """A resolver from a ``type: qp`` mapping; ``backend`` overrides the file's ``backend``."""
    from wbqp.control.qp.backends import make_backend
    from wbqp.control.qp.resolver import QPResolver

    parts = qp_parts(node, robot)
    name = backend or parts.backend
    if name == "placo":
        from wbqp.control.qp.placo_backend import PlacoResolver

        return PlacoResolver(robot, parts)
    try:
        be = make_backend(name)
    except InputError as exc:  # an unknown or missing solver: name the key
        raise node.error("backend", str(exc)) from None
    return QPResolver(robot, parts.tasks, parts.bounds, parts.rows, damping=parts.damping,
                      lm_damping=parts.lm_damping, Wr=parts.Wr, base_locked=parts.base_locked, backend=be,
                      name=parts.name)


def qp_from_mapping(data: dict, robot, file: str | Path | None = None, backend: str | None = None):
    """:func:`qp_from_node` for a plain mapping (the controller-config loader's hook for ``type: qp``)."""
    return qp_from_node(Node(data, file), robot, backend)


def load_qp(path: str | Path, robot, backend: str | None = None):
    """:func:`qp_from_node` for a YAML file."""
    return qp_from_node(load_yaml(path), robot, backend)


def default_config_path(robot_name: str) -> Path:
    """The shipped configuration ``qp_<robot>.yaml``."""
    return DATA / f"qp_{robot_name}.yaml"
