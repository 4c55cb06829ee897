"""Time-indexed tracking of the planned path (SPEC 4.3)."""

from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np

from wbqp.control.executors.base import (
    Command,
    LoadableExecutor,
    cap_speed,
    common_params,
    finish_command,
    orientation_error,
)

if TYPE_CHECKING:
    from wbqp.config import Node
    from wbqp.control.reference import Plan


class TimeTracker(LoadableExecutor):
    """Time-indexed tracking (SPEC 4.3): v = xd_ref(t) + K (x_ref(t) - p_ee), x_ref/xd_ref linearly interpolated in
    the samples (t (N,) [s], X (N, 3) [m], V (N, 3) [m/s]), held at the end. Optional speed cap [m/s]. Done when
    t >= t[N-1] and |X[N-1] - p_ee| < ``goal_tolerance``."""

    kind = "time_tracker"
    keys = ("type", "K", "speed_cap", "goal_tolerance", "k_rot")

    @classmethod
    def from_node(cls, node: Node) -> dict[str, float]:
        return {**common_params(node, 0.0), "K": node.number("K", 10.0, quantity="gain")}

    @classmethod
    def from_plan(cls, pl: Plan, robot, base: np.ndarray, **params: float) -> TimeTracker:
        return cls(pl.t, pl.path, pl.velocity, **params)

    def __init__(self, t: np.ndarray, X: np.ndarray, V: np.ndarray, K: float = 10.0, speed_cap: float = 0.0,
                 goal_tolerance: float = 0.001, k_rot: float = 1.0):
        self.t, self.X, self.V = np.asarray(t, float), np.asarray(X, float), np.asarray(V, float)
        self.K, self.speed_cap, self.goal_tolerance, self.k_rot = K, speed_cap, goal_tolerance, k_rot
        self.R_ref = np.eye(3)
        self._cmd = Command(self.X[0].copy(), self.R_ref, False)
        self._xd = np.zeros(3)

    def reset(self, p0: np.ndarray, R0: np.ndarray) -> None:
        self.R_ref = np.array(R0, dtype=float)
        self._cmd = Command(self.X[0].copy(), self.R_ref, False)

    def sample(self, t: float, x_out: np.ndarray, xd_out: np.ndarray) -> None:
        """x_ref(t), xd_ref(t) by linear interpolation; held (xd = 0) past the end, the first sample before it."""
        ts = self.t
        if t >= ts[-1]:
            x_out[:] = self.X[-1]
            xd_out[:] = 0.0
            return
        k = max(int(np.searchsorted(ts, t, side="right")) - 1, 0)
        a = 0.0 if t <= ts[0] else (t - ts[k]) / (ts[k + 1] - ts[k])
        np.multiply(self.X[k], 1.0 - a, out=x_out)
        x_out += a * self.X[k + 1]
        np.multiply(self.V[k], 1.0 - a, out=xd_out)
        xd_out += a * self.V[k + 1]

    def command(self, t: float, p: np.ndarray, R: np.ndarray) -> Command:
        cmd = self._cmd
        twist = cmd.twist
        self.sample(t, cmd.x_ref, self._xd)
        v = twist[:3]
        np.subtract(cmd.x_ref, p, out=v)
        v *= self.K
        v += self._xd
        cap_speed(v, self.speed_cap)
        twist[3:] = self.k_rot * orientation_error(self.R_ref, R)
        cmd.done = bool(t >= self.t[-1] and np.linalg.norm(self.X[-1] - p) < self.goal_tolerance)
        cmd.valid = True
        return finish_command(cmd, p, R)
