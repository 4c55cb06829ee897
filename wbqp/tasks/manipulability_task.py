"""Manipulability task (SPEC 5): a gradient step that keeps the arm away from singular configurations."""

from __future__ import annotations

import math

import numpy as np

from wbqp.jit import kernel
from wbqp.tasks.base import Objective, Task, TickContext, n_columns


def manipulability_and_gradient(Jv: np.ndarray, Jw: np.ndarray, eps: float = 1e-12) -> tuple[float, np.ndarray]:
    """Yoshikawa manipulability m = sqrt(det(Jv Jv^T)) of the arm's position Jacobian and its gradient dm/dq.

    ``Jv``, ``Jw`` (3, n_arm): world-aligned linear and angular columns of the arm joints at the frame point p,
    in chain order. A revolute joint has a unit axis z_j = Jw[:, j]; a prismatic one has Jw[:, j] = 0 and the axis
    Jv[:, j]. The derivative of column j with respect to joint i (serial chain) is::

        dJv_j/dq_i = z_i x Jv_j   (i <= j, i revolute)        dJv_j/dq_i = z_j x Jv_i   (i > j, j revolute)

    and 0 otherwise (a prismatic joint turns nothing). With M = Jv Jv^T,
    dm/dq_i = m tr(M^-1 (dJv/dq_i) Jv^T) = m sum(dJv/dq_i * (M^-1 Jv)), summed with the triple product
    <z x a, b> = z . (a x b) as dm/dq_i = m (z_i . sum_{j >= i} Jv_j x K_j + Jv_i . sum_{j < i} K_j x z_j), K = M^-1 Jv
    (M^-1 from its adjugate), O(n) instead of the n x n table of the two cases (the kernel
    :func:`manipulability_gradient`). Units: m in m^3 per rad^3 for three revolute joints; gradient in m per rad.
    """
    grad = np.zeros(Jv.shape[1])
    m = manipulability_gradient(np.vstack([Jv, Jw]), 0, eps, grad)
    return m, grad


@kernel
def manipulability_gradient(J: np.ndarray, c0: int, eps: float, grad: np.ndarray) -> float:
    """m and dm/dq of :func:`manipulability_and_gradient` for the columns c0.. of J (6, nv: rows 0-2 Jv, 3-5 Jw);
    the gradient into ``grad`` (nv - c0,), zero when m < eps; returns m."""
    n = J.shape[1] - c0
    m00 = m11 = m22 = m01 = m02 = m12 = 0.0
    for j in range(n):
        ax, ay, az = J[0, c0 + j], J[1, c0 + j], J[2, c0 + j]
        m00 += ax * ax
        m11 += ay * ay
        m22 += az * az
        m01 += ax * ay
        m02 += ax * az
        m12 += ay * az
    # adjugate of the symmetric M (its inverse times det)
    i00, i01, i02 = m11 * m22 - m12 * m12, m02 * m12 - m01 * m22, m01 * m12 - m02 * m11
    i11, i12, i22 = m00 * m22 - m02 * m02, m01 * m02 - m00 * m12, m00 * m11 - m01 * m01
    det = m00 * i00 + m01 * i01 + m02 * i02
    m = math.sqrt(max(det, 0.0))
    if m < eps:
        for j in range(n):
            grad[j] = 0.0
        return m
    sx = sy = sz = 0.0  # S_i = sum_{j >= i} Jv_j x K_j, K = M^-1 Jv
    for j in range(n - 1, -1, -1):
        ax, ay, az = J[0, c0 + j], J[1, c0 + j], J[2, c0 + j]
        kx = (i00 * ax + i01 * ay + i02 * az) / det
        ky = (i01 * ax + i11 * ay + i12 * az) / det
        kz = (i02 * ax + i12 * ay + i22 * az) / det
        sx += ay * kz - az * ky
        sy += az * kx - ax * kz
        sz += ax * ky - ay * kx
        grad[j] = J[3, c0 + j] * sx + J[4, c0 + j] * sy + J[5, c0 + j] * sz
    px = py = pz = 0.0  # P_i = sum_{j < i} K_j x z_j
    for i in range(n):
        ax, ay, az = J[0, c0 + i], J[1, c0 + i], J[2, c0 + i]
        wx, wy, wz = J[3, c0 + i], J[4, c0 + i], J[5, c0 + i]
        grad[i] += ax * px + ay * py + az * pz
        kx = (i00 * ax + i01 * ay + i02 * az) / det
        ky = (i01 * ax + i11 * ay + i12 * az) / det
        kz = (i02 * ax + i12 * ay + i22 * az) / det
        px += ky * wz - kz * wy
        py += kz * wx - kx * wz
        pz += kx * wy - ky * wx
    for j in range(n):
        grad[j] *= m
    return m


@kernel
def manipulability_objective(J: np.ndarray, m_min: float, k: float, gain: float, off: int, grad: np.ndarray,
                             A: np.ndarray, b: np.ndarray) -> float:
    """The row of :class:`ManipulabilityTask` into A (1, n), b (1,) from the frame Jacobian J (6, nv, arm columns
    from 3): A[0, off:] = k grad_m, b = k gain (m_min - m) while m < m_min, else zero; returns m."""
    m = manipulability_gradient(J, 3, 1e-12, grad)
    if m < m_min:
        for j in range(grad.shape[0]):
            A[0, off + j] = k * grad[j]
        b[0] = k * gain * (m_min - m)
    else:
        for j in range(A.shape[1]):
            A[0, j] = 0.0
        b[0] = 0.0
    return m


class ManipulabilityTask(Task):
    """cost = (weight / u)^2 (grad_m^T qd_arm - gain max(0, m_min - m))^2 while m < m_min, else no cost.

    Below the threshold ``m_min`` the task asks the manipulability to grow at rate gain (m_min - m) [1/s] along its
    gradient (:func:`manipulability_and_gradient`, arm joints, position rows of ``frame``); above it the row is zero.

    ``scale`` sets the unit u of the row: ``absolute`` u = 1 (the row in m^3/s: a youBot's m is at most ~0.015 m^3,
    its gradient ~1e-3 m^3/rad, so at weight 1 the cost is ~1e-4 of a posture task's and changes nothing);
    ``relative`` u = m_min (the row is the relative rate d(m / m_min)/dt [1/s], dimensionless per joint rate
    like the other tasks' rows, so ``weight`` compares with theirs on any robot). YAML ``type: manipulability``:
    ``frame``, ``weight``, ``gain``, ``m_min``, ``scale``.
    """

    kind = "manipulability"
    keys = ("type", "name", "priority", "frame", "weight", "gain", "m_min", "scale")

    @classmethod
    def from_node(cls, node, robot, cols: slice, built: list) -> ManipulabilityTask:
        node.check_keys(cls.keys)
        return cls(robot, cols, frame=node.string("frame", robot.tool_frame),
                   weight=node.number("weight", 1.0, quantity="weight"), gain=node.number("gain", 1.0, quantity="gain"),
                   m_min=node.number("m_min", 0.01, quantity="manipulability"),
                   scale=node.string("scale", "absolute", choices=("absolute", "relative")),
                   name=node.string("name", cls.kind), priority=node.integer("priority", 1, min=0))

    def __init__(self, robot, cols: slice, *, frame: str | None = None, weight: float = 1.0, gain: float = 1.0,
                 m_min: float = 0.01, scale: str = "absolute", priority: int = 1, name: str = "manipulability"):
        if scale not in ("absolute", "relative"):
            raise ValueError(f"manipulability scale: expected 'absolute' or 'relative', got {scale!r}")
        self.name, self.priority = name, int(priority)
        self.gain, self.m_min, self.scale = float(gain), float(m_min), scale
        self._unit = self.m_min if scale == "relative" and self.m_min > 0.0 else 1.0  # u of the class docstring
        self.weight = weight
        self.fid = robot.frame_id(frame or robot.tool_frame)
        self.cols = cols
        n = n_columns(robot, cols)
        self._off = 3 - (cols.start or 0)
        self._A = np.zeros((1, n))
        self._b = np.zeros(1)
        self._grad = np.zeros(robot.nv - 3)
        self.m = 0.0

    def objective(self, ctx: TickContext) -> Objective:
        J = ctx.robot.frame_jacobian_cached(self.fid)
        self.m = manipulability_objective(J, self.m_min, self._weight / self._unit, self.gain, self._off, self._grad,
                                          self._A, self._b)
        return Objective(self._A, self._b)
