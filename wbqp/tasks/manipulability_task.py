"""Manipulability task (SPEC 5): a gradient step that keeps the arm away from singular configurations."""

from __future__ import annotations

import numpy as np

from wbqp.tasks.base import Objective, TickContext


def manipulability_and_gradient(Jv: np.ndarray, Jw: np.ndarray, eps: float = 1e-12) -> tuple[float, np.ndarray]:
    """Yoshikawa manipulability m = sqrt(det(Jv Jv^T)) of the arm's position Jacobian and its gradient dm/dq.

    ``Jv``, ``Jw`` (3, n_arm): world-aligned linear and angular columns of the arm joints at the frame point p,
    in chain order. A revolute joint has a unit axis z_j = Jw[:, j]; a prismatic one has Jw[:, j] = 0 and the axis
    Jv[:, j]. The derivative of column j with respect to joint i (serial chain) is::

        dJv_j/dq_i = z_i x Jv_j   (i <= j, i revolute)        dJv_j/dq_i = z_j x Jv_i   (i > j, j revolute)

    and 0 otherwise (a prismatic joint turns nothing). With M = Jv Jv^T,
    dm/dq_i = m tr(M^-1 (dJv/dq_i) Jv^T) = m sum(dJv/dq_i * (M^-1 Jv)).
    Units: m in m^3 per rad^3 for three revolute joints; gradient in m per rad.
    """
    n = Jv.shape[1]
    M = Jv @ Jv.T
    det = max(float(np.linalg.det(M)), 0.0)
    m = float(np.sqrt(det))
    if m < eps:
        return m, np.zeros(n)
    K = np.linalg.solve(M, Jv)  # (3, n)
    rev = (Jw * Jw).sum(axis=0) > 0.25
    # skew(z_i) per joint (n, 3, 3); prismatic joints have z = 0 here, so their rows vanish by themselves
    S = np.zeros((n, 3, 3))
    S[:, 0, 1], S[:, 0, 2], S[:, 1, 2] = -Jw[2], Jw[1], -Jw[0]
    S[:, 1, 0], S[:, 2, 0], S[:, 2, 1] = Jw[2], -Jw[1], Jw[0]
    SJ = S @ Jv  # SJ[i, :, j] = z_i x Jv_j
    # dm/dq_i = m (sum_{j >= i} <z_i x Jv_j, K_j> + sum_{j < i, j revolute} <z_j x Jv_i, K_j>)
    P = np.einsum("iaj,aj->ij", SJ, K)  # P[i, j] = <z_i x Jv_j, K_j>
    up = np.triu(np.ones((n, n)))
    grad = (P * up).sum(axis=1) * rev
    Q = np.einsum("jai,aj->ij", SJ, K)  # Q[i, j] = <z_j x Jv_i, K_j>
    grad += (Q * np.tril(np.ones((n, n)), -1) * rev[None, :]).sum(axis=1)
    grad *= m
    return m, grad


class ManipulabilityTask:
    """cost = (weight / u)^2 (grad_m^T qd_arm - gain max(0, m_min - m))^2 while m < m_min, else no cost.

    Below the threshold ``m_min`` the task asks the manipulability to grow at rate gain (m_min - m) [1/s] along its
    gradient (:func:`manipulability_and_gradient`, arm joints, position rows of ``frame``); above it the row is zero.

    ``scale`` sets the unit u of the row: ``absolute`` u = 1 (the row in m^3/s: a youBot's m is at most ~0.015 m^3,
    its gradient ~1e-3 m^3/rad, so at weight 1 the cost is ~1e-4 of a posture task's and changes nothing);
    ``relative`` u = m_min (the row is the relative rate d(m / m_min)/dt [1/s], dimensionless per joint rate
    like the other tasks' rows, so ``weight`` compares with theirs on any robot).
    """

    def __init__(self, robot, cols: slice, *, frame: str | None = None, weight: float = 1.0, gain: float = 1.0,
                 m_min: float = 0.01, scale: str = "absolute", priority: int = 1, name: str = "manipulability"):
        if scale not in ("absolute", "relative"):
            raise ValueError(f"manipulability scale: expected 'absolute' or 'relative', got {scale!r}")
        self.name, self.priority = name, int(priority)
        self.gain, self.m_min, self.scale = float(gain), float(m_min), scale
        self.weight = float(weight) / (self.m_min if scale == "relative" and self.m_min > 0.0 else 1.0)
        self.fid = robot.frame_id(frame or robot.tool_frame)
        self.cols = cols
        n = len(range(*cols.indices(robot.nv)))
        self._off = 3 - (cols.start or 0)
        self._A = np.zeros((1, n))
        self._b = np.zeros(1)
        self.m = 0.0

    def objective(self, ctx: TickContext) -> Objective:
        J = ctx.robot.frame_jacobian_cached(self.fid)
        m, grad = manipulability_and_gradient(J[:3, 3:], J[3:, 3:])
        self.m = m
        if m < self.m_min:
            self._A[0, self._off:] = self.weight * grad
            self._b[0] = self.weight * self.gain * (self.m_min - m)
        else:
            self._A[:] = 0.0
            self._b[0] = 0.0
        return Objective(self._A, self._b)
