"""Posture (joint-centering) task (SPEC 5)."""

from __future__ import annotations

import numpy as np

from wbqp.errors import InputError
from wbqp.jit import kernel
from wbqp.tasks.base import Objective, Task, TickContext, n_columns


def posture_target(robot, target: str | np.ndarray) -> np.ndarray:
    """The arm target (n_arm,): ``"center"`` = midpoint of each joint's limits (0 for an unbounded joint), a named
    configuration of the robot (``"home"``...), or explicit values [rad or m]."""
    if isinstance(target, str):
        if target == "center":
            lo, hi = robot.q_lower[3:], robot.q_upper[3:]
            finite = np.isfinite(lo) & np.isfinite(hi)
            return np.where(finite, 0.5 * (np.where(finite, lo, 0.0) + np.where(finite, hi, 0.0)), 0.0)
        return robot.named_configuration(target)[3:].copy()
    arr = np.asarray(target, dtype=float)
    if arr.shape != (robot.n_arm,):
        raise InputError(f"posture target: expected {robot.n_arm} arm joint values, got {arr.size}")
    return arr


class PostureTask(Task):
    """cost = weight^2 || diag(w) (qd_arm - gain (q_target - q_arm)) ||^2 over the arm joints.

    ``gain`` [1/s] pulls the arm towards ``q_target`` (joint-centering with the limits' midpoint); ``joint_weights``
    w (n_arm,) scale each joint's row (default 1). YAML ``type: posture``: ``target`` (``center``, a named
    configuration or n_arm values), ``weight``, ``gain``, ``joint_weights``.
    """

    kind = "posture"
    keys = ("type", "name", "priority", "target", "weight", "gain", "joint_weights")
    joint_rows = True

    @classmethod
    def from_node(cls, node, robot, cols: slice, built: list) -> PostureTask:
        node.check_keys(cls.keys)
        raw = node.raw("target", "center")
        target = raw if isinstance(raw, str) else node.vector("target", robot.n_arm, quantity="joint_position")
        jw = node.vector("joint_weights", robot.n_arm, quantity="weight") if "joint_weights" in node else None
        return cls(robot, cols, target=target, weight=node.number("weight", 1.0, quantity="weight"),
                   gain=node.number("gain", 1.0, quantity="gain"), joint_weights=jw, name=node.string("name", cls.kind),
                   priority=node.integer("priority", 1, min=0))

    def __init__(self, robot, cols: slice, *, target: str | np.ndarray = "center", weight: float = 1.0,
                 gain: float = 1.0, joint_weights: np.ndarray | None = None, priority: int = 1,
                 name: str = "posture"):
        self.name, self.priority = name, int(priority)
        self.gain = float(gain)
        self.q_target = posture_target(robot, target)
        w = np.ones(robot.n_arm) if joint_weights is None else np.asarray(joint_weights, dtype=float)
        if w.shape != (robot.n_arm,):
            raise InputError(f"task {name}: joint_weights needs {robot.n_arm} values, got {w.size}")
        self._jw = w
        n = n_columns(robot, cols)
        self._diag = (np.arange(robot.n_arm), 3 - (cols.start or 0) + np.arange(robot.n_arm))  # arm columns
        self._A = np.zeros((robot.n_arm, n))
        self._b = np.zeros(robot.n_arm)
        self.weight = weight

    def _weighted(self) -> None:
        self._w = self._weight * self._jw
        self._A[self._diag] = self._w
        self._wg = self._w * self.gain

    def objective(self, ctx: TickContext) -> Objective:
        posture_rows(self.q_target, ctx.q, self._wg, self._b)
        return Objective(self._A, self._b)


@kernel
def posture_rows(target: np.ndarray, q: np.ndarray, wg: np.ndarray, b: np.ndarray) -> None:
    """b = w gain (q_target - q_arm) (the arm joints from q[3])"""
    for j in range(b.shape[0]):
        b[j] = (target[j] - q[3 + j]) * wg[j]
