"""Progress along the planned path by the closest point, then pure pursuit (SPEC 4.3; issue 27)."""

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


class PathProgress(LoadableExecutor):
    """Progress along the planned path ``path`` (N, 3) [m] by the closest point, then pure pursuit.

    Every tick the tool position p is projected on the path's segments that start within ``window`` [m] of arc
    length ahead of the current progress s (the search never goes back, and does not jump to a later part of a path
    that passes close to itself); s becomes the projection's arc length if that is further. The target is the path
    point ``lookahead`` [m] of arc beyond s (the last point at the end), v = k_fb (target - p) [m/s] capped at
    ``speed_cap``. Done when the target is the last point and |p[N-1] - p| < ``goal_tolerance`` [m]. Since the target
    is always ahead of the tool's own projection, v is not zero until the goal; no waypoint can be left behind.
    """

    kind = "path_progress"
    keys = ("type", "k_fb", "speed_cap", "lookahead", "window", "goal_tolerance", "k_rot")

    @classmethod
    def from_node(cls, node: Node) -> dict[str, float]:
        return {**common_params(node, 0.05), "k_fb": node.number("k_fb", 10.0, quantity="gain"),
                "lookahead": node.number("lookahead", 0.01, min=0.0, strict_min=True, quantity="length"),
                "window": node.number("window", 0.1, min=0.0, strict_min=True, quantity="length")}

    @classmethod
    def from_plan(cls, pl: Plan, robot, base: np.ndarray, **params: float) -> PathProgress:
        return cls(pl.path, **params)

    def __init__(self, path: np.ndarray, k_fb: float = 10.0, speed_cap: float = 0.05, lookahead: float = 0.01,
                 window: float = 0.1, goal_tolerance: float = 0.001, k_rot: float = 1.0):
        self.path = np.asarray(path, dtype=float)
        self.k_fb, self.speed_cap, self.lookahead, self.window = k_fb, speed_cap, lookahead, window
        self.goal_tolerance, self.k_rot = goal_tolerance, k_rot
        P = self.path
        self._seg = np.diff(P, axis=0) if P.shape[0] > 1 else np.zeros((1, 3))
        self._start = P[:-1] if P.shape[0] > 1 else P[:1]
        self._len = np.linalg.norm(self._seg, axis=1)
        self._len2 = np.maximum(self._len ** 2, 1e-24)
        self._cum = np.concatenate([[0.0], np.cumsum(self._len)])
        self.total = float(self._cum[-1])
        n = self._seg.shape[0]
        self._end = np.minimum(np.searchsorted(self._cum, self._cum[:n] + window, side="right"), n)
        self._end = np.maximum(self._end, np.arange(n) + 1)
        width = int(np.max(self._end - np.arange(n)))
        self._t, self._d2, self._w = np.empty(width), np.empty(width), np.empty((width, 3))
        self.s, self.i = 0.0, 0
        self.R_ref = np.eye(3)
        self._cmd = Command(self.path[0].copy(), self.R_ref, False)

    def reset(self, p0: np.ndarray, R0: np.ndarray) -> None:
        self.s, self.i = 0.0, 0
        self.R_ref = np.array(R0, dtype=float)
        self._cmd = Command(self.path[0].copy(), self.R_ref, False)

    def _project(self, p: np.ndarray) -> None:
        """Advance s (and its segment i) to the closest point of the segments in the window, if further."""
        i, j = self.i, int(self._end[self.i])
        m = j - i
        t, d2, w = self._t[:m], self._d2[:m], self._w[:m]
        np.subtract(p, self._start[i:j], out=w)
        np.einsum("ij,ij->i", w, self._seg[i:j], out=t)
        t /= self._len2[i:j]
        np.clip(t, 0.0, 1.0, out=t)
        w -= t[:, None] * self._seg[i:j]
        np.einsum("ij,ij->i", w, w, out=d2)
        k = int(np.argmin(d2))
        s = float(self._cum[i + k] + t[k] * self._len[i + k])
        if s > self.s:
            self.s = s
            self.i = min(i + k, self._seg.shape[0] - 1)

    def point_at(self, s: float, out: np.ndarray) -> None:
        """The path point at arc length s [m] (clamped to the path) into ``out`` (3,)."""
        if s >= self.total:
            out[:] = self.path[-1]
            return
        k = max(min(int(np.searchsorted(self._cum, s, side="right")) - 1, self._seg.shape[0] - 1), 0)
        a = (s - self._cum[k]) / self._len[k] if self._len[k] > 0.0 else 0.0
        np.multiply(self._seg[k], a, out=out)
        out += self._start[k]

    def command(self, t: float, p: np.ndarray, R: np.ndarray) -> Command:
        cmd = self._cmd
        twist = cmd.twist
        if np.all(np.isfinite(p)):
            self._project(p)
        s_target = self.s + self.lookahead
        self.point_at(s_target, cmd.x_ref)
        v = twist[:3]
        np.subtract(cmd.x_ref, p, out=v)
        v *= self.k_fb
        cap_speed(v, self.speed_cap)
        twist[3:] = self.k_rot * orientation_error(self.R_ref, R)
        cmd.waypoint = self.i
        cmd.done = bool(s_target >= self.total and np.linalg.norm(self.path[-1] - p) < self.goal_tolerance)
        cmd.valid = True
        return finish_command(cmd, p, R)
