"""Progress along the planned path by the closest point, then pure pursuit (SPEC 4.3; issue 27)."""

from __future__ import annotations

import math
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
from wbqp.control.interface import finite_vector
from wbqp.jit import kernel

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
        """Advance s (and its segment i) to the closest point of the segments in the window, if further
        (:func:`project_on_window`)."""
        self.i, self.s = project_on_window(p, self._start, self._seg, self._len, self._len2, self._cum, self._end,
                                           self.i, self.s, self._w, self._t, self._d2)

    def point_at(self, s: float, out: np.ndarray) -> None:
        """The path point at arc length s [m] (clamped to the path) into ``out`` (3,) (:func:`path_point`)."""
        path_point(s, self.path, self._start, self._seg, self._len, self._cum, self.total, out)

    def command(self, t: float, p: np.ndarray, R: np.ndarray) -> Command:
        cmd = self._cmd
        twist = cmd.twist
        if finite_vector(p):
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


@kernel
def project_on_window(p: np.ndarray, start: np.ndarray, seg: np.ndarray, length: np.ndarray, len2: np.ndarray,
                      cum: np.ndarray, end: np.ndarray, i: int, s: float, w: np.ndarray, t: np.ndarray,
                      d2: np.ndarray) -> tuple[int, float]:
    """:meth:`PathProgress._project`: the tool position ``p`` (3,) projected on the segments i..end[i]-1 (starts
    ``start``, vectors ``seg`` (n, 3), lengths ``length``, squared lengths ``len2`` (floored), arc length at each
    start ``cum``): t_k = clip((p - a_k) . u_k / |u_k|^2, 0, 1), the nearest one's arc length cum_k + t_k |u_k|;
    returns the new (i, s), the old ones unless further. ``w``, ``t``, ``d2``: scratch of the window's width. The
    3-term dot products sum in the order of numpy's einsum here, (x0 + x2) + x1."""
    j = end[i]
    best = 0
    for k in range(j - i):
        a = i + k
        for c in range(3):
            w[k, c] = p[c] - start[a, c]
        tk = (w[k, 0] * seg[a, 0] + w[k, 2] * seg[a, 2] + w[k, 1] * seg[a, 1]) / len2[a]
        tk = min(max(tk, 0.0), 1.0)
        for c in range(3):
            w[k, c] = w[k, c] - tk * seg[a, c]
        t[k] = tk
        d2[k] = w[k, 0] * w[k, 0] + w[k, 2] * w[k, 2] + w[k, 1] * w[k, 1]
        if d2[k] < d2[best] or (math.isnan(d2[k]) and not math.isnan(d2[best])):  # numpy's argmin: the first
            best = k
    s_new = cum[i + best] + t[best] * length[i + best]
    if s_new > s:
        return min(i + best, seg.shape[0] - 1), s_new
    return i, s


@kernel
def path_point(s: float, path: np.ndarray, start: np.ndarray, seg: np.ndarray, length: np.ndarray, cum: np.ndarray,
               total: float, out: np.ndarray) -> None:
    """:meth:`PathProgress.point_at`: the point at arc length s [m] into ``out`` (3,): the last point from
    ``total`` on, else a_k + u_k (s - cum_k) / |u_k| on the segment k with cum_k <= s < cum_(k+1) (clamped to the
    segments)."""
    n = path.shape[0]
    if s >= total:
        for c in range(3):
            out[c] = path[n - 1, c]
        return
    lo, hi = 0, cum.shape[0]  # numpy's searchsorted(cum, s, side="right"): how many cum <= s
    while lo < hi:
        mid = (lo + hi) // 2
        if cum[mid] <= s:
            lo = mid + 1
        else:
            hi = mid
    k = max(min(lo - 1, seg.shape[0] - 1), 0)
    a = (s - cum[k]) / length[k] if length[k] > 0.0 else 0.0
    for c in range(3):
        out[c] = seg[k, c] * a + start[k, c]
