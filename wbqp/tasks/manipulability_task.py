"""Manipulability task (SPEC 5): a gradient step that keeps the arm away from singular configurations."""

from __future__ import annotations

import math

import numpy as np

from wbqp.tasks.base import Objective, Task, TickContext, n_columns


def cross_columns(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Column-wise cross products of (3, n) arrays (``np.cross(a, b, axis=0)`` in a tenth of its time)."""
    return np.stack([a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]])


def manipulability_and_gradient(Jv: np.ndarray, Jw: np.ndarray, eps: float = 1e-12) -> tuple[float, np.ndarray]:
    """Yoshikawa manipulability m = sqrt(det(Jv Jv^T)) of the arm's position Jacobian and its gradient dm/dq.

    ``Jv``, ``Jw`` (3, n_arm): world-aligned linear and angular columns of the arm joints at the frame point p,
    in chain order. A revolute joint has a unit axis z_j = Jw[:, j]; a prismatic one has Jw[:, j] = 0 and the axis
    Jv[:, j]. The derivative of column j with respect to joint i (serial chain) is::

        dJv_j/dq_i = z_i x Jv_j   (i <= j, i revolute)        dJv_j/dq_i = z_j x Jv_i   (i > j, j revolute)

    and 0 otherwise (a prismatic joint turns nothing). With M = Jv Jv^T,
    dm/dq_i = m tr(M^-1 (dJv/dq_i) Jv^T) = m sum(dJv/dq_i * (M^-1 Jv)), summed with the triple product
    <z x a, b> = z . (a x b) as dm/dq_i = m (z_i . sum_{j >= i} Jv_j x K_j + Jv_i . sum_{j < i} K_j x z_j), K = M^-1 Jv
    (M^-1 from its adjugate), O(n) instead of the n x n table of the two cases.
    Units: m in m^3 per rad^3 for three revolute joints; gradient in m per rad.
    """
    n = Jv.shape[1]
    vx, vy, vz = Jv.tolist()  # a 3 x n problem: floats cost less than two dozen numpy calls on it
    wx, wy, wz = Jw.tolist()
    m00 = math.fsum(a * a for a in vx)
    m11 = math.fsum(a * a for a in vy)
    m22 = math.fsum(a * a for a in vz)
    m01 = math.fsum(a * b for a, b in zip(vx, vy))
    m02 = math.fsum(a * b for a, b in zip(vx, vz))
    m12 = math.fsum(a * b for a, b in zip(vy, vz))
    # adjugate of the symmetric M (its inverse times det)
    i00, i01, i02 = m11 * m22 - m12 * m12, m02 * m12 - m01 * m22, m01 * m12 - m02 * m11
    i11, i12, i22 = m00 * m22 - m02 * m02, m01 * m02 - m00 * m12, m00 * m11 - m01 * m01
    det = m00 * i00 + m01 * i01 + m02 * i02
    m = math.sqrt(max(det, 0.0))
    if m < eps:
        return m, np.zeros(n)
    grad = [0.0] * n
    sx = sy = sz = 0.0  # S_i = sum_{j >= i} Jv_j x K_j, K = M^-1 Jv
    for j in range(n - 1, -1, -1):
        ax, ay, az = vx[j], vy[j], vz[j]
        kx = (i00 * ax + i01 * ay + i02 * az) / det
        ky = (i01 * ax + i11 * ay + i12 * az) / det
        kz = (i02 * ax + i12 * ay + i22 * az) / det
        sx += ay * kz - az * ky
        sy += az * kx - ax * kz
        sz += ax * ky - ay * kx
        grad[j] = wx[j] * sx + wy[j] * sy + wz[j] * sz
    px = py = pz = 0.0  # P_i = sum_{j < i} K_j x z_j
    for i in range(n):
        ax, ay, az = vx[i], vy[i], vz[i]
        grad[i] += ax * px + ay * py + az * pz
        kx = (i00 * ax + i01 * ay + i02 * az) / det
        ky = (i01 * ax + i11 * ay + i12 * az) / det
        kz = (i02 * ax + i12 * ay + i22 * az) / det
        px += ky * wz[i] - kz * wy[i]
        py += kz * wx[i] - kx * wz[i]
        pz += kx * wy[i] - ky * wx[i]
    return m, np.array(grad) * m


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
        self.m = 0.0

    def objective(self, ctx: TickContext) -> Objective:
        J = ctx.robot.frame_jacobian_cached(self.fid)
        m, grad = manipulability_and_gradient(J[:3, 3:], J[3:, 3:])
        self.m = m
        if m < self.m_min:
            k = self._weight / self._unit
            self._A[0, self._off:] = k * grad
            self._b[0] = k * self.gain * (self.m_min - m)
        else:
            self._A[:] = 0.0
            self._b[0] = 0.0
        return Objective(self._A, self._b)
