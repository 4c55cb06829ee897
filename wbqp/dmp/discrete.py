"""Discrete DMP: the thesis's classic form (SPEC 2.1) and the robust form (SPEC 2.2), Euler or exact integration.

The class is a thin wrapper over :mod:`wbqp.dmp.core`: it holds the parameters, the learned weights and, for
online use, the state of one execution (phase, position, velocity, current goal).
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from typing import NamedTuple

import numpy as np
from scipy.integrate import solve_ivp

from wbqp.dmp import core
from wbqp.dmp.coupling import CouplingTerm, total_coupling
from wbqp.errors import InputError
from wbqp.ranges import MAX_BFS

FORMULATIONS = ("classic", "robust")
INTEGRATORS = ("euler", "exact")
#: Default phase gain of the robust form: the phase decays to 1 % at the end of the run time.
ROBUST_ALPHA_X = math.log(100.0)
#: Relative and absolute tolerances of the exact integrator (scipy DOP853).
EXACT_RTOL, EXACT_ATOL = 1e-10, 1e-12


class Rollout(NamedTuple):
    """A rolled-out trajectory: one row per integration step, after the step.

    ``t`` (N,) s; ``y`` (N, d) positions; ``yd`` (N, d) velocities (units/s); ``ydd`` (N, d) accelerations
    ``dyd/dt`` (units/s^2; pydmps returns ``ddy = ydd / tau``).
    """

    t: np.ndarray
    y: np.ndarray
    yd: np.ndarray
    ydd: np.ndarray


def demo_progress(n: int, dt: float | None, timestamps: np.ndarray | None) -> np.ndarray:
    """Map ``n`` demo samples linearly onto the run time [0, 1] (SPEC 2.1): evenly when sampled at a constant
    ``dt`` (or when neither is given), else by their ``timestamps`` (strictly increasing)."""
    if timestamps is None:
        if dt is not None:
            core.check_positive("dt", dt)
        return np.linspace(0.0, 1.0, n)
    ts = np.asarray(timestamps, dtype=float).ravel()
    if ts.size != n:
        raise InputError(f"timestamps has {ts.size} entries for {n} samples")
    if not np.all(np.isfinite(ts)):
        raise InputError("timestamps contain NaN or infinite values")
    if np.any(np.diff(ts) <= 0):
        raise InputError("timestamps must be strictly increasing")
    return (ts - ts[0]) / (ts[-1] - ts[0])


def as_demo_array(positions: np.ndarray | Sequence, min_samples: int = 3) -> np.ndarray:
    """Demo positions as an (n, d) finite float array with n >= ``min_samples``."""
    y = np.asarray(positions, dtype=float)
    if y.ndim == 1:
        y = y[:, None]
    if y.ndim != 2 or y.shape[1] < 1:
        raise InputError(f"demo positions must be n x d, got shape {y.shape}")
    if y.shape[0] < min_samples:
        raise InputError(f"a demo needs at least {min_samples} samples, got {y.shape[0]}")
    if not np.all(np.isfinite(y)):
        raise InputError("demo positions contain NaN or infinite values")
    return y


class DiscreteDMP:
    """A discrete DMP over ``d`` degrees of freedom sharing one canonical system (SPEC 2.1 / 2.2).

    Parameters: ``n_bfs`` basis functions per dof; ``dt`` integration step (s) of learning and of rollouts by
    default; ``formulation`` ``"classic"`` (thesis, pydmps 0.2) or ``"robust"`` (Pastor/Hoffmann 2009);
    ``integrator`` ``"euler"`` (SPEC 2.1) or ``"exact"`` (continuous-time solution, independent of dt);
    ``alpha_y`` (25), ``beta_y`` (alpha_y / 4), ``alpha_x`` (1 classic, ln 100 robust); ``goal_alpha`` (1/s,
    0 = goal changes in :meth:`step` act at once, > 0 = first-order goal filter); metadata ``dof_names``,
    ``name``, ``labels``, ``source``.
    """

    def __init__(self, n_bfs: int = 50, dt: float = 0.01, formulation: str = "classic", integrator: str = "euler",
                 alpha_y: float = 25.0, beta_y: float | None = None, alpha_x: float | None = None,
                 goal_alpha: float = 12.5, dof_names: Sequence[str] | None = None, name: str = "",
                 labels: Sequence[str] = (), source: str = ""):
        if isinstance(n_bfs, bool) or int(n_bfs) != n_bfs or not 1 <= n_bfs <= MAX_BFS:
            raise InputError(f"n_bfs must be an integer from 1 to {MAX_BFS} (the limit), got {n_bfs!r}")
        if formulation not in FORMULATIONS:
            raise InputError(f"formulation must be one of {FORMULATIONS}, got {formulation!r}")
        if integrator not in INTEGRATORS:
            raise InputError(f"integrator must be one of {INTEGRATORS}, got {integrator!r}")
        self.n_bfs = int(n_bfs)
        self.dt = core.check_positive("dt", dt)
        self.formulation = formulation
        self.integrator = integrator
        self.alpha_y = core.check_positive("alpha_y", alpha_y)
        self.beta_y = self.alpha_y / 4.0 if beta_y is None else core.check_positive("beta_y", beta_y)
        default_ax = 1.0 if formulation == "classic" else ROBUST_ALPHA_X
        self.alpha_x = default_ax if alpha_x is None else core.check_positive("alpha_x", alpha_x)
        if not math.isfinite(goal_alpha) or goal_alpha < 0:
            raise InputError(f"goal_alpha must be >= 0, got {goal_alpha!r}")
        self.goal_alpha = float(goal_alpha)
        self.centres = core.basis_centres(self.n_bfs, self.alpha_x)
        self.widths = core.basis_widths(self.centres, self.alpha_x)
        self.dof_names = list(dof_names) if dof_names is not None else None
        self.name = name
        self.labels = list(labels)
        self.source = source
        self.weights: np.ndarray | None = None
        self.y0: np.ndarray | None = None
        self.goal: np.ndarray | None = None

    # -- parameters ---------------------------------------------------------------------------------------
    @property
    def n_dofs(self) -> int:
        """Number of degrees of freedom (after fitting)."""
        return 0 if self.weights is None else self.weights.shape[0]

    @property
    def stiffness(self) -> float:
        """``K = alpha_y beta_y`` (1/s^2 in phase time)."""
        return self.alpha_y * self.beta_y

    def max_stable_dt(self, tau: float = 1.0) -> float:
        """Largest Euler step (s) that does not diverge at speed factor ``tau``
        (:func:`~wbqp.dmp.core.euler_stability_limit`; the exact integrator has no limit)."""
        return core.euler_stability_limit(self.alpha_y, self.beta_y) / core.check_positive("tau", tau)

    def set_parameters(self, weights: np.ndarray, y0: np.ndarray, goal: np.ndarray) -> DiscreteDMP:
        """Set learned parameters directly: ``weights`` (d, n_bfs), ``y0`` and ``goal`` (d,). NaN is rejected."""
        w = np.array(weights, dtype=float, ndmin=2)
        y0 = np.array(y0, dtype=float).ravel()
        goal = np.array(goal, dtype=float).ravel()
        if w.shape != (y0.size, self.n_bfs) or goal.size != y0.size:
            raise InputError(f"weights must be d x {self.n_bfs} with y0, goal of length d; got {w.shape}, "
                             f"{y0.size}, {goal.size}")
        if not (np.all(np.isfinite(w)) and np.all(np.isfinite(y0)) and np.all(np.isfinite(goal))):
            raise InputError("weights, y0 and goal must be finite (no NaN)")
        if self.dof_names is not None and len(self.dof_names) != y0.size:
            raise InputError(f"{len(self.dof_names)} dof names for {y0.size} dofs")
        self.weights, self.y0, self.goal = w, y0, goal
        self.reset()
        return self

    def _require_fit(self) -> None:
        if self.weights is None:
            raise InputError("the DMP has not been fitted (call fit() or load a primitive)")

    def _vector(self, value: np.ndarray | Sequence | float | None, default: np.ndarray, what: str) -> np.ndarray:
        if value is None:
            return default.copy()
        v = np.array(value, dtype=float).ravel()
        if v.size == 1 and self.n_dofs > 1:
            v = np.full(self.n_dofs, v[0])
        if v.size != self.n_dofs:
            raise InputError(f"{what} must have {self.n_dofs} entries, got {v.size}")
        if not np.all(np.isfinite(v)):
            raise InputError(f"{what} contains NaN or infinite values")
        return v

    # -- learning (SPEC 2.1) ------------------------------------------------------------------------------
    def fit(self, positions: np.ndarray | Sequence, dt: float | None = None,
            timestamps: np.ndarray | Sequence | None = None) -> DiscreteDMP:
        """Learn from one demo: positions (n, d) or (n,), sampled every ``dt`` s or at ``timestamps``.

        The demo is mapped onto [0, 1] and interpolated linearly at ``t_k = k dt`` (k < int(1/dt));
        ``yd``, ``ydd`` by forward differences with a leading 0; ``f_target = ydd - alpha_y (beta_y (g - y) - yd)``;
        weights by :func:`~wbqp.dmp.core.fit_weights` on the canonical rollout recorded before each step.
        Classic: ``g += 1e-4`` where ``g == y0`` (the thesis's offset).
        """
        y_demo = as_demo_array(positions)
        if self.dof_names is not None and len(self.dof_names) != y_demo.shape[1]:
            raise InputError(f"{len(self.dof_names)} dof names for {y_demo.shape[1]} dofs")
        progress = demo_progress(y_demo.shape[0], dt, None if timestamps is None else np.asarray(timestamps))
        y0 = y_demo[0].copy()
        goal = y_demo[-1].copy()
        if self.formulation == "classic":
            goal[goal == y0] += 1e-4
        n = core.timesteps(1.0, self.dt, 1.0)
        y = core.resample_demo(y_demo, progress, n, self.dt)
        yd = core.forward_difference(y, self.dt)
        ydd = core.forward_difference(yd, self.dt)
        f_target = ydd - self.alpha_y * (self.beta_y * (goal - y) - yd)
        x_track = core.canonical_phase(n, self.alpha_x, 1.0, self.dt, record_before=True)
        if self.formulation == "classic":
            target = f_target / (goal - y0)
        else:
            target = f_target / self.stiffness + x_track[:, None] * (goal - y0)
        self.weights = core.fit_weights(x_track, target, self.centres, self.widths)
        self.y0, self.goal = y0, goal
        self.reset()
        return self

    @classmethod
    def from_demo(cls, demo, **kwargs) -> DiscreteDMP:
        """A DMP fitted to the positions of a :class:`~wbqp.dmp.demo.Demo` (its timestamps, dof names)."""
        kwargs.setdefault("dof_names", demo.dof_names)
        kwargs.setdefault("source", str(demo.source) if getattr(demo, "source", None) else "")
        if demo.dt is not None:
            return cls(**kwargs).fit(demo.positions, dt=demo.dt)
        return cls(**kwargs).fit(demo.positions, timestamps=demo.timestamps)

    def forcing_at(self, x: float, y0: np.ndarray, goal: np.ndarray) -> np.ndarray:
        """Forcing term ``F`` (d,) at one phase value (the per-tick path of :meth:`step`)."""
        return core.forcing_at(x, self.weights, self.centres, self.widths, y0, goal, self.formulation,
                               self.stiffness)

    def forcing(self, x: np.ndarray, y0: np.ndarray | None = None, goal: np.ndarray | None = None) -> np.ndarray:
        """Forcing term ``F`` (T, d) at phase values ``x`` (see :func:`~wbqp.dmp.core.forcing_term`)."""
        self._require_fit()
        y0 = self.y0 if y0 is None else y0
        goal = self.goal if goal is None else goal
        return core.forcing_term(x, self.weights, self.centres, self.widths, y0, goal, self.formulation,
                                 self.stiffness)

    # -- batch rollout ------------------------------------------------------------------------------------
    def rollout(self, y0: np.ndarray | Sequence | None = None, goal: np.ndarray | Sequence | None = None,
                tau: float = 1.0, dt: float | None = None, duration: float = 1.0,
                yd0: np.ndarray | Sequence | None = None,
                couplings: Sequence[CouplingTerm] = ()) -> Rollout:
        """Roll out from ``y0`` (default: learned) to ``goal`` (default: learned) with speed factor ``tau``.

        ``int(int(duration / dt) / tau)`` steps of ``dt`` (default: the learning dt); ``yd0`` initial velocity;
        ``couplings`` coupling terms added to the acceleration. Returns a :class:`Rollout`.
        """
        self._require_fit()
        tau = core.check_positive("tau", tau)
        dt = self.dt if dt is None else core.check_positive("dt", dt)
        y0 = self._vector(y0, self.y0, "y0")
        goal = self._vector(goal, self.goal, "goal")
        yd = self._vector(yd0, np.zeros(self.n_dofs), "yd0")
        n = core.timesteps(duration, dt, tau)
        t = (np.arange(n) + 1) * dt
        if self.integrator == "exact":
            return self._rollout_exact(y0, goal, yd, tau, t, couplings)
        x = core.canonical_phase(n, self.alpha_x, tau, dt)
        forcing = self.forcing(x, y0, goal)
        y = y0.copy()
        ys, yds, ydds = np.empty((n, self.n_dofs)), np.empty((n, self.n_dofs)), np.empty((n, self.n_dofs))
        for k in range(n):
            ext = total_coupling(couplings, k * dt, y, yd) if couplings else None
            _, _, ydd = core.euler_step(y, yd, goal, forcing[k], self.alpha_y, self.beta_y, tau, dt, 1.0, ext)
            ys[k], yds[k], ydds[k] = y, yd, ydd
        return Rollout(t, ys, yds, ydds * tau)

    def _rollout_exact(self, y0: np.ndarray, goal: np.ndarray, yd0: np.ndarray, tau: float, t: np.ndarray,
                       couplings: Sequence[CouplingTerm]) -> Rollout:
        d = self.n_dofs

        def rhs(s: float, z: np.ndarray) -> np.ndarray:
            x = math.exp(-self.alpha_x * tau * s)
            f = self.forcing_at(x, y0, goal)
            ext = total_coupling(couplings, s, z[:d], z[d:]) if couplings else None
            dy, dyd, _ = core.transformation_rhs(z[:d], z[d:], goal, f, self.alpha_y, self.beta_y, tau, 1.0, ext)
            return np.concatenate((dy, dyd))

        max_step = core.phase_time_width(self.centres, self.widths, self.alpha_x, tau)
        sol = solve_ivp(rhs, (0.0, float(t[-1])), np.concatenate((y0, yd0)), method="DOP853", t_eval=t,
                        rtol=EXACT_RTOL, atol=EXACT_ATOL, max_step=max_step)
        if not sol.success:
            raise InputError(f"exact integration failed: {sol.message}")
        z = sol.y.T
        ydd = np.array([rhs(s, zk)[d:] for s, zk in zip(t, z, strict=True)])
        return Rollout(t, z[:, :d].copy(), z[:, d:].copy(), ydd)

    # -- online stepping ----------------------------------------------------------------------------------
    def reset(self, y0: np.ndarray | Sequence | None = None, goal: np.ndarray | Sequence | None = None,
              yd0: np.ndarray | Sequence | None = None) -> None:
        """Start an online execution at ``y0`` (default: learned start) towards ``goal`` (default: learned)."""
        if self.weights is None:
            return
        self.y_start = self._vector(y0, self.y0, "y0")
        self.g = self._vector(goal, self.goal, "goal")
        self.goal_target = self.g.copy()
        self.y = self.y_start.copy()
        self.yd = self._vector(yd0, np.zeros(self.n_dofs), "yd0")
        self.ydd = np.zeros(self.n_dofs)
        self.x = 1.0
        self.t = 0.0

    def step(self, tau: float = 1.0, error: float = 0.0, goal: np.ndarray | Sequence | None = None,
             dt: float | None = None, couplings: Sequence[CouplingTerm] = ()) -> tuple[np.ndarray, ...]:
        """Advance the online execution by one tick of ``dt`` s (default: the learning dt).

        ``error >= 0``: tracking error; phase and system are slowed by ``c = 1 / (1 + error)``. ``goal``: a new
        goal (reached through the goal filter when ``goal_alpha > 0``). ``tau`` may change between ticks.
        Returns copies of ``(y, yd, ydd)`` after the step (``ydd = dyd/dt``).
        """
        self._require_fit()
        tau = core.check_positive("tau", tau)
        dt = self.dt if dt is None else core.check_positive("dt", dt)
        if not math.isfinite(error) or error < 0:
            raise InputError(f"error must be a finite number >= 0, got {error!r}")
        c = 1.0 / (1.0 + error)
        if goal is not None:
            self.goal_target = self._vector(goal, self.goal, "goal")
        if self.goal_alpha > 0:
            self.g = self.g + (self.goal_target - self.g) * (1.0 - math.exp(-self.goal_alpha * tau * c * dt))
        else:
            self.g = self.goal_target.copy()
        if self.integrator == "euler":
            self.x += (-self.alpha_x * self.x * c) * tau * dt
            f = self.forcing_at(self.x, self.y_start, self.g)
            ext = total_coupling(couplings, self.t, self.y, self.yd) if couplings else None
            _, _, ydd = core.euler_step(self.y, self.yd, self.g, f, self.alpha_y, self.beta_y, tau, dt, c, ext)
            self.ydd = ydd * tau * c
        else:
            self._step_exact(tau, c, dt, couplings)
        self.t += dt
        return self.y.copy(), self.yd.copy(), self.ydd.copy()

    def _step_exact(self, tau: float, c: float, dt: float, couplings: Sequence[CouplingTerm]) -> None:
        d, x0, t0 = self.n_dofs, self.x, self.t

        def rhs(s: float, z: np.ndarray) -> np.ndarray:
            x = x0 * math.exp(-self.alpha_x * tau * c * s)
            f = self.forcing_at(x, self.y_start, self.g)
            ext = total_coupling(couplings, t0 + s, z[:d], z[d:]) if couplings else None
            dy, dyd, _ = core.transformation_rhs(z[:d], z[d:], self.g, f, self.alpha_y, self.beta_y, tau, c, ext)
            return np.concatenate((dy, dyd))

        max_step = core.phase_time_width(self.centres, self.widths, self.alpha_x, tau * c)
        sol = solve_ivp(rhs, (0.0, dt), np.concatenate((self.y, self.yd)), method="DOP853", rtol=EXACT_RTOL,
                        atol=EXACT_ATOL, max_step=max_step)
        if not sol.success:
            raise InputError(f"exact integration failed: {sol.message}")
        z = sol.y[:, -1]
        self.y, self.yd = z[:d].copy(), z[d:].copy()
        self.ydd = rhs(dt, z)[d:]
        self.x = x0 * math.exp(-self.alpha_x * tau * c * dt)
