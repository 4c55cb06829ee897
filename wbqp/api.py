"""Controllers from Python: load a shipped or user controller, or its configuration as a mapping to change and
build (placo's ``configure(name, priority, weight)`` on a task of the mapping).

A controller (a *resolver*) turns the executor's desired tool twist into joint velocities with a status::

    out = resolver.solve(inp)        # ResolverInput -> ResolverOutput(qd, status, reason, info)

The task-priority QP can also be built from task objects (:class:`wbqp.tasks.FrameTask`, ... each with a
``weight`` and a ``priority``) and constraint objects: :class:`wbqp.control.qp.QPResolver`.
"""

from __future__ import annotations

import copy
from pathlib import Path
from typing import Any

from wbqp.config import Node, load_yaml
from wbqp.errors import InputError


def controller_config(name: str | Path, robot, experiment=None) -> dict[str, Any]:
    """The configuration mapping of a controller (a copy to change): ``baseline`` / ``qp`` (the robot's default, or
    the config of that type that ``experiment`` lists), a shipped config name (``baseline_youbot_production``) or a
    controller YAML path (also from the experiment's folder): :func:`controller_file`."""
    return copy.deepcopy(load_yaml(controller_file(name, robot, experiment)).data)


def controller_file(name: str | Path, robot, experiment=None) -> Path:
    """The YAML a controller name picks for ``robot``, for a run of ``experiment``
    (a :class:`wbqp.experiment.spec.Experiment`; None: no experiment), by the rule of ``wbqp run``
    (:func:`wbqp.control.registry.controller_path`)."""
    from wbqp.control.registry import controller_path

    if experiment is None:
        return controller_path(str(name), robot.name)
    return controller_path(str(name), robot.name, experiment.controllers, experiment.path.parent)


def build_controller(config: dict[str, Any], robot, file: str | Path | None = None):
    """The resolver a configuration mapping describes (its ``type:`` picks the factory), for ``robot``; errors name
    ``file`` (default ``<python>``) and the key."""
    from wbqp.control.registry import build_resolver

    return build_resolver(Node(config, file or "<python>"), robot)


def load_controller(name: str | Path, robot, experiment=None):
    """The resolver of a controller name or YAML (:func:`controller_file`), built for ``robot``."""
    from wbqp.control.registry import load_controller as load

    return load(controller_file(name, robot, experiment), robot)[0]


def configure(config: dict[str, Any], task: str, *, weight: float | None = None, priority: int | None = None,
              **values: Any) -> dict[str, Any]:
    """A copy of a QP configuration with the task named ``task`` (its ``name:``, else its ``type:``) changed:
    its ``weight``, its ``priority`` (0 = highest) and any other key of that task (``gain=2.0``)."""
    out = copy.deepcopy(config)
    tasks = [t for t in out.get("tasks", []) if isinstance(t, dict) and t.get("name", t.get("type")) == task]
    if len(tasks) != 1:
        names = [t.get("name", t.get("type")) for t in out.get("tasks", []) if isinstance(t, dict)]
        raise InputError(f"configure: expected one task named {task!r}, the config has {names}")
    changes = {**values, **({"weight": weight} if weight is not None else {}),
               **({"priority": priority} if priority is not None else {})}
    tasks[0].update(changes)
    return out
