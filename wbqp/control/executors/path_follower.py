"""The thesis's path follower (SPEC 4.3): feed-forward to the next waypoint plus position feedback."""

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


class PathFollower(LoadableExecutor):
    """The thesis's path follower (SPEC 4.3) over the planned path ``path`` (N, 3) [m].

    v = k_ff (p[i+1] - p[i]) + k_fb (p[i+1] - p_ee) capped at ``speed_cap`` [m/s]; at the last waypoint
    v = k_fb (p[N-1] - p_ee). Done when |p[N-1] - p_ee| < ``goal_tolerance`` [m].
    Gains: k_ff [1/s per waypoint step], k_fb [1/s]; thesis youBot values 60 and 10.
    """

    kind = "path_follower"
    keys = ("type", "k_ff", "k_fb", "speed_cap", "waypoint_tolerance", "goal_tolerance", "k_rot")

    @classmethod
    def from_node(cls, node: Node) -> dict[str, float]:
        return {**common_params(node, 0.05), "k_ff": node.number("k_ff", 60.0, quantity="gain"),
                "k_fb": node.number("k_fb", 10.0, quantity="gain"),
                "waypoint_tolerance": node.number("waypoint_tolerance", 0.005, quantity="length")}

    @classmethod
    def from_plan(cls, pl: Plan, robot, base: np.ndarray, **params: float) -> PathFollower:
        return cls(pl.path, **params)

    def __init__(self, path: np.ndarray, k_ff: float = 60.0, k_fb: float = 10.0, speed_cap: float = 0.05,
                 waypoint_tolerance: float = 0.005, goal_tolerance: float = 0.001, k_rot: float = 1.0):
        self.path = np.asarray(path, dtype=float)
        self.k_ff, self.k_fb, self.speed_cap = k_ff, k_fb, speed_cap
        self.waypoint_tolerance, self.goal_tolerance, self.k_rot = waypoint_tolerance, goal_tolerance, k_rot
        self.i = 0
        self.R_ref = np.eye(3)
        self._cmd = Command(self.path[0].copy(), self.R_ref, False)

    def reset(self, p0: np.ndarray, R0: np.ndarray) -> None:
        self.i = 0
        self.R_ref = np.array(R0, dtype=float)
        self._cmd = Command(self.path[0].copy(), self.R_ref, False)

    def command(self, t: float, p: np.ndarray, R: np.ndarray) -> Command:
        P, last, cmd = self.path, self.path.shape[0] - 1, self._cmd
        twist = cmd.twist
        while self.i < last and np.linalg.norm(P[self.i + 1] - p) < self.waypoint_tolerance:
            self.i += 1
        v = twist[:3]
        if self.i < last:
            target = P[self.i + 1]
            np.subtract(target, P[self.i], out=v)
            v *= self.k_ff
            v += self.k_fb * (target - p)
        else:
            target = P[last]
            np.subtract(target, p, out=v)
            v *= self.k_fb
        cap_speed(v, self.speed_cap)
        twist[3:] = self.k_rot * orientation_error(self.R_ref, R)
        cmd.x_ref[:] = target
        cmd.waypoint = self.i
        cmd.done = bool(self.i == last and np.linalg.norm(P[last] - p) < self.goal_tolerance)
        cmd.valid = True
        return finish_command(cmd, p, R)
