"""End-effector frame task with the WDLS's 6 x 6 task-space weight Wx (SPEC 5, mirrors SPEC 4.1)."""

from __future__ import annotations

import numpy as np
import pinocchio as pin

from wbqp.errors import InputError
from wbqp.jit import kernel
from wbqp.tasks.base import Objective, Task, TickContext, n_columns


def frame_task_velocity(twist: np.ndarray, gain: float, p: np.ndarray, R: np.ndarray, p_ref: np.ndarray,
                        R_ref: np.ndarray, out: np.ndarray) -> np.ndarray:
    """Desired frame twist v = twist + gain [p_ref - p; log3(R_ref R^T)] (world axes, at the frame origin).

    ``twist`` is the executor's desired twist [m/s; rad/s]; ``gain`` [1/s] adds pose feedback on top of it (0 in the
    shipped configs: the executor already closes the loop, and the WDLS mirror needs v = twist exactly).
    """
    out[:] = twist
    if gain != 0.0:
        out[:3] += gain * (p_ref - p)
        out[3:] += gain * pin.log3(R_ref @ R.T)
    return out


@kernel
def weighted_rows(W: np.ndarray, J: np.ndarray, c0: int, v: np.ndarray, A: np.ndarray, b: np.ndarray) -> None:
    """A = W J[:, c0:c0 + n], b = W v (W (6, 6), J (6, nv), A (6, n)): the task's rows (:class:`FrameTask`)."""
    n = A.shape[1]
    for i in range(6):
        for j in range(n):
            s = 0.0
            for k in range(6):
                s += W[i, k] * J[k, c0 + j]
            A[i, j] = s
        s = 0.0
        for k in range(6):
            s += W[i, k] * v[k]
        b[i] = s


class FrameTask(Task):
    """cost = weight^2 || Wx (J qd - v) ||^2, J the world-aligned 6 x n Jacobian of ``frame`` [v; w].

    ``Wx`` is the same 6 x 6 task-space weight as the WDLS's (full or diagonal; a zero row drops that component,
    e.g. orientation rows 0 on a 5-DOF arm); ``v`` from :func:`frame_task_velocity`. YAML ``type: frame``
    (priority 0 by default): ``frame`` (default the robot's tool frame), ``Wx`` (6 values or 6 x 6), ``weight``,
    ``gain`` [1/s].
    """

    kind = "frame"
    keys = ("type", "name", "priority", "frame", "Wx", "weight", "gain")

    @classmethod
    def from_node(cls, node, robot, cols: slice, built: list) -> FrameTask:
        node.check_keys(cls.keys)
        return cls(robot, cols, node.weight("Wx", 6, definite=False), frame=node.string("frame", robot.tool_frame),
                   weight=node.number("weight", 1.0, quantity="weight"), gain=node.number("gain", 0.0, quantity="gain"),
                   name=node.string("name", cls.kind), priority=node.integer("priority", 0, min=0))

    def __init__(self, robot, cols: slice, Wx: np.ndarray, *, frame: str | None = None, weight: float = 1.0,
                 gain: float = 0.0, priority: int = 0, name: str = "ee"):
        Wx = np.asarray(Wx, dtype=float)
        if Wx.shape != (6, 6) or not np.all(np.isfinite(Wx)):
            raise InputError(f"task {name}: Wx must be a finite 6 x 6 matrix, got shape {Wx.shape}")
        self.name, self.priority, self.gain = name, int(priority), float(gain)
        self.frame = frame or robot.tool_frame
        self.fid = robot.frame_id(self.frame)
        self._jacobian = robot.frame_jacobian_reader(self.fid)  # robot.frame_jacobian_cached(fid), one call
        self.cols = cols
        self._c0 = cols.start or 0  # the variables are the columns c0.. of the public qd (variable_columns)
        self.Wx = Wx
        self.weight = weight  # sets W = weight Wx (_weighted)
        self._A = np.zeros((6, n_columns(robot, cols)))
        self._b = np.zeros(6)
        self._v = np.zeros(6)
        self._objective = Objective(self._A, self._b)  # the rows as objective() returns them

    def _weighted(self) -> None:
        self.W = self._weight * self.Wx

    def objective(self, ctx: TickContext) -> Objective:
        J = self._jacobian()
        v = ctx.twist  # v = twist exactly without pose feedback
        if self.gain != 0.0:
            M = ctx.robot.frame_placement_cached(self.fid)
            v = frame_task_velocity(ctx.twist, self.gain, M.translation, M.rotation, ctx.x_ref, ctx.R_ref, self._v)
        weighted_rows(self.W, J, self._c0, v, self._A, self._b)  # A = W J[:, cols], b = W v
        obj = self._objective
        if obj[0] is not self._A or obj[1] is not self._b:  # its buffers rebound (bind_rows)
            obj = self._objective = Objective(self._A, self._b)
        return obj

