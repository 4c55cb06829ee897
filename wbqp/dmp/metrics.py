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


#: a rollout that goes farther from its start than this many times the demo's scale "leaves the demo's scale"
ROLL_SCALE_FACTOR = 3.0
#: a rollout (over the demo's duration or longer) "ends far from the goal" when its end error exceeds twice the
#: primitive's own end error on its demo (a DMP is not at its goal when the phase ends) plus this share of the scale
#: and at least :data:`ROLL_END_MIN` [m]
ROLL_END_SHARE = 0.05
ROLL_END_MIN = 0.005


def rollout_warnings(dmp, y: np.ndarray, y0: np.ndarray, goal: np.ndarray, duration: float) -> list[str]:
    """What is wrong with the rollout ``y`` (N x d, m) of the discrete primitive ``dmp`` from ``y0`` to ``goal``.

    It leaves the demo's scale: it goes farther from its start than :data:`ROLL_SCALE_FACTOR` times the larger of
    the demo's own largest distance from its start (the primitive rolled out to its demo's goal) and |goal - y0|;
    or it ends far from the goal (:data:`ROLL_END_SHARE`, :data:`ROLL_END_MIN`; only when ``duration`` >= 1, the
    demo's). For the classic formulation the dofs whose goal separation changes sign or by more than 10x against the
    demo's are named (it scales each dof's shape by (g - y0) / (g_demo - y0_demo), SPEC 2.1). Empty when nothing is
    wrong; else one message that names ``--formulation robust``.
    """
    y, y0, goal = np.asarray(y, float), np.asarray(y0, float), np.asarray(goal, float)
    demo = dmp.rollout().y
    scale = max(float(np.linalg.norm(demo - dmp.y0, axis=1).max()), float(np.linalg.norm(goal - y0)))
    reach = float(np.linalg.norm(y - y0, axis=1).max())
    end = float(np.linalg.norm(y[-1] - goal))
    own_end = float(np.linalg.norm(demo[-1] - dmp.goal))
    problems = []
    if reach > ROLL_SCALE_FACTOR * scale:
        problems.append(f"the rollout goes {reach:.3g} m from its start, {reach / scale:.0f}x the demo's scale "
                        f"{scale:.3g} m")
    if duration >= 1.0 and end > 2.0 * own_end + max(ROLL_END_SHARE * scale, ROLL_END_MIN):
        problems.append(f"it ends {1e3 * end:.0f} mm from the goal")
    if not problems:
        return []
    text = "; ".join(problems)
    if dmp.formulation == "classic":
        names = dmp.dof_names or [f"dof{i}" for i in range(dmp.n_dofs)]
        sep, sep_demo = goal - y0, dmp.goal - dmp.y0
        ratio = sep / sep_demo
        odd = [f"{names[i]}: g - y0 = {sep[i]:.3g} m vs {sep_demo[i]:.3g} m in the demo" for i in range(dmp.n_dofs)
               if ratio[i] < 0 or not 0.1 <= abs(ratio[i]) <= 10.0]
        if odd:
            text += (" (the classic DMP scales each dof's shape by (g - y0) / (g_demo - y0_demo); "
                     + ", ".join(odd) + ")")
    return [text + "; learn it with --formulation robust (wbqp dmp learn) to keep the demo's shape"]
