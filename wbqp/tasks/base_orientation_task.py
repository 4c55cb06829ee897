"""Base orientation task (SPEC 5): turn the base towards the end-effector reference."""

from __future__ import annotations

import math

import numpy as np

from wbqp.errors import InputError
from wbqp.robots.frames import wrap_angle
from wbqp.tasks.base import Objective, Task, TickContext, n_columns


def heading_to(q: np.ndarray, target_xy: np.ndarray, offset: float) -> float:
    """Yaw [rad] that points the base's x axis at ``target_xy`` (world), plus ``offset`` (e.g. pi/2 for an arm that
    reaches sideways)."""
    return math.atan2(target_xy[1] - q[1], target_xy[0] - q[0]) + offset


class BaseOrientationTask(Task):
    """cost = weight^2 (yawdot - gain wrap(yaw_des - yaw))^2, yaw_des = :func:`heading_to` the reference position
    (``mode: reference``) or a fixed ``yaw`` [rad] (``mode: fixed``); ``gain`` [1/s]. YAML
    ``type: base_orientation``: ``weight``, ``gain``, ``mode``, ``yaw``, ``offset``."""

    kind = "base_orientation"
    keys = ("type", "name", "priority", "weight", "gain", "mode", "yaw", "offset")
    joint_rows = True

    @classmethod
    def from_node(cls, node, robot, cols: slice, built: list) -> BaseOrientationTask:
        node.check_keys(cls.keys)
        return cls(robot, cols, weight=node.number("weight", 1.0, quantity="weight"),
                   gain=node.number("gain", 1.0, quantity="gain"),
                   mode=node.string("mode", "reference", choices=("reference", "fixed")),
                   yaw=node.number("yaw", 0.0, quantity="angle"), offset=node.number("offset", 0.0, quantity="angle"),
                   name=node.string("name", cls.kind), priority=node.integer("priority", 1, min=0))

    def __init__(self, robot, cols: slice, *, weight: float = 1.0, gain: float = 1.0, mode: str = "reference",
                 yaw: float = 0.0, offset: float = 0.0, priority: int = 1, name: str = "base_orientation"):
        if (cols.start or 0) != 0:
            raise InputError(f"task {name}: the base is locked, a base task has no variable to act on")
        if mode not in ("reference", "fixed"):
            raise InputError(f"task {name}: mode must be 'reference' or 'fixed', got {mode!r}")
        self.name, self.priority, self.gain = name, int(priority), float(gain)
        self.mode, self.yaw, self.offset = mode, float(yaw), float(offset)
        n = n_columns(robot, cols)
        self._A = np.zeros((1, n))
        self._b = np.zeros(1)
        self.weight = weight

    def _weighted(self) -> None:
        self._A[0, 2] = self._weight

    def objective(self, ctx: TickContext) -> Objective:
        q = ctx.q
        yaw_des = heading_to(q, ctx.x_ref, self.offset) if self.mode == "reference" else self.yaw
        self._b[0] = self._weight * self.gain * wrap_angle(yaw_des - q[2])
        return Objective(self._A, self._b)
