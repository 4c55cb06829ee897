"""Rhythmic DMP for periodic motions (SPEC 2.2; pydmps 0.2 rhythmic semantics).

Phase ``phi <- phi + tau dt c`` (``phi' = tau``) from ``phi = 1`` (pydmps starts every phase at 1), run time ``2 pi`` per period, basis
``psi_i(phi) = exp(h (cos(phi - c_i) - 1))`` with ``c_i`` evenly spaced in [0, 2 pi) and ``h = n_bfs``, forcing
``f = r sum(psi w) / sum(psi)`` (amplitude ``r``, 1 in pydmps), transformation system as the discrete one
(:func:`wbqp.dmp.core.euler_step`), goal = the mid-range of the demo (anchor of the oscillation). Learning:
``w_i = sum(psi_i f_target) / (sum(psi_i) + 1e-10)`` over one period.
"""

from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np

from wbqp.dmp import core
from wbqp.dmp.discrete import Rollout, as_demo_array, demo_progress
from wbqp.errors import InputError

RUN_TIME = 2.0 * math.pi
#: Initial phase (rad): pydmps 0.2 resets the rhythmic phase to 1.0, like the discrete one.
PHASE_START = 1.0


def rhythmic_phase(n_steps: int, tau: float, dt: float, record_before: bool = False) -> np.ndarray:
    """Phase values ``phi <- phi + tau dt`` from :data:`PHASE_START`, after (or before) each step."""
    out = np.empty(n_steps)
    p = PHASE_START
    for k in range(n_steps):
        if record_before:
            out[k] = p
        p += (1.0 * tau) * dt
        if not record_before:
            out[k] = p
    return out


class RhythmicDMP:
    """Periodic primitive over d dofs (module docstring). ``dt`` s, gains as the discrete DMP."""

    def __init__(self, n_bfs: int = 50, dt: float = 0.01, alpha_y: float = 25.0, beta_y: float | None = None,
                 amplitude: float = 1.0):
        if isinstance(n_bfs, bool) or int(n_bfs) != n_bfs or n_bfs < 1:
            raise InputError(f"n_bfs must be an integer >= 1, got {n_bfs!r}")
        self.n_bfs = int(n_bfs)
        self.dt = core.check_positive("dt", dt)
        self.alpha_y = core.check_positive("alpha_y", alpha_y)
        self.beta_y = self.alpha_y / 4.0 if beta_y is None else core.check_positive("beta_y", beta_y)
        self.amplitude = float(amplitude)
        self.centres = np.linspace(0.0, RUN_TIME, self.n_bfs + 1)[:-1]
        self.widths = np.ones(self.n_bfs) * self.n_bfs
        self.weights: np.ndarray | None = None
        self.y0: np.ndarray | None = None
        self.goal: np.ndarray | None = None

    def basis(self, phi: np.ndarray) -> np.ndarray:
        """``psi_i(phi) = exp(h_i (cos(phi - c_i) - 1))``, (T, n_bfs)."""
        return np.exp(self.widths * (np.cos(np.asarray(phi, dtype=float).ravel()[:, None] - self.centres) - 1))

    def fit(self, positions: np.ndarray | Sequence, dt: float | None = None,
            timestamps: np.ndarray | Sequence | None = None) -> RhythmicDMP:
        """Learn one period from a demo (n, d) sampled every ``dt`` s or at ``timestamps``."""
        y_demo = as_demo_array(positions)
        progress = demo_progress(y_demo.shape[0], dt, None if timestamps is None else np.asarray(timestamps))
        self.y0 = y_demo[0].copy()
        goal = 0.5 * (y_demo.min(axis=0) + y_demo.max(axis=0))
        goal[goal == self.y0] += 1e-4
        n = core.timesteps(RUN_TIME, self.dt, 1.0)
        y = core.resample_demo(y_demo, progress * RUN_TIME, n, self.dt)
        yd = core.forward_difference(y, self.dt)
        ydd = core.forward_difference(yd, self.dt)
        f_target = ydd - self.alpha_y * (self.beta_y * (goal - y) - yd)
        psi = self.basis(rhythmic_phase(n, 1.0, self.dt, record_before=True))
        self.weights = (psi.T @ f_target).T / (psi.sum(axis=0) + 1e-10)
        self.goal = goal
        return self

    def rollout(self, y0: np.ndarray | Sequence | None = None, goal: np.ndarray | Sequence | None = None,
                tau: float = 1.0, dt: float | None = None, periods: float = 1.0) -> Rollout:
        """Roll out ``int(int(periods 2 pi / dt) / tau)`` Euler steps (one row per step, after it)."""
        if self.weights is None:
            raise InputError("the rhythmic DMP has not been fitted")
        tau = core.check_positive("tau", tau)
        dt = self.dt if dt is None else core.check_positive("dt", dt)
        d = self.weights.shape[0]
        y = (self.y0 if y0 is None else np.array(y0, dtype=float).ravel()).copy()
        goal = self.goal if goal is None else np.array(goal, dtype=float).ravel()
        if y.size != d or goal.size != d:
            raise InputError(f"y0 and goal must have {d} entries")
        n = core.timesteps(periods * RUN_TIME, dt, tau)
        psi = self.basis(rhythmic_phase(n, tau, dt))
        forcing = self.amplitude * (psi @ self.weights.T) / psi.sum(axis=1)[:, None]
        yd = np.zeros(d)
        ys, yds, ydds = np.empty((n, d)), np.empty((n, d)), np.empty((n, d))
        for k in range(n):
            _, _, ydd = core.euler_step(y, yd, goal, forcing[k], self.alpha_y, self.beta_y, tau, dt, 1.0)
            ys[k], yds[k], ydds[k] = y, yd, ydd
        return Rollout((np.arange(n) + 1) * dt, ys, yds, ydds * tau)
