"""Weighted damped least squares (SPEC 4.1), with the semantics of KDL's ``ChainIkSolverVel_wdls``.

For a Jacobian J (m x n), a task-space weight Wx (m x m), a joint-space weight Wq (n x n) and a damping lambda::

    J~ = Wx J Wq = U S V^T                                   (thin SVD)
    qd = Wq V diag(s_i / (s_i^2 + lambda^2)) U^T Wx v         (= Wq (J~^T J~ + lambda^2 I)^-1 J~^T Wx v)

lambda = 0 is the weighted pseudo-inverse qd = Wq J~^+ Wx v (singular values below ``eps`` are treated as zero).
The singular values s of J~ are returned: the thesis published them and the split policy uses the smallest one.

``damping="all"`` (default) is the formula above (SPEC 4.1). ``damping="kdl"`` is what KDL's ChainIkSolverVel_wdls
(orocos_kdl ``CartToJnt``) actually computes: only singular values below ``eps`` are damped, with
lambda_s = sqrt(1 - (sigma_min / eps)^2) lambda when sigma_min < eps (sigma_min = s_6 for >= 6 joints, else 0), and
the others are inverted exactly (1 / s_i); KDL's default eps is 1e-5.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

DAMPING_MODES = ("all", "kdl")


def wdls_gains(s: np.ndarray, lam: float, eps: float = 1e-12, damping: str = "all", n_joints: int = 0
               ) -> np.ndarray:
    """The damped inverse of the singular values (module doc).

    ``all``: s_i / (s_i^2 + lambda^2); for lambda = 0, 1 / s_i with s_i < ``eps`` treated as zero.
    ``kdl``: 1 / s_i for s_i >= eps; s_i / (s_i^2 + lambda_s^2) below (0 when both vanish), with
    lambda_s = sqrt(1 - (sigma_min / eps)^2) lambda if sigma_min < eps else 0, sigma_min = s_6 when
    ``n_joints`` >= 6, else 0.
    """
    if damping == "kdl":
        sigma_min = float(s[5]) if n_joints >= 6 and s.shape[0] > 5 else 0.0
        lam_s = np.sqrt(1.0 - (sigma_min / eps) ** 2) * lam if sigma_min < eps else 0.0
        small = s < eps
        gain = np.divide(1.0, s, out=np.zeros_like(s), where=~small)
        den = s * s + lam_s * lam_s
        np.divide(s, den, out=gain, where=small & (den > 0.0))
        return gain
    if lam == 0.0:
        return np.divide(1.0, s, out=np.zeros_like(s), where=s > eps)
    return s / (s * s + lam * lam)


def wdls(J: np.ndarray, v: np.ndarray, Wx: np.ndarray, Wq: np.ndarray, lam: float,
         eps: float = 1e-12, damping: str = "all") -> tuple[np.ndarray, np.ndarray]:
    """WDLS: qd = Wq V diag(s_i / (s_i^2 + lambda^2)) U^T Wx v with U S V^T = svd(Wx J Wq).

    Args:
        J: Jacobian (m, n) [m/s or rad/s per joint unit].
        v: desired task velocity (m,) (a twist [v; w]: m/s, rad/s).
        Wx: task-space weight (m, m). Wq: joint-space weight (n, n). lam: damping lambda (>= 0, task units).
        eps: singular values below it get a zero inverse when lambda = 0 (``all``), or are damped (``kdl``).
        damping: ``all`` (SPEC 4.1) or ``kdl`` (module doc).

    Returns:
        (qd (n,), s (min(m, n),) singular values of Wx J Wq, descending).
    """
    U, s, Vt = np.linalg.svd(Wx @ J @ Wq, full_matrices=False)
    qd = Wq @ (Vt.T @ (wdls_gains(s, lam, eps, damping, J.shape[1]) * (U.T @ (Wx @ v))))
    return qd, s


def smallest_singular_value(s: np.ndarray, Wx: np.ndarray) -> float:
    """s_min of the weighted Jacobian over its rows with non-zero weight (SPEC 4.2), from the singular values ``s``
    (descending) of Wx J Wq: rows of Wx that are zero give zero rows of Wx J Wq, so the singular values of the k
    weighted rows are the k largest of ``s``; s_min = s[k - 1] (0 when the matrix has fewer than k columns)."""
    k = int(np.count_nonzero(np.any(Wx != 0.0, axis=1)))
    return float(s[k - 1]) if 0 < k <= s.shape[0] else 0.0


@dataclass
class WDLSSolver:
    """A WDLS with fixed weights (SPEC 4.1): ``solve(J, v) -> (qd, s)``; ``Wx`` (m, m), ``Wq`` (n, n), ``lam``,
    ``damping`` (``all`` | ``kdl``) and ``eps`` as in :func:`wdls`."""

    Wx: np.ndarray
    Wq: np.ndarray
    lam: float = 0.0
    damping: str = "all"
    eps: float = 1e-12

    def __post_init__(self) -> None:
        self.Wx = np.asarray(self.Wx, dtype=float)
        self.Wq = np.asarray(self.Wq, dtype=float)

    def decompose(self, J: np.ndarray) -> np.ndarray:
        """SVD of Wx J Wq, kept for :meth:`apply`; returns the singular values s (descending)."""
        U, s, Vt = np.linalg.svd(self.Wx @ J @ self.Wq, full_matrices=False)
        self._UtWx = U.T @ self.Wx
        self._WqV = self.Wq @ Vt.T
        self._gain = wdls_gains(s, self.lam, self.eps, self.damping, J.shape[1])
        return s

    def apply(self, v: np.ndarray) -> np.ndarray:
        """qd = Wq V diag(s_i / (s_i^2 + lambda^2)) U^T Wx v for the last :meth:`decompose`."""
        return self._WqV @ (self._gain * (self._UtWx @ v))

    def solve(self, J: np.ndarray, v: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """qd and the singular values of Wx J Wq (see :func:`wdls`)."""
        s = self.decompose(J)
        return self.apply(v), s

    def s_min(self, s: np.ndarray) -> float:
        """Smallest singular value over the rows with non-zero weight (:func:`smallest_singular_value`)."""
        return smallest_singular_value(s, self.Wx)
