"""Start configurations: place the tool at a position by damped least squares on the arm (base held still).

Iteration (position only, the arm joints; base pose given)::

    e   = p_target - p_tool(q)                                   [m]
    dq  = J^T (J J^T + lambda^2 I)^-1 e + (I - J^+ J) k_null (q_seed - q)     (J: 3 x n_arm position Jacobian)
    q  <- clip(q + dq, q_min + margin, q_max - margin)

The null-space term keeps the arm near ``q_seed`` (a named pose such as the youBot's candle), so the result is the
non-singular solution closest to the seed. Used by the experiments (wbqp.experiment.spec) to build their start
configurations.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from wbqp.errors import InputError


@dataclass(frozen=True)
class IKResult:
    """``q`` (nq,) the configuration; ``error`` |p_target - p_tool| [m]; ``s_min`` the smallest singular value of the
    arm's position Jacobian at ``q``; ``iterations``."""

    q: np.ndarray
    error: float
    s_min: float
    iterations: int


def tool_position_ik(robot, target: np.ndarray, q_seed: np.ndarray, frame: str | None = None,
                     lam: float = 0.01, k_null: float = 0.05, margin: float = 0.02, tol: float = 1e-6,
                     max_iter: int = 500, max_step: float = 0.2) -> IKResult:
    """Arm joints that put ``frame`` (default: the tool frame) at ``target`` (3,) [m, world], base as in ``q_seed``.

    ``lam`` damping [m], ``k_null`` null-space pull towards the seed (per iteration), ``margin`` kept from the joint
    limits [rad or m], ``max_step`` cap on |dq| per iteration. Raises :class:`InputError` when the target is not
    reached within 1 mm (unreachable or blocked by the limits).
    """
    frame = frame or robot.tool_frame
    target = np.asarray(target, dtype=float)
    seed = np.asarray(q_seed, dtype=float)
    lo = robot.q_lower[3:] + margin
    hi = robot.q_upper[3:] - margin
    q = seed.copy()
    q[3:] = np.clip(q[3:], lo, hi)
    err = np.inf
    it = 0
    for it in range(1, max_iter + 1):
        M = robot.frame_placement(q, frame)
        e = target - M.translation
        err = float(np.linalg.norm(e))
        if err < tol:
            break
        J = robot.frame_jacobian(q, frame)[:3, 3:]
        JJt = J @ J.T + lam * lam * np.eye(3)
        dq = J.T @ np.linalg.solve(JJt, e)
        N = np.eye(robot.n_arm) - np.linalg.pinv(J) @ J
        dq += N @ (k_null * (seed[3:] - q[3:]))
        n = np.linalg.norm(dq)
        if n > max_step:
            dq *= max_step / n
        q[3:] = np.clip(q[3:] + dq, lo, hi)
    if err > 1e-3:
        raise InputError(f"robot {robot.name}: cannot place {frame} at {target.tolist()} (best error {err:.4f} m)")
    s = robot.singular_values(q, frame)
    return IKResult(q, err, float(s[-1]), it)

