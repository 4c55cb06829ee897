"""Orientation DMP on unit quaternions (Ude et al. 2014 style) and the 6D pose DMP sharing one phase.

Quaternions are (x, y, z, w). The orientation error is the rotation vector ``e = 2 log(g * conj(q))`` (world
axes, rad), the velocity the angular velocity ``omega`` (rad/s, world axes). The transformation system mirrors
the position one, in the robust form (SPEC 2.2)::

    ydd = tau (alpha_y (beta_y e - omega / tau) + F),   F = K (x f(x) - x e0),   e0 = 2 log(g * conj(q0))
    omega <- omega + ydd tau dt c,                      q <- exp(omega dt c / 2) * q

with ``K = alpha_y beta_y``, ``f = sum(psi w) / sum(psi)`` per rotation axis. ``integrator="euler"``: Euler on
the angular velocity and the exact exponential map on the quaternion (unit norm kept); ``"exact"``: the
continuous system ``q' = c omega * q / 2``, ``omega' = c tau ydd`` with the closed-form phase, integrated by
DOP853 (rtol 1e-10) and sampled at the output times (renormalised), independent of dt.

The quaternion algebra below (:func:`quat_multiply`, :func:`quat_conjugate`, :func:`quat_log`, :func:`quat_exp`) is
written out because it *is* the equation of SPEC 2.2's orientation DMP (Ude et al.'s log/exp maps, vectorised over
(..., 4) arrays as the transformation system steps them); it serves the DMP only. Elsewhere one toolkit per job:
pinocchio for single poses and quaternions (the loop's ``pin.Quaternion``, ``pin.log3``), scipy's ``Rotation`` for
batches (the recorder, wbqp.record.poses), Rz(yaw) in wbqp.robots.frames.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from typing import NamedTuple

import numpy as np
from scipy.integrate import solve_ivp

from wbqp.dmp import core
from wbqp.dmp.discrete import EXACT_ATOL, EXACT_RTOL, DiscreteDMP, Rollout, demo_progress
from wbqp.errors import InputError


def quat_multiply(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Hamilton product ``a * b`` of (..., 4) quaternions (x, y, z, w) (SPEC 2.2: ``g * conj(q)``, ``exp(.) * q``)."""
    a, b = np.asarray(a, dtype=float), np.asarray(b, dtype=float)
    ax, ay, az, aw = a[..., 0], a[..., 1], a[..., 2], a[..., 3]
    bx, by, bz, bw = b[..., 0], b[..., 1], b[..., 2], b[..., 3]
    out = np.empty(np.broadcast_shapes(a.shape, b.shape))
    out[..., 0] = aw * bx + ax * bw + ay * bz - az * by
    out[..., 1] = aw * by - ax * bz + ay * bw + az * bx
    out[..., 2] = aw * bz + ax * by - ay * bx + az * bw
    out[..., 3] = aw * bw - ax * bx - ay * by - az * bz
    return out


def quat_conjugate(q: np.ndarray) -> np.ndarray:
    """Conjugate (inverse of a unit quaternion)."""
    return q * _CONJ


_CONJ = np.array([-1.0, -1.0, -1.0, 1.0])
_ZERO3 = np.zeros(3)


def quat_log(q: np.ndarray) -> np.ndarray:
    """Rotation vector ``2 log(q)`` (rad) of (..., 4) unit quaternions, shortest rotation (angle <= pi): the
    orientation error map of SPEC 2.2."""
    q = np.asarray(q, dtype=float)
    sign = np.where(q[..., 3] < 0, -1.0, 1.0)
    v, w = q[..., :3] * sign[..., None], q[..., 3] * sign
    s = np.sqrt(np.einsum("...i,...i->...", v, v))
    small = s < 1e-12
    factor = np.where(small, 2.0 / np.maximum(w, 1e-300), 2.0 * np.arctan2(s, w) / np.where(small, 1.0, s))
    return v * factor[..., None]


def quat_exp(r: np.ndarray) -> np.ndarray:
    """Unit quaternion ``exp(r / 2)`` of (..., 3) rotation vectors (rad): the integration map of SPEC 2.2."""
    r = np.asarray(r, dtype=float)
    angle = np.sqrt(np.einsum("...i,...i->...", r, r))
    small = angle < 1e-12
    scale = np.where(small, 0.5, np.sin(0.5 * angle) / np.where(small, 1.0, angle))
    out = np.empty(r.shape[:-1] + (4,))
    out[..., :3] = r * scale[..., None]
    out[..., 3] = np.cos(0.5 * angle)
    return out


def as_quaternions(q: np.ndarray | Sequence, n: int | None = None, what: str = "orientations") -> np.ndarray:
    """(n, 4) unit quaternions, sign-continuous (consecutive dot products >= 0); InputError otherwise."""
    arr = np.array(q, dtype=float, ndmin=2)
    if arr.shape[-1] != 4 or (n is not None and arr.shape[0] != n):
        raise InputError(f"{what} must be {'n' if n is None else n} x 4 quaternions (x, y, z, w), got {arr.shape}")
    if not np.all(np.isfinite(arr)):
        raise InputError(f"{what} contain NaN or infinite values")
    norm = np.linalg.norm(arr, axis=1)
    if np.any(norm < 1e-9):
        raise InputError(f"{what} contain a zero quaternion")
    arr = arr / norm[:, None]
    flips = np.cumprod(np.where(np.sum(arr[1:] * arr[:-1], axis=1) < 0, -1.0, 1.0))
    arr[1:] *= flips[:, None]
    return arr


def resample_quaternions(q: np.ndarray, progress: np.ndarray, n_steps: int, dt: float) -> np.ndarray:
    """Slerp of the demo quaternions (at ``progress`` in [0, 1]) at ``t_k = k dt``, k < n_steps."""
    t = np.arange(n_steps) * dt
    idx = np.clip(np.searchsorted(progress, t, side="left"), 1, progress.size - 1)
    lo, hi = idx - 1, idx
    frac = (t - progress[lo]) / (progress[hi] - progress[lo])
    rel = quat_log(quat_multiply(q[hi], quat_conjugate(q[lo])))
    return quat_multiply(quat_exp(rel * frac[:, None]), q[lo])


class QuaternionRollout(NamedTuple):
    """Orientation trajectory: ``t`` (N,) s, ``q`` (N, 4) xyzw, ``omega`` (N, 3) rad/s, ``omega_dot`` (N, 3)."""

    t: np.ndarray
    q: np.ndarray
    omega: np.ndarray
    omega_dot: np.ndarray


class PoseRollout(NamedTuple):
    """Pose trajectory: positions (as :class:`Rollout`) and orientations (as :class:`QuaternionRollout`)."""

    t: np.ndarray
    y: np.ndarray
    yd: np.ndarray
    ydd: np.ndarray
    q: np.ndarray
    omega: np.ndarray
    omega_dot: np.ndarray


class QuaternionDMP:
    """Orientation primitive on unit quaternions (robust form; Euler + exponential map or exact integration)."""

    def __init__(self, n_bfs: int = 50, dt: float = 0.01, alpha_y: float = 25.0, beta_y: float | None = None,
                 alpha_x: float | None = None, goal_alpha: float = 12.5, integrator: str = "euler"):
        shape = DiscreteDMP(n_bfs=n_bfs, dt=dt, formulation="robust", integrator=integrator, alpha_y=alpha_y,
                            beta_y=beta_y, alpha_x=alpha_x, goal_alpha=goal_alpha)
        self.integrator = shape.integrator
        self.n_bfs, self.dt, self.alpha_y, self.beta_y = shape.n_bfs, shape.dt, shape.alpha_y, shape.beta_y
        self.alpha_x, self.goal_alpha = shape.alpha_x, shape.goal_alpha
        self.centres, self.widths = shape.centres, shape.widths
        self.weights: np.ndarray | None = None
        self.q0: np.ndarray | None = None
        self.goal: np.ndarray | None = None

    @property
    def stiffness(self) -> float:
        return self.alpha_y * self.beta_y

    def set_parameters(self, weights: np.ndarray, q0: np.ndarray, goal: np.ndarray) -> QuaternionDMP:
        """Set learned parameters: ``weights`` (3, n_bfs), ``q0`` and ``goal`` unit quaternions."""
        w = np.array(weights, dtype=float, ndmin=2)
        if w.shape != (3, self.n_bfs) or not np.all(np.isfinite(w)):
            raise InputError(f"orientation weights must be finite, 3 x {self.n_bfs}, got {w.shape}")
        self.weights = w
        self.q0 = as_quaternions(q0, 1, "q0")[0]
        self.goal = as_quaternions(goal, 1, "goal")[0]
        self.reset()
        return self

    def fit(self, orientations: np.ndarray | Sequence, dt: float | None = None,
            timestamps: np.ndarray | Sequence | None = None) -> QuaternionDMP:
        """Learn from one demo of n unit quaternions (x, y, z, w), sampled every ``dt`` s or at ``timestamps``.

        ``omega_k = 2 log(q_k conj(q_{k-1})) / dt`` (leading 0), ``omega_dot`` likewise, ``f_target = omega_dot -
        alpha_y (beta_y e_k - omega_k)`` with ``e_k = 2 log(g conj(q_k))``; LWR target ``f_target / K + x e0``.
        """
        q_demo = as_quaternions(orientations)
        if q_demo.shape[0] < 3:
            raise InputError(f"a demo needs at least 3 samples, got {q_demo.shape[0]}")
        progress = demo_progress(q_demo.shape[0], dt, None if timestamps is None else np.asarray(timestamps))
        n = core.timesteps(1.0, self.dt, 1.0)
        q = resample_quaternions(q_demo, progress, n, self.dt)
        q0, goal = q_demo[0], q_demo[-1]
        omega = np.zeros((n, 3))
        omega[1:] = quat_log(quat_multiply(q[1:], quat_conjugate(q[:-1]))) / self.dt
        omega_dot = core.forward_difference(omega, self.dt)
        err = quat_log(quat_multiply(goal[None, :], quat_conjugate(q)))
        f_target = omega_dot - self.alpha_y * (self.beta_y * err - omega)
        x_track = core.canonical_phase(n, self.alpha_x, 1.0, self.dt, record_before=True)
        e0 = quat_log(quat_multiply(goal, quat_conjugate(q0)))
        target = f_target / self.stiffness + x_track[:, None] * e0
        self.weights = core.fit_weights(x_track, target, self.centres, self.widths)
        self.q0, self.goal = q0.copy(), goal.copy()
        self.reset()
        return self

    def _require_fit(self) -> None:
        if self.weights is None:
            raise InputError("the orientation DMP has not been fitted")

    def forcing(self, x: np.ndarray, q0: np.ndarray, goal: np.ndarray) -> np.ndarray:
        """``F = K (x f(x) - x e0)`` (T, 3) at phase values ``x``."""
        phi, _ = core.normalised_forcing(np.asarray(x, dtype=float).ravel(), self.weights, self.centres,
                                         self.widths)
        e0 = quat_log(quat_multiply(goal, quat_conjugate(q0)))
        xs = np.asarray(x, dtype=float).ravel()[:, None]
        return self.stiffness * (xs * phi - xs * e0)

    def _transform(self, q: np.ndarray, omega: np.ndarray, goal: np.ndarray, forcing: np.ndarray, tau: float,
                   dt: float, c: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        err = quat_log(quat_multiply(goal, quat_conjugate(q)))
        ydd = (self.alpha_y * (self.beta_y * err - omega / tau) + forcing) * tau
        omega = omega + ydd * tau * dt * c
        q = quat_multiply(quat_exp(omega * dt * c), q)
        return q / np.linalg.norm(q), omega, ydd * tau * c

    def _rhs(self, q0: np.ndarray, goal: np.ndarray, tau: float, c: float, x0: float):
        """Right-hand side of the continuous orientation system over ``z = (q, omega)``, phase
        ``x(s) = x0 exp(-alpha_x tau c s)``."""
        e0 = quat_log(quat_multiply(goal, quat_conjugate(q0)))

        def rhs(s: float, z: np.ndarray) -> np.ndarray:
            q, omega = z[:4] / np.linalg.norm(z[:4]), z[4:]
            x = x0 * math.exp(-self.alpha_x * tau * c * s)
            f = core.forcing_at(x, self.weights, self.centres, self.widths, _ZERO3, e0, "robust", self.stiffness)
            err = quat_log(quat_multiply(goal, quat_conjugate(q)))
            ydd = (self.alpha_y * (self.beta_y * err - omega / tau) + f) * tau
            spin = np.concatenate((omega, [0.0]))
            return np.concatenate((0.5 * c * quat_multiply(spin, q), c * tau * ydd))

        return rhs

    def _integrate(self, rhs, z0: np.ndarray, t: np.ndarray, tau: float) -> np.ndarray:
        max_step = core.phase_time_width(self.centres, self.widths, self.alpha_x, tau)
        sol = solve_ivp(rhs, (0.0, float(t[-1])), z0, method="DOP853", t_eval=t, rtol=EXACT_RTOL,
                        atol=EXACT_ATOL, max_step=max_step)
        if not sol.success:
            raise InputError(f"exact integration failed: {sol.message}")
        return sol.y.T

    def rollout_exact(self, t: np.ndarray, q0: np.ndarray | Sequence | None = None,
                      goal: np.ndarray | Sequence | None = None, tau: float = 1.0) -> QuaternionRollout:
        """Exact rollout sampled at times ``t`` (s, increasing, > 0), phase ``x = exp(-alpha_x tau t)``."""
        self._require_fit()
        tau = core.check_positive("tau", tau)
        q0 = self.q0 if q0 is None else as_quaternions(q0, 1, "q0")[0]
        goal = self.goal if goal is None else as_quaternions(goal, 1, "goal")[0]
        rhs = self._rhs(q0, goal, tau, 1.0, 1.0)
        z = self._integrate(rhs, np.concatenate((q0, np.zeros(3))), np.asarray(t, dtype=float), tau)
        q = z[:, :4] / np.linalg.norm(z[:, :4], axis=1)[:, None]
        omega_dot = np.array([rhs(s, zk)[4:] for s, zk in zip(t, z, strict=True)])
        return QuaternionRollout(np.asarray(t, dtype=float), q, z[:, 4:].copy(), omega_dot)

    def rollout_on_phase(self, x: np.ndarray, q0: np.ndarray | Sequence | None = None,
                         goal: np.ndarray | Sequence | None = None, tau: float = 1.0,
                         dt: float | None = None) -> QuaternionRollout:
        """Roll out on given phase values ``x`` (one per step, after the step): the shared-phase path."""
        self._require_fit()
        tau = core.check_positive("tau", tau)
        dt = self.dt if dt is None else core.check_positive("dt", dt)
        q0 = self.q0 if q0 is None else as_quaternions(q0, 1, "q0")[0]
        goal = self.goal if goal is None else as_quaternions(goal, 1, "goal")[0]
        forcing = self.forcing(x, q0, goal)
        n = forcing.shape[0]
        qs, ws, wds = np.empty((n, 4)), np.empty((n, 3)), np.empty((n, 3))
        q, omega = q0.copy(), np.zeros(3)
        for k in range(n):
            q, omega, wd = self._transform(q, omega, goal, forcing[k], tau, dt, 1.0)
            qs[k], ws[k], wds[k] = q, omega, wd
        return QuaternionRollout((np.arange(n) + 1) * dt, qs, ws, wds)

    def rollout(self, q0: np.ndarray | Sequence | None = None, goal: np.ndarray | Sequence | None = None,
                tau: float = 1.0, dt: float | None = None, duration: float = 1.0) -> QuaternionRollout:
        """Roll out from ``q0`` to ``goal`` (defaults: learned), ``int(int(duration/dt)/tau)`` steps."""
        dt = self.dt if dt is None else core.check_positive("dt", dt)
        n = core.timesteps(duration, dt, tau)
        if self.integrator == "exact":
            return self.rollout_exact((np.arange(n) + 1) * dt, q0, goal, tau)
        x = core.canonical_phase(n, self.alpha_x, tau, dt)
        return self.rollout_on_phase(x, q0, goal, tau, dt)

    def reset(self, q0: np.ndarray | Sequence | None = None, goal: np.ndarray | Sequence | None = None) -> None:
        """Start an online execution at ``q0`` towards ``goal`` (defaults: learned)."""
        if self.weights is None:
            return
        self.q_start = self.q0.copy() if q0 is None else as_quaternions(q0, 1, "q0")[0]
        self.g = self.goal.copy() if goal is None else as_quaternions(goal, 1, "goal")[0]
        self.goal_target = self.g.copy()
        self.q, self.omega, self.omega_dot = self.q_start.copy(), np.zeros(3), np.zeros(3)
        self.x = 1.0

    def step_on_phase(self, x: float, tau: float = 1.0, error: float = 0.0,
                      goal: np.ndarray | Sequence | None = None,
                      dt: float | None = None) -> tuple[np.ndarray, np.ndarray]:
        """One online step at the (already advanced) shared phase ``x``; returns ``(q, omega)``."""
        self._require_fit()
        dt = self.dt if dt is None else dt
        c = 1.0 / (1.0 + error)
        if goal is not None:
            self.goal_target = as_quaternions(goal, 1, "goal")[0]
        if self.goal_alpha > 0:
            gain = 1.0 - math.exp(-self.goal_alpha * tau * c * dt)
            rel = quat_log(quat_multiply(self.goal_target, quat_conjugate(self.g)))
            self.g = quat_multiply(quat_exp(rel * gain), self.g)
        else:
            self.g = self.goal_target.copy()
        if self.integrator == "exact":
            rhs = self._rhs(self.q_start, self.g, tau, c, self.x)
            z = self._integrate(rhs, np.concatenate((self.q, self.omega)), np.array([dt]), tau * c)[-1]
            self.q, self.omega = z[:4] / np.linalg.norm(z[:4]), z[4:].copy()
            self.omega_dot = rhs(dt, z)[4:]
            self.x = x
            return self.q.copy(), self.omega.copy()
        self.x = x
        e0 = quat_log(quat_multiply(self.g, quat_conjugate(self.q_start)))
        f = core.forcing_at(x, self.weights, self.centres, self.widths, _ZERO3, e0, "robust", self.stiffness)
        self.q, self.omega, self.omega_dot = self._transform(self.q, self.omega, self.g, f, tau, dt, c)
        return self.q.copy(), self.omega.copy()

    def step(self, tau: float = 1.0, error: float = 0.0, goal: np.ndarray | Sequence | None = None,
             dt: float | None = None) -> tuple[np.ndarray, np.ndarray]:
        """Advance its own phase by one step, then the orientation; returns ``(q, omega)``."""
        dt = self.dt if dt is None else core.check_positive("dt", dt)
        c = 1.0 / (1.0 + error)
        if self.integrator == "exact":
            x = self.x * math.exp(-self.alpha_x * tau * c * dt)
        else:
            x = self.x + (-self.alpha_x * self.x * c) * tau * dt
        return self.step_on_phase(x, tau, error, goal, dt)


class PoseDMP:
    """6D pose primitive: a position :class:`DiscreteDMP` and a :class:`QuaternionDMP` on ONE shared phase.

    ``formulation`` applies to the position part (the orientation part is the robust quaternion form),
    ``integrator`` to both; both run on the position part's phase values (Euler phase, or the exact phase
    ``x(t) = exp(-alpha_x tau t)`` with the exact integrator).
    """

    def __init__(self, n_bfs: int = 50, dt: float = 0.01, formulation: str = "classic", integrator: str = "euler",
                 alpha_y: float = 25.0, beta_y: float | None = None, alpha_x: float | None = None,
                 goal_alpha: float = 12.5, dof_names: Sequence[str] | None = None, name: str = "",
                 labels: Sequence[str] = (), source: str = ""):
        self.position = DiscreteDMP(n_bfs, dt, formulation, integrator, alpha_y, beta_y, alpha_x, goal_alpha,
                                    dof_names, name, labels, source)
        self.orientation = QuaternionDMP(n_bfs, dt, alpha_y, beta_y, self.position.alpha_x, goal_alpha, integrator)

    def __getattr__(self, item: str):
        if item in ("position", "orientation"):
            raise AttributeError(item)
        return getattr(self.position, item)

    def fit(self, positions: np.ndarray | Sequence, orientations: np.ndarray | Sequence, dt: float | None = None,
            timestamps: np.ndarray | Sequence | None = None) -> PoseDMP:
        """Learn positions (n, d) and orientations (n, 4) from one demo."""
        n = np.asarray(positions).shape[0]
        if np.asarray(orientations).shape[0] != n:
            raise InputError("positions and orientations must have the same number of samples")
        self.position.fit(positions, dt, timestamps)
        self.orientation.fit(orientations, dt, timestamps)
        return self

    @classmethod
    def from_demo(cls, demo, **kwargs) -> PoseDMP:
        """A pose DMP fitted to a :class:`~wbqp.dmp.demo.Demo` with orientations."""
        if demo.orientations is None:
            raise InputError("the demo has no orientations")
        kwargs.setdefault("dof_names", demo.dof_names)
        kwargs.setdefault("source", str(demo.source) if getattr(demo, "source", None) else "")
        if demo.dt is not None:
            return cls(**kwargs).fit(demo.positions, demo.orientations, dt=demo.dt)
        return cls(**kwargs).fit(demo.positions, demo.orientations, timestamps=demo.timestamps)

    def rollout(self, y0: np.ndarray | Sequence | None = None, goal: np.ndarray | Sequence | None = None,
                q0: np.ndarray | Sequence | None = None, q_goal: np.ndarray | Sequence | None = None,
                tau: float = 1.0, dt: float | None = None, duration: float = 1.0,
                couplings: Sequence = ()) -> PoseRollout:
        """Roll out position and orientation with the same phase, steps and times (``couplings`` act on the
        positions)."""
        dt = self.position.dt if dt is None else core.check_positive("dt", dt)
        pos: Rollout = self.position.rollout(y0, goal, tau, dt, duration, couplings=couplings)
        if self.position.integrator == "exact":
            ori = self.orientation.rollout_exact(pos.t, q0, q_goal, tau)
        else:
            x = core.canonical_phase(pos.t.size, self.position.alpha_x, tau, dt)
            ori = self.orientation.rollout_on_phase(x, q0, q_goal, tau, dt)
        return PoseRollout(pos.t, pos.y, pos.yd, pos.ydd, ori.q, ori.omega, ori.omega_dot)

    def reset(self, y0: np.ndarray | Sequence | None = None, goal: np.ndarray | Sequence | None = None,
              q0: np.ndarray | Sequence | None = None, q_goal: np.ndarray | Sequence | None = None) -> None:
        """Start an online execution of both parts."""
        self.position.reset(y0, goal)
        self.orientation.reset(q0, q_goal)

    def step(self, tau: float = 1.0, error: float = 0.0, goal: np.ndarray | Sequence | None = None,
             q_goal: np.ndarray | Sequence | None = None, dt: float | None = None,
             couplings: Sequence = ()) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """One tick of both parts on the shared phase; returns ``(y, yd, q, omega)``."""
        y, yd, _ = self.position.step(tau, error, goal, dt, couplings)
        q, omega = self.orientation.step_on_phase(self.position.x, tau, error, q_goal, dt)
        return y, yd, q, omega
