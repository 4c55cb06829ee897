"""Path metrics (SPEC 2.2, thesis eq. 3.14)."""

from __future__ import annotations

from typing import NamedTuple

import numpy as np
from scipy.spatial import cKDTree

from wbqp.errors import InputError


class PathErrors(NamedTuple):
    """``forward = E(P, Q)``, ``reverse = E(Q, P)``, ``hausdorff = max(max_p d(p, Q), max_q d(q, P))`` (m)."""

    forward: float
    reverse: float
    hausdorff: float


def _points(a: np.ndarray, name: str) -> np.ndarray:
    p = np.asarray(a, dtype=float)
    p = p[:, None] if p.ndim == 1 else p
    if p.ndim != 2 or p.shape[0] < 1:
        raise InputError(f"{name} must be an n x d array of points, got shape {p.shape}")
    if not np.all(np.isfinite(p)):
        raise InputError(f"{name} contains NaN or infinite values")
    return p


def path_errors(P: np.ndarray, Q: np.ndarray) -> PathErrors:
    """Path error between a generated path ``P`` (n x d) and a reference path ``Q`` (m x d).

    ``E(P, Q) = 1/n sum_{p in P} min_{q in Q} |p - q|`` (mean distance of P's points to the nearest point of Q),
    in both directions, and the Hausdorff distance. Nearest points by KD-tree (scipy ``cKDTree``).
    """
    p, q = _points(P, "P"), _points(Q, "Q")
    if p.shape[1] != q.shape[1]:
        raise InputError(f"P and Q must have the same dimension, got {p.shape[1]} and {q.shape[1]}")
    d_pq, _ = cKDTree(q).query(p)
    d_qp, _ = cKDTree(p).query(q)
    return PathErrors(float(d_pq.mean()), float(d_qp.mean()), float(max(d_pq.max(), d_qp.max())))
