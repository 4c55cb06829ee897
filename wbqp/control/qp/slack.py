"""The QP resolver's slack fallback (fallback 2 of :mod:`wbqp.control.qp.resolver`, docs/qp.md): an infeasible
level 1 is solved with its relaxable rows (the obstacle dampers) relaxed by the smallest slack s >= 0 that makes
them feasible, each obstacle row's slack capped so that its distance stays >= 0 in one tick."""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from wbqp.control.qp.problem import QPData


@dataclass
class Relaxation:
    """What :func:`solve_with_slack` found.

    Attributes:
        x: the command over the variables (meaningless when ``how`` is None).
        s: the slack (k,) of the real rows.
        how: None when no feasible point was found, else the note for the status reason ("" when the relaxed level
            1 was solved).
    """

    x: np.ndarray
    s: np.ndarray
    how: str | None


def solve_with_slack(qp: QPData, k: int, soft: np.ndarray, ds: np.ndarray, scale: np.ndarray, dt: float,
                     eps: float, solve: Callable[[QPData], np.ndarray | None]) -> Relaxation:
    """Fallback 2 in two well-conditioned steps: the smallest relaxation s >= 0 of the relaxable rows (the
    obstacle dampers; velocity-limit rows stay hard, s = 0 there), each obstacle row's s capped so that its distance
    stays >= 0 in one tick,
    min 1/2 (||s||^2 + eps ||x||^2) s.t. bounds and C x - s <= cu,
    then level 1 itself with the rows relaxed to cu + s (+ 1e-9). A single QP with the penalty rho ||s||^2
    would mix curvatures 1e6 and lambda^2 = 1e-6 and make the active-set solvers cycle.

    ``k``: the real rows of ``qp``; per row, ``soft`` (relaxable) and its distance d = ``ds`` + h ``scale`` (NaN:
    a row without a distance); ``dt``: the tick [s]; ``solve``: x of a QP, or None when no backend solves it."""
    n = qp.n
    H = np.zeros((n + k, n + k))
    H[:n, :n] = eps * np.eye(n)
    H[n:, n:] = np.eye(k)
    lb = np.concatenate([qp.lb, np.zeros(k)])
    cap = np.where(soft, np.inf, 0.0)
    dist = soft & np.isfinite(ds)
    d = ds[dist] + qp.cu[:k][dist] * scale[dist]
    cap[dist] = np.maximum(np.maximum(d, 0.0) / dt - qp.cu[:k][dist], 0.0)
    C = np.hstack([qp.C[:k], -np.eye(k)])
    y = None
    for ub_s, note in ((cap, ""), (np.where(soft, np.inf, 0.0), ", rows contradictory: past d = 0")):
        phase1 = QPData(H, np.zeros(n + k), lb, np.concatenate([qp.ub, ub_s]), C, np.full(k, -np.inf),
                        qp.cu[:k].copy())
        y = solve(phase1)
        if y is not None:
            break
        if not np.any(dist):
            break
    if y is None:  # no solver found the first QP's point: x = 0 in the bounds, when the hard rows allow it
        x = np.minimum(np.maximum(np.zeros(n), qp.lb), qp.ub)
        viol = qp.C[:k] @ x - qp.cu[:k]
        if np.any(viol[~soft] > 1e-9) or not np.all(qp.lb <= qp.ub):
            return Relaxation(np.zeros(n), np.zeros(k), None)
        return Relaxation(x, np.maximum(viol, 0.0), ", first QP unsolved: x = 0 in the bounds")
    s = np.maximum(y[n:], 0.0)
    relaxed = QPData(qp.H, qp.f, qp.lb, qp.ub, qp.C, qp.cl, qp.cu.copy())
    relaxed.cu[:k] += s + 1e-9
    x = solve(relaxed)
    if x is not None:
        return Relaxation(x, s, note)
    return Relaxation(np.minimum(np.maximum(y[:n], qp.lb), qp.ub), s, note + ", relaxed QP unsolved: the first QP's point")
