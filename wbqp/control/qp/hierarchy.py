"""Strict priorities (SPEC 5): levels solved in order, each lower level kept on the higher levels' optimum.

After level k is solved (x_k), the achieved weighted task velocities A_j x of every level j <= k are frozen by
restricting the variable to x = x_k + N_k z, N_k an orthonormal basis of the null space of the stacked rows
[A_1; ...; A_k] (a rank-revealing QR: :func:`null_space_into`). Level k+1 then solves, over z,

    min 1/2 z^T N^T H_(k+1) N z + (N^T (H_(k+1) x_k + f_(k+1)))^T z
    s.t. lb - x_k <= N z <= ub - x_k,   cl - C x_k <= C N z <= cu - C x_k

so A_j (x_k + N z) = A_j x_k exactly for j <= k: a lower level cannot change a higher level's task velocity, and the
hard constraints hold at every level (z = 0 is feasible). A level that fails keeps x_k (safe: it is feasible).

The assembly is three compiled kernels (:mod:`wbqp.jit`) writing into buffers :class:`LowerLevels` allocates once:
:func:`null_space_into` (the basis, a pivoted Householder QR of the rows' transpose), :func:`lower_level_into` (the level's QP over z, its rows padded to a fixed
count as level 1's are, so that the backend's workspace is reused) and :func:`restrict_into` (the basis of the
next level). The QP's buffers are kept per null-space dimension r (one set the first time an r occurs).
"""

from __future__ import annotations

import numpy as np

from wbqp.control.qp.problem import QPData, gram
from wbqp.jit import kernel


@kernel
def null_space_into(A: np.ndarray, rows: int, rank_tol: float, N: np.ndarray, W: np.ndarray) -> int:
    """N[:, :r] = an orthonormal basis of the null space of A[:rows] (A (m, n), N (n, n)); returns r = n - rank.

    Householder QR with column pivoting of A^T (A^T P = Q R, the rank-revealing QR): the rank is the number of
    |R_kk| > ``rank_tol`` |R_00| (|R_00| the largest row norm of A, within sqrt(rows) of its largest singular
    value; the diagonal of a pivoted R follows the singular values), and the basis the last n - rank columns of Q.
    ``W`` (n, >= rows) is scratch (A^T, then the reflectors below R's diagonal)."""
    n = A.shape[1]
    m = rows
    for i in range(n):
        for j in range(m):
            W[i, j] = A[j, i]
    rank = 0
    r00 = 0.0
    steps = min(n, m)
    for k in range(steps):
        best, piv = -1.0, k  # the remaining column of largest norm (below row k)
        for j in range(k, m):
            s = 0.0
            for i in range(k, n):
                s += W[i, j] * W[i, j]
            if s > best:
                best, piv = s, j
        if piv != k:
            for i in range(n):
                W[i, k], W[i, piv] = W[i, piv], W[i, k]
        norm = np.sqrt(best)
        if k == 0:
            r00 = norm
        if not (norm > rank_tol * r00) or norm == 0.0:
            break
        rank += 1
        alpha = -norm if W[k, k] >= 0.0 else norm  # the reflector maps W[k:, k] onto alpha e_k
        W[k, k] -= alpha
        vnorm = 0.0
        for i in range(k, n):
            vnorm += W[i, k] * W[i, k]
        vnorm = np.sqrt(vnorm)
        for i in range(k, n):
            W[i, k] /= vnorm
        for j in range(k + 1, m):  # the remaining columns: (I - 2 v v^T) W[k:, j]
            d = 0.0
            for i in range(k, n):
                d += W[i, k] * W[i, j]
            for i in range(k, n):
                W[i, j] -= 2.0 * d * W[i, k]
    # Q = H_0 ... H_(rank-1); its last n - rank columns span the null space: N = Q[:, rank:], built from the identity
    r = n - rank
    for i in range(n):
        for j in range(r):
            N[i, j] = 1.0 if i == rank + j else 0.0
    for k in range(rank - 1, -1, -1):
        for j in range(r):
            d = 0.0
            for i in range(k, n):
                d += W[i, k] * N[i, j]
            for i in range(k, n):
                N[i, j] -= 2.0 * d * W[i, k]
    return r


@kernel
def product_into(A: np.ndarray, B: np.ndarray, m: int, k: int, p: int, out: np.ndarray) -> None:
    """out[:m, :p] = A[:m, :k] B[:k, :p]."""
    for i in range(m):
        for j in range(p):
            s = 0.0
            for c in range(k):
                s += A[i, c] * B[c, j]
            out[i, j] = s


@kernel
def restrict_into(N: np.ndarray, r: int, A: np.ndarray, rows: int, rank_tol: float, AN: np.ndarray,
                  B: np.ndarray, out: np.ndarray, W: np.ndarray) -> int:
    """The basis of the next level: N[:, :r'] <- N[:, :r] B, B (r, r') the null space of A[:rows] N[:, :r]
    (``AN`` (>= rows, n), ``B`` (n, n), ``out`` (n, n) and ``W`` (n, >= rows) scratch); returns r'."""
    n = N.shape[0]
    product_into(A, N, rows, n, r, AN)
    r2 = null_space_into(AN[:rows, :r], rows, rank_tol, B, W)
    product_into(N, B, n, r, r2, out)
    for i in range(n):
        for j in range(r2):
            N[i, j] = out[i, j]
    return r2


@kernel
def lower_level_into(H: np.ndarray, f: np.ndarray, x0: np.ndarray, N: np.ndarray, r: int, lb: np.ndarray,
                     ub: np.ndarray, C: np.ndarray, cl: np.ndarray, cu: np.ndarray, k: int, margin: float,
                     HN: np.ndarray, Hz: np.ndarray, fz: np.ndarray, Cz: np.ndarray, zl: np.ndarray,
                     zu: np.ndarray) -> None:
    """The QP of a lower level over z (module docstring) for H (n, n), f (n,) at x0 with the basis N[:, :r] and the
    hard limits (lb, ub; the k real rows of C, cl, cu): Hz (r, r), fz (r,), and the rows Cz (n + m, r) = [N; C N]
    with their limits zl, zu widened by ``margin`` (so that z = 0 stays feasible when x0 meets an active limit only
    to round-off); the rows beyond n + k read 0 z <= inf. ``HN`` (n, n) is scratch."""
    n = N.shape[0]
    product_into(H, N, n, n, r, HN)
    product_into(N.T, HN, r, n, r, Hz)  # Hz = N^T H N
    for i in range(r):
        s = 0.0
        for c in range(n):
            g = f[c]
            for d in range(n):
                g += H[c, d] * x0[d]
            s += N[c, i] * g
        fz[i] = s
    for i in range(n):
        for j in range(r):
            Cz[i, j] = N[i, j]
        zl[i] = (lb[i] - x0[i]) - margin
        zu[i] = (ub[i] - x0[i]) + margin
    for i in range(k):
        cx = 0.0
        for c in range(n):
            cx += C[i, c] * x0[c]
        for j in range(r):
            s = 0.0
            for c in range(n):
                s += C[i, c] * N[c, j]
            Cz[n + i, j] = s
        zl[n + i] = (cl[i] - cx) - margin
        zu[n + i] = (cu[i] - cx) + margin
    for i in range(n + k, Cz.shape[0]):
        for j in range(r):
            Cz[i, j] = 0.0
        zl[i] = -np.inf
        zu[i] = np.inf


@kernel
def step_into(x: np.ndarray, N: np.ndarray, z: np.ndarray) -> None:
    """x += N[:, :r] z (r = z's length)."""
    for i in range(x.shape[0]):
        s = 0.0
        for j in range(z.shape[0]):
            s += N[i, j] * z[j]
        x[i] += s


class LowerLevels:
    """Levels 2..K of the resolver (module docstring) over ``n`` variables with ``m`` rows at most, in buffers
    allocated here (and one QP's set per null-space dimension the first time it occurs)."""

    def __init__(self, n: int, m: int, rank_tol: float = 1e-9, margin: float = 1e-9):
        self.n, self.m = n, m
        self.rank_tol, self.margin = float(rank_tol), float(margin)
        self.x = np.zeros(n)  #: the result of the last :meth:`solve` (rewritten every tick)
        self._N = np.zeros((n, n))
        self._H = np.zeros((n, n))
        self._f = np.zeros(n)
        self._HN = np.zeros((n, n))
        self._B = np.zeros((n, n))
        self._out = np.zeros((n, n))
        self._AN = np.zeros((0, n))
        self._W = np.zeros((n, 0))
        self._qps: dict[int, QPData] = {}

    def _qp(self, r: int) -> QPData:
        """The buffers of a lower level over r variables: [z bounds (none); n + m rows] as DAQP takes them."""
        qp = self._qps.get(r)
        if qp is None:
            rows = self.n + self.m
            lower = np.full(r + rows, -np.inf)
            upper = np.full(r + rows, np.inf)
            qp = QPData(np.zeros((r, r)), np.zeros(r), lower[:r], upper[:r], np.zeros((rows, r)), lower[r:],
                        upper[r:], stacked=(lower, upper))
            self._qps[r] = qp
        return qp

    def solve(self, x0: np.ndarray, first: tuple[np.ndarray, int], levels: list[tuple[np.ndarray, np.ndarray, int]],
              reg: np.ndarray, hard: QPData, k: int, backend) -> tuple[np.ndarray, int]:
        """Solve levels 2..K after level 1 gave ``x0`` with weighted rows ``first`` = (A, rows: the real ones).

        ``levels`` holds (A, b, rows) stacked per lower level; ``reg`` is lambda^2 Wr^T Wr; ``hard`` the bounds and
        rows on x (its first ``k`` rows real). Returns (x, the number of lower levels that failed and kept the
        higher solution); x is :attr:`x`, rewritten by the next call.
        """
        x, N = self.x, self._N
        np.copyto(x, x0)
        A1, rows1 = first
        need = rows1
        for level in levels:
            need = max(need, level[2])
        if need > self._W.shape[1]:  # the QR's scratch holds the most rows of a level (grown, not per tick)
            self._W = np.zeros((self.n, 2 * need))
        r = null_space_into(A1, rows1, self.rank_tol, N, self._W)
        failed = 0
        last = len(levels) - 1
        for i, (A, b, rows) in enumerate(levels):
            if r == 0:
                break
            gram(A, b, rows, reg, self._H, self._f)
            qp = self._qp(r)
            lower_level_into(self._H, self._f, x, N, r, hard.lb, hard.ub, hard.C, hard.cl, hard.cu, k, self.margin,
                             self._HN, qp.H, qp.f, qp.C, qp.cl, qp.cu)  # cl, cu: the rows' part of the stacked limits
            sol = backend.solve(qp)
            if not sol.ok:
                failed += 1
                continue
            step_into(x, N, sol.x)
            if i < last:  # the null space of this level too, for the next one
                if self._AN.shape[0] < rows:
                    self._AN = np.zeros((rows, self.n))
                r = restrict_into(N, r, A, rows, self.rank_tol, self._AN, self._B, self._out, self._W)
        return x, failed
