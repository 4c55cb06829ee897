"""Base regularisation task (SPEC 5): penalises base motion so that the arm moves first."""

from __future__ import annotations

import numpy as np

from wbqp.errors import InputError
from wbqp.tasks.base import Objective, Task, TickContext, n_columns


class BaseRegularizationTask(Task):
    """cost = weight^2 || diag(w) qd_base ||^2, qd_base = [xdot, ydot, yawdot] (world axes) [m/s, rad/s].

    ``base_weights`` w (3,) weigh translation and rotation separately (default 1, 1, 1). YAML
    ``type: base_regularization``: ``weight``, ``base_weights``.
    """

    kind = "base_regularization"
    keys = ("type", "name", "priority", "weight", "base_weights")
    joint_rows = True

    @classmethod
    def from_node(cls, node, robot, cols: slice, built: list) -> BaseRegularizationTask:
        node.check_keys(cls.keys)
        bw = node.vector("base_weights", 3, quantity="weight") if "base_weights" in node else None
        return cls(robot, cols, weight=node.number("weight", 1.0, quantity="weight"), base_weights=bw,
                   name=node.string("name", cls.kind), priority=node.integer("priority", 1, min=0))

    def __init__(self, robot, cols: slice, *, weight: float = 1.0, base_weights: np.ndarray | None = None,
                 priority: int = 1, name: str = "base"):
        if (cols.start or 0) != 0:
            raise InputError(f"task {name}: the base is locked, a base task has no variable to act on")
        self.name, self.priority = name, int(priority)
        w = np.ones(3) if base_weights is None else np.asarray(base_weights, dtype=float)
        if w.shape != (3,):
            raise InputError(f"task {name}: base_weights needs 3 values, got {w.size}")
        n = n_columns(robot, cols)
        self._A = np.zeros((3, n))
        self._bw = w
        self._b = np.zeros(3)
        self.weight = weight

    def _weighted(self) -> None:
        self._A[np.arange(3), np.arange(3)] = self._weight * self._bw

    def objective(self, ctx: TickContext) -> Objective:
        return Objective(self._A, self._b)
