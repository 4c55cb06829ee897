"""Strict priorities (SPEC 5): levels solved in order, each lower level kept on the higher levels' optimum.

After level k is solved (x_k), the achieved weighted task velocities A_j x of every level j <= k are frozen by
restricting the variable to x = x_k + N_k z, N_k an orthonormal basis of the null space of the stacked rows
[A_1; ...; A_k] (thin SVD, singular values <= ``rank_tol`` s_max count as zero). Level k+1 then solves, over z,

    min 1/2 z^T N^T H_(k+1) N z + (N^T (H_(k+1) x_k + f_(k+1)))^T z
    s.t. lb - x_k <= N z <= ub - x_k,   cl - C x_k <= C N z <= cu - C x_k

so A_j (x_k + N z) = A_j x_k exactly for j <= k: a lower level cannot change a higher level's task velocity, and the
hard constraints hold at every level (z = 0 is feasible). A level that fails keeps x_k (safe: it is feasible).
"""

from __future__ import annotations

import numpy as np

from wbqp.control.qp.problem import QPData


def null_space(A: np.ndarray, rank_tol: float = 1e-9) -> np.ndarray:
    """Orthonormal basis (n, n - rank) of the null space of A (m, n), from its SVD."""
    if A.shape[0] == 0:
        return np.eye(A.shape[1])
    _, s, Vt = np.linalg.svd(A, full_matrices=True)
    smax = s[0] if s.size else 0.0
    rank = int(np.count_nonzero(s > rank_tol * max(smax, 1e-300))) if smax > 0 else 0
    return Vt[rank:].T


def lower_level_qp(H: np.ndarray, f: np.ndarray, x0: np.ndarray, N: np.ndarray, hard: QPData,
                   margin: float = 1e-9) -> QPData:
    """The QP of a lower level over z (module docstring); ``hard`` carries the bounds and rows on x. The limits
    are widened by ``margin`` so that z = 0 stays feasible when x0 meets an active limit only to round-off."""
    r = N.shape[1]
    Hz = N.T @ H @ N
    fz = N.T @ (H @ x0 + f)
    C = np.vstack([N, hard.C @ N]) if hard.C.shape[0] else N
    Cx0 = hard.C @ x0 if hard.C.shape[0] else np.zeros(0)
    cl = np.concatenate([hard.lb - x0, hard.cl - Cx0]) - margin
    cu = np.concatenate([hard.ub - x0, hard.cu - Cx0]) + margin
    inf = np.full(r, np.inf)
    return QPData(Hz, fz, -inf, inf, C, cl, cu)


def solve_lower_levels(x0: np.ndarray, first_rows: np.ndarray, levels: list[tuple[np.ndarray, np.ndarray]],
                       reg: np.ndarray, hard: QPData, backend, rank_tol: float = 1e-9) -> tuple[np.ndarray, int]:
    """Solve levels 2..K after level 1 gave ``x0`` with weighted rows ``first_rows`` (module docstring).

    ``levels`` holds (A, b) stacked per lower level; ``reg`` is lambda^2 Wr^T Wr. Returns (x, number of lower
    levels that failed and kept the higher solution).
    """
    x = x0.copy()
    N = null_space(first_rows, rank_tol)
    failed = 0
    last = len(levels) - 1
    for i, (A, b) in enumerate(levels):
        if N.shape[1] == 0:
            break
        H = A.T @ A + reg
        f = -(A.T @ b)
        qp = lower_level_qp(H, f, x, N, hard)
        sol = backend.solve(qp)
        if not sol.ok:
            failed += 1
            continue
        x = x + N @ sol.x
        if i < last:  # the null space of this level too, for the next one
            N = N @ null_space(A @ N, rank_tol)
    return x, failed
