"""Online DMP stepping with error coupling (SPEC 4.3, 2.2)."""

from __future__ import annotations

import math
from typing import TYPE_CHECKING, Any

import numpy as np

from wbqp.control.executors.base import (
    Command,
    LoadableExecutor,
    cap_speed,
    common_params,
    finish_command,
    orientation_error,
)
from wbqp.control.reference import WorldDMP

if TYPE_CHECKING:
    from wbqp.config import Node
    from wbqp.control.reference import Plan


class OnlineDMP(LoadableExecutor):
    """Online DMP stepping with error coupling (SPEC 4.3, 2.2). ``dmp``: a ``wbqp.dmp.DiscreteDMP`` already fitted
    (its ``dt`` is the control period); ``y0``, ``goal`` (3,) [m]; ``tau`` the speed factor; ``duration`` the run time
    of the primitive (1.0 normalised: the rollout lasts duration / tau [s]).

    Per tick: e = error_gain |y_prev - p_ee| (the last reference against the tool), (y, yd) = dmp.step(tau, e),
    v = yd + K (y - p_ee) (capped at ``speed_cap`` when > 0). The primitive's own clock advances by
    c dt = dt / (1 + e) per tick (the DMP's coupling); once it has covered the N = int(int(duration/dt)/tau) steps
    of an uncoupled rollout, the goal is held (v = K (goal - p_ee)). Done when |goal - p_ee| < ``goal_tolerance``
    after that.
    """

    kind = "online_dmp"
    keys = ("type", "K", "error_gain", "speed_cap", "goal_tolerance", "k_rot")
    needs_dmp = True

    @classmethod
    def from_node(cls, node: Node) -> dict[str, float]:
        return {**common_params(node, 0.0), "K": node.number("K", 10.0, quantity="gain"),
                "error_gain": node.number("error_gain", 1.0, quantity="error_gain")}

    @classmethod
    def from_plan(cls, pl: Plan, robot, base: np.ndarray, **params: float) -> OnlineDMP:
        return cls(WorldDMP(pl.dmp, robot, base), pl.path[0], pl.goal, pl.dmp_params["tau"], 1.0, **params)

    def __init__(self, dmp: Any, y0: np.ndarray, goal: np.ndarray, tau: float = 1.0, duration: float = 1.0,
                 K: float = 10.0, error_gain: float = 1.0, speed_cap: float = 0.0, goal_tolerance: float = 0.001,
                 k_rot: float = 1.0):
        self.dmp, self.tau, self.duration = dmp, tau, duration
        self.y0, self.goal = np.asarray(y0, float), np.asarray(goal, float)
        self.K, self.error_gain, self.speed_cap = K, error_gain, speed_cap
        self.goal_tolerance, self.k_rot = goal_tolerance, k_rot
        self.R_ref = np.eye(3)
        self._cmd = Command(self.y0.copy(), self.R_ref, False)
        self._span = int(int(round(duration / dmp.dt, 9)) / tau) * dmp.dt - 1e-12
        self._clock = 0.0

    def reset(self, p0: np.ndarray, R0: np.ndarray) -> None:
        self.dmp.reset(y0=self.y0, goal=self.goal)
        self.R_ref = np.array(R0, dtype=float)
        self._cmd = Command(self.y0.copy(), self.R_ref, False)
        self._clock = 0.0

    @property
    def primitive_clock(self) -> float:
        """Time the primitive has advanced, sum of c dt [s] (slower than wall time when the robot lags)."""
        return self._clock

    def command(self, t: float, p: np.ndarray, R: np.ndarray) -> Command:
        cmd = self._cmd
        twist = cmd.twist
        v = twist[:3]
        if self._clock < self._span:
            e = self.error_gain * float(np.linalg.norm(cmd.x_ref - p))
            e = e if math.isfinite(e) else 0.0
            y, yd, _ = self.dmp.step(tau=self.tau, error=e)
            cmd.x_ref[:] = y
            np.subtract(y, p, out=v)
            v *= self.K
            v += yd
            self._clock += self.dmp.dt / (1.0 + e)
        else:
            cmd.x_ref[:] = self.goal
            np.subtract(self.goal, p, out=v)
            v *= self.K
        cap_speed(v, self.speed_cap)
        twist[3:] = self.k_rot * orientation_error(self.R_ref, R)
        cmd.done = bool(self._clock >= self._span and np.linalg.norm(self.goal - p) < self.goal_tolerance)
        cmd.valid = True
        return finish_command(cmd, p, R)
