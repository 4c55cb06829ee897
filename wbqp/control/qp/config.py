"""The QP resolver from YAML (``type: qp`` controllers; format in docs/qp.md).

``qp_from_node(node, robot)`` / ``qp_from_mapping(data, robot, file)`` build a :class:`QPResolver` (or the placo
resolver with ``backend: placo``) from the mapping. The shipped files are ``wbqp/control/data/qp_youbot.yaml`` and
``qp_hsr.yaml`` (every weight and gain documented there).
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np

from wbqp.config import Node, load_yaml
from wbqp.control.wdls import MAX_DAMPING
from wbqp.errors import InputError, ModelError
from wbqp.tasks import (
    AccelerationLimit,
    ArmObstacleDamper,
    BaseObstacleDamper,
    BaseOrientationTask,
    BaseRegularizationTask,
    BaseVelocityLimit,
    FrameTask,
    JointPositionLimit,
    JointVelocityLimit,
    ManipulabilityTask,
    PostureTask,
)
from wbqp.tasks.arm_obstacle_damper import SOURCES as ARM_SOURCES
from wbqp.tasks.base import variable_columns
from wbqp.tasks.base_obstacle_damper import SCAN_FAULT_MODES

DATA = Path(__file__).resolve().parent.parent / "data"

TOP_KEYS = ("type", "name", "robot", "damping", "joint_weights", "base", "backend", "tasks", "constraints")
TASK_TYPES = ("frame", "posture", "base_regularization", "manipulability", "base_orientation")


def _task(node: Node, robot, cols: slice) -> Any:
    kind = node.string("type", choices=TASK_TYPES)
    common = {"priority": node.integer("priority", 0 if kind == "frame" else 1, min=0)}
    name = node.string("name", kind)
    if kind == "frame":
        node.check_keys(("type", "name", "priority", "frame", "Wx", "weight", "gain"))
        return FrameTask(robot, cols, node.weight("Wx", 6, definite=False), frame=node.string("frame", robot.tool_frame),
                         weight=node.number("weight", 1.0, min=0), gain=node.number("gain", 0.0, min=0),
                         name=name, **common)
    if kind == "posture":
        node.check_keys(("type", "name", "priority", "target", "weight", "gain", "joint_weights"))
        raw = node.raw("target", "center")
        target = raw if isinstance(raw, str) else node.vector("target", robot.n_arm)
        jw = node.vector("joint_weights", robot.n_arm) if "joint_weights" in node else None
        return PostureTask(robot, cols, target=target, weight=node.number("weight", 1.0, min=0),
                           gain=node.number("gain", 1.0, min=0), joint_weights=jw, name=name, **common)
    if kind == "base_regularization":
        node.check_keys(("type", "name", "priority", "weight", "base_weights"))
        bw = node.vector("base_weights", 3) if "base_weights" in node else None
        return BaseRegularizationTask(robot, cols, weight=node.number("weight", 1.0, min=0), base_weights=bw,
                                      name=name, **common)
    if kind == "manipulability":
        node.check_keys(("type", "name", "priority", "frame", "weight", "gain", "m_min", "scale"))
        return ManipulabilityTask(robot, cols, frame=node.string("frame", robot.tool_frame),
                                  weight=node.number("weight", 1.0, min=0), gain=node.number("gain", 1.0, min=0),
                                  m_min=node.number("m_min", 0.01, min=0),
                                  scale=node.string("scale", "absolute", choices=("absolute", "relative")),
                                  name=name, **common)
    node.check_keys(("type", "name", "priority", "weight", "gain", "mode", "yaw", "offset"))
    return BaseOrientationTask(robot, cols, weight=node.number("weight", 1.0, min=0),
                               gain=node.number("gain", 1.0, min=0),
                               mode=node.string("mode", "reference", choices=("reference", "fixed")),
                               yaw=node.number("yaw", 0.0), offset=node.number("offset", 0.0), name=name, **common)


def qp_parts(node: Node, robot) -> dict[str, Any]:
    """Parse a ``type: qp`` mapping into the resolver's parts (tasks, bounds, rows, weights, backend name)."""
    node.check_keys(TOP_KEYS)
    base = node.string("base", "free", choices=("free", "locked"))
    locked = base == "locked" or robot.base_locked
    cols = variable_columns(robot.nv, locked)
    n = len(range(*cols.indices(robot.nv)))
    tasks = []
    for t in node.children("tasks"):
        try:
            tasks.append(_task(t, robot, cols))
        except (InputError, ModelError) as exc:  # a task its robot cannot have (unknown frame, base locked)
            key = "frame" if "frame" in t and "frame" in str(exc) else None
            hint = " (the experiment locks the base: give it a QP config with base: locked)" if base == "free" else ""
            raise t.error(key, f"{exc}{hint if robot.base_locked else ''}") from None
    if not tasks:
        raise node.error("tasks", "at least one task")
    cons = node.child("constraints", {})
    cons.check_keys(("velocity", "joint_position", "acceleration", "base_obstacles", "arm_obstacles"))
    bounds, rows = [], []
    vel = cons.child("velocity", {})
    vel.check_keys(("scale", "base_axes"))
    base_axes = vel.boolean("base_axes", True)
    # scale > 1 would let the QP command more than the robot's velocity limits (the limit switched off)
    scale = vel.number("scale", 1.0, min=0, max=1.0)
    bounds.append(JointVelocityLimit(robot, cols, scale=scale, base_axes=base_axes))
    if not locked and base_axes:
        rows.append(BaseVelocityLimit(robot, cols, scale=scale))
    if cons.raw("joint_position", {}) is not False:
        jp = cons.child("joint_position", {})
        jp.check_keys(("gain",))
        bounds.append(JointPositionLimit(robot, cols, gain=jp.number("gain", 0.5, min=0, max=1)))
    if "acceleration" in cons:
        acc = cons.child("acceleration")
        acc.check_keys(("max",))
        a_max = acc.vector("max", robot.nv)
        if np.any(a_max <= 0):
            raise acc.error("max", f"expected acceleration limits > 0 [m/s^2, rad/s^2], got {a_max.tolist()}")
        bounds.append(AccelerationLimit(robot, cols, a_max))
    if "base_obstacles" in cons:
        if locked:
            raise cons.error("base_obstacles", "no base-obstacle constraint with the base locked")
        ob = cons.child("base_obstacles")
        ob.check_keys(("d_s", "d_i", "xi", "sectors", "memory", "memory_stride", "max_gap", "pieces", "extrapolate",
                       "reduce", "max_scan_age", "max_invalid", "on_scan_fault"))
        d_s = ob.number("d_s", 0.05, min=0)
        d_i = ob.number("d_i", 0.3, min=0)
        if d_i <= d_s:
            raise ob.error("d_i", f"a distance > d_s = {d_s}")
        rows.append(BaseObstacleDamper(robot, cols, d_s=d_s, d_i=d_i, xi=ob.number("xi", 0.2, min=0, strict_min=True),
                                       sectors=ob.integer("sectors", 8, min=1), memory=ob.integer("memory", 0, min=0),
                                       memory_stride=ob.integer("memory_stride", 5, min=1),
                                       max_gap=ob.number("max_gap", 0.1, min=0), pieces=ob.integer("pieces", 4, min=1),
                                       extrapolate=ob.number("extrapolate", 0.0, min=0),
                                       reduce=ob.boolean("reduce", True),
                                       max_scan_age=ob.number("max_scan_age", 0.2, min=0, strict_min=True),
                                       max_invalid=ob.number("max_invalid", 0.95, min=0, max=1),
                                       on_scan_fault=ob.string("on_scan_fault", "stop", choices=SCAN_FAULT_MODES)))
    if "arm_obstacles" in cons:
        am = cons.child("arm_obstacles")
        am.check_keys(("d_s", "d_i", "xi", "max_rows", "links", "source", "scan_height"))
        d_s = am.number("d_s", 0.02, min=0)
        d_i = am.number("d_i", 0.15, min=0)
        if d_i <= d_s:
            raise am.error("d_i", f"a distance > d_s = {d_s}")
        links = am.strings("links") if "links" in am else None
        try:
            base_damper = next((r for r in rows if isinstance(r, BaseObstacleDamper)), None)
            rows.append(ArmObstacleDamper(robot, cols, d_s=d_s, d_i=d_i, xi=am.number("xi", 0.1, min=0, strict_min=True),
                                          max_rows=am.integer("max_rows", 12, min=1), links=links,
                                          source=am.string("source", "scene", choices=ARM_SOURCES),
                                          scan_height=am.number("scan_height", 1.0, min=0, strict_min=True),
                                          scan_source=base_damper))
        except InputError as exc:
            raise am.error("links" if "links" in str(exc) else "arm_obstacles", str(exc)) from None
    Wq = node.weight("joint_weights", n, definite=True) if "joint_weights" in node else np.eye(n)
    Wr = np.linalg.inv(Wq)
    return {"tasks": tasks, "bounds": bounds, "rows": rows,
            "damping": node.number("damping", 1e-3, min=0, max=MAX_DAMPING),
            "Wr": Wr, "Wq": Wq, "base_locked": locked, "backend": node.string("backend", "daqp-direct"),
            "name": node.string("name", "qp")}


def qp_from_node(node: Node, robot, backend: str | None = None):
    """A resolver from a ``type: qp`` mapping; ``backend`` overrides the file's ``backend``."""
    from wbqp.control.qp.backends import make_backend
    from wbqp.control.qp.resolver import QPResolver

    parts = qp_parts(node, robot)
    name = backend or parts["backend"]
    if name == "placo":
        from wbqp.control.qp.placo_backend import PlacoResolver

        return PlacoResolver(robot, parts)
    try:
        be = make_backend(name)
    except InputError as exc:  # an unknown or missing solver: name the key
        raise node.error("backend", str(exc)) from None
    return QPResolver(robot, parts["tasks"], parts["bounds"], parts["rows"], damping=parts["damping"],
                      Wr=parts["Wr"], base_locked=parts["base_locked"], backend=be,
                      name=parts["name"])


def qp_from_mapping(data: dict, robot, file: str | Path | None = None, backend: str | None = None):
    """:func:`qp_from_node` for a plain mapping (the controller-config loader's hook for ``type: qp``)."""
    return qp_from_node(Node(data, file), robot, backend)


def load_qp(path: str | Path, robot, backend: str | None = None):
    """:func:`qp_from_node` for a YAML file."""
    return qp_from_node(load_yaml(path), robot, backend)


def default_config_path(robot_name: str) -> Path:
    """The shipped configuration ``qp_<robot>.yaml``."""
    return DATA / f"qp_{robot_name}.yaml"
