"""One QP of the resolver and the assembly of its data (SPEC 5).

Every backend solves the same form::

    minimise   1/2 x^T H x + f^T x
    subject to lb <= x <= ub                 (simple bounds, -inf / +inf allowed)
               cl <= C x <= cu               (general rows, -inf / +inf allowed)

For a priority level with tasks k: H = sum_k A_k^T A_k + lambda^2 Wr^T Wr, f = -sum_k A_k^T b_k, where
(A_k, b_k) = (W_k J_k, W_k v_k) are the tasks' weighted rows, so the cost is sum_k ||W_k (J_k qd - v_k)||^2 plus
the damping lambda^2 ||Wr qd||^2 (times 1/2). Wr = Wq^-1 for the WDLS's joint weight Wq (docs/qp.md: "mirror").
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from wbqp.jit import kernel


@dataclass
class QPData:
    """min 1/2 x'Hx + f'x s.t. lb <= x <= ub, cl <= C x <= cu (see the module docstring)."""

    H: np.ndarray
    f: np.ndarray
    lb: np.ndarray
    ub: np.ndarray
    C: np.ndarray
    cl: np.ndarray
    cu: np.ndarray
    #: optional (lower, upper) arrays of n + m whose first n entries are lb/ub and the rest cl/cu (the resolver's
    #: level-1 buffers are laid out so), for a backend that takes bounds and rows stacked (DAQP)
    stacked: tuple[np.ndarray, np.ndarray] | None = field(default=None, repr=False)

    @property
    def n(self) -> int:
        return self.f.shape[0]

    def max_violation(self, x: np.ndarray) -> float:
        """Largest violation of the bounds and rows by x (0 when feasible)."""
        v = max(float(np.max(self.lb - x, initial=0.0)), float(np.max(x - self.ub, initial=0.0)))
        if self.C.shape[0]:
            Cx = self.C @ x
            v = max(v, float(np.max(self.cl - Cx, initial=0.0)), float(np.max(Cx - self.cu, initial=0.0)))
        return v


@dataclass
class Level1:
    """Level 1 of a tick as :meth:`~wbqp.control.qp.resolver.QPResolver.build` assembles it.

    Attributes:
        qp: the QP (the resolver's own buffers, rewritten every tick).
        objectives: the level-1 tasks' weighted rows (A, b).
        conflict: bounds that did not meet somewhere (:func:`intersect_bounds`): the status is DEGRADED.
        rows: the number of real rows of ``qp.C`` this tick (the rest is padding, 0 x <= inf).
        stacked: the objectives' rows stacked, (A, b, the number of real rows), as :func:`stack_objectives` gives
            them (the resolver's buffers).
    """

    qp: QPData
    objectives: list
    conflict: bool
    rows: int
    stacked: tuple | None = None


@kernel
def gram(A: np.ndarray, b: np.ndarray, rows: int, reg: np.ndarray, H: np.ndarray, f: np.ndarray) -> None:
    """The cost of a level from its stacked weighted rows (module docstring), in place: H = A^T A + reg,
    f = -A^T b over the first ``rows`` rows of A (m, n) and b (m,); ``reg`` (n, n) symmetric."""
    n = H.shape[0]
    for i in range(n):
        for j in range(i, n):
            s = 0.0
            for k in range(rows):
                s += A[k, i] * A[k, j]
            H[i, j] = s + reg[i, j]
            H[j, i] = s + reg[j, i]
        s = 0.0
        for k in range(rows):
            s += A[k, i] * b[k]
        f[i] = -s


def stack_objectives(objectives: list, A: np.ndarray, b: np.ndarray) -> tuple[np.ndarray, np.ndarray, int]:
    """The (A_k, b_k) rows of ``objectives`` stacked into A (m, n) and b (m,): (A, b, rows). The buffers are
    returned as they are when they hold the rows, else new ones twice the size (the caller keeps them)."""
    rows = 0
    for Ak, _ in objectives:
        rows += Ak.shape[0]
    if rows > A.shape[0]:
        A, b = np.zeros((2 * rows, A.shape[1])), np.zeros(2 * rows)
    k = 0
    for Ak, bk in objectives:
        r = Ak.shape[0]
        A[k:k + r] = Ak
        b[k:k + r] = bk
        k += r
    return A, b, rows


@kernel
def copy_bounds(lb: np.ndarray, ub: np.ndarray, lo: np.ndarray, hi: np.ndarray) -> None:
    """lb[:] = lo, ub[:] = hi (the first bound constraint's interval, as it is)."""
    for i in range(lb.shape[0]):
        lb[i] = lo[i]
        ub[i] = hi[i]


@kernel
def assemble_level(A: np.ndarray, b: np.ndarray, rows: int, reg: np.ndarray, H: np.ndarray, f: np.ndarray,
                   bstack: np.ndarray, nb: int, lb: np.ndarray, ub: np.ndarray) -> bool:
    """A level's cost and bounds in one call: :func:`gram` (H, f), and [lb, ub] from the ``nb`` bound constraints'
    intervals ``bstack[i] = (lower, upper)`` in precedence order, the first as it is (:func:`copy_bounds`), each
    next intersected into them (:func:`intersect_bounds`); none: -inf, +inf. Returns True when two did not meet
    somewhere (the conflict)."""
    gram(A, b, rows, reg, H, f)
    if nb == 0:
        for i in range(lb.shape[0]):
            lb[i] = -np.inf
            ub[i] = np.inf
        return False
    copy_bounds(lb, ub, bstack[0, 0], bstack[0, 1])
    conflict = False
    for j in range(1, nb):
        if intersect_bounds(lb, ub, bstack[j, 0], bstack[j, 1]):
            conflict = True
    return conflict


@kernel
def put_rows(C: np.ndarray, cu: np.ndarray, k: int, G: np.ndarray, h: np.ndarray) -> int:
    """C[k:k + r] = G, cu[k:k + r] = h for the r = len(h) rows of one row constraint; returns k + r, or -1 (nothing
    written) when G is not (r, C's columns) or the rows do not fit below row k."""
    r = h.shape[0]
    if G.shape[0] != r or G.shape[1] != C.shape[1] or k + r > C.shape[0] or cu.shape[0] < C.shape[0]:
        return -1
    for i in range(r):
        for j in range(C.shape[1]):
            C[k + i, j] = G[i, j]
        cu[k + i] = h[i]
    return k + r


@kernel
def intersect_bounds(lo: np.ndarray, hi: np.ndarray, lower: np.ndarray, upper: np.ndarray) -> bool:
    """Intersect [lo, hi] with [lower, upper] in place, by precedence: the new interval is clipped into the current
    one, so where they do not meet it collapses onto the current interval's nearer end (the earlier constraint
    wins): hi' = max(min(upper, hi), lo), lo' = min(max(lower, lo), hi'). Returns True when the two did not meet
    somewhere (max(lower, lo) > min(upper, hi): a conflict the resolver reports as degraded)."""
    conflict = False
    for i in range(lo.shape[0]):
        a = np.maximum(lower[i], lo[i])
        b = np.minimum(upper[i], hi[i])
        if a > b:
            conflict = True
        h = np.maximum(b, lo[i])
        hi[i] = h
        lo[i] = np.minimum(a, h)
    return conflict


@kernel
def clip_and_check(x: np.ndarray, lb: np.ndarray, ub: np.ndarray, C: np.ndarray, cu: np.ndarray, k: int,
                   moving: np.ndarray, tol: float) -> int:
    """The command's last checks: -1 when x is not finite (x untouched); else x clipped into [lb, ub] in place
    and the activity: 1 a bound of a ``moving`` variable (indices) within ``tol`` of x, 2 one of the first k rows
    C x <= cu within ``tol`` of its limit, 3 both, 0 none."""
    s = 0.0
    for i in range(x.shape[0]):
        s += x[i]
    if not np.isfinite(s):
        return -1
    for i in range(x.shape[0]):
        x[i] = np.minimum(np.maximum(x[i], lb[i]), ub[i])
    out = 0
    for j in range(moving.shape[0]):
        i = moving[j]
        if x[i] - lb[i] <= tol or ub[i] - x[i] <= tol:
            out = 1
            break
    for i in range(k):
        cx = 0.0
        for c in range(x.shape[0]):
            cx += C[i, c] * x[c]
        if cu[i] - cx <= tol:
            out += 2
            break
    return out


def whitened(qp: QPData) -> tuple[QPData, np.ndarray] | None:
    """The same QP in whitened coordinates y = L^T x, H = L L^T (Cholesky): x = M y with M = L^-T, so

        min 1/2 ||y||^2 + (M^T f)^T y   s.t.   lb <= M y <= ub,   cl <= C M y <= cu

    (the bounds become rows). Its Hessian is the identity: a first-order solver's error in y is not amplified by the
    1/lambda^2 of the damping's flat directions (only by ||M|| = 1/sqrt(min eig H) when mapped back). Returns
    (the whitened QP, M), or None when H is not positive definite."""
    try:
        L = np.linalg.cholesky(qp.H)
    except np.linalg.LinAlgError:
        return None
    M = np.linalg.inv(L).T
    n = qp.n
    inf = np.full(n, np.inf)
    C = np.vstack([M, qp.C @ M]) if qp.C.shape[0] else M
    cl = np.concatenate([qp.lb, qp.cl])
    cu = np.concatenate([qp.ub, qp.cu])
    return QPData(np.eye(n), M.T @ qp.f, -inf, inf, C, cl, cu), M


def polish(qp: QPData, x: np.ndarray, active_tol: float = 1e-6, tol: float = 1e-9) -> np.ndarray | None:
    """The exact optimum from an approximate one, by its active set (as OSQP's polishing does).

    The bounds and rows within ``active_tol`` of a limit at ``x`` are taken as active, g_i^T x = beta_i (signed so
    that g_i^T x <= beta_i is the constraint), and the KKT system [H G^T; G 0] [x; mu] = [-f; beta] is solved.
    While a multiplier is below -tol, the constraint with the most negative one is dropped and the system solved
    again (the drop step of a primal active-set method; a constraint taken as active by ``active_tol`` that is not
    active at the optimum). If that ends infeasible (dependent active rows, more than n at a vertex), the first
    solution is kept with multipliers >= 0 from nonnegative least squares (and complementary to 1e-13: the
    least-squares solution of dependent rows need not sit exactly on each of them). The result is returned if it is
    feasible to ``tol``, its multipliers are >= -tol and it is stationary to 1e-12: then it is the optimum of the
    strictly convex QP; else None.
    """
    n = qp.n
    eye = np.eye(n)
    rows, rhs = [], []
    for mask, sign, lim, M in ((x >= qp.ub - active_tol, 1.0, qp.ub, eye), (x <= qp.lb + active_tol, -1.0, qp.lb, eye)):
        if np.any(mask):
            rows.append(sign * M[mask])
            rhs.append(sign * lim[mask])
    if qp.C.shape[0]:
        Cx = qp.C @ x
        for mask, sign, lim in ((Cx >= qp.cu - active_tol, 1.0, qp.cu), (Cx <= qp.cl + active_tol, -1.0, qp.cl)):
            mask &= np.isfinite(lim)
            if np.any(mask):
                rows.append(sign * qp.C[mask])
                rhs.append(sign * lim[mask])
    G = np.vstack(rows) if rows else np.zeros((0, n))
    beta = np.concatenate(rhs) if rhs else np.zeros(0)
    active = np.ones(G.shape[0], dtype=bool)
    first = None
    while True:  # drop steps of a primal active-set method: at most one per active constraint
        Ga = G[active]
        xp, mu = _kkt(qp.H, qp.f, Ga, beta[active])
        if first is None:
            first = xp, mu
        if qp.max_violation(xp) > tol:
            break
        if mu.shape[0] == 0 or mu.min() >= -tol:
            return xp if _stationary(qp, xp, Ga, mu) else None
        active[np.flatnonzero(active)[np.argmin(mu)]] = False
    xp, mu = first  # dependent active rows (more than n at a vertex): multipliers >= 0 by nonnegative least squares
    if G.shape[0] == 0 or qp.max_violation(xp) > tol:
        return None
    from scipy.optimize import nnls

    mu = nnls(G.T, -(qp.H @ xp + qp.f))[0]
    if float(np.max(mu * np.abs(beta - G @ xp))) > 1e-13:  # complementarity: a row with a multiplier sits on its limit
        return None
    return xp if _stationary(qp, xp, G, mu) else None


def _kkt(H: np.ndarray, f: np.ndarray, G: np.ndarray, beta: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """(x, mu) of [H G^T; G 0] [x; mu] = [-f; beta] (least squares: G may have dependent rows)."""
    n, m = H.shape[0], G.shape[0]
    K = np.zeros((n + m, n + m))
    K[:n, :n] = H
    K[:n, n:] = G.T
    K[n:, :n] = G
    sol = np.linalg.lstsq(K, np.concatenate([-f, beta]), rcond=None)[0]
    return sol[:n], sol[n:]


def _stationary(qp: QPData, x: np.ndarray, G: np.ndarray, mu: np.ndarray, tol: float = 1e-12) -> bool:
    """H x + f + G^T mu = 0 to ``tol``: tight, because an error e certifies a point up to e / lambda^2 away along
    the damping's flat directions (curvature lambda^2 = 1e-6)."""
    return bool(np.abs(qp.H @ x + qp.f + G.T @ mu).max(initial=0.0) <= tol)
