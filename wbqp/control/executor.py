"""Executors (SPEC 4.3): a reference -> the desired tool twist [v; w] (world axes), shared by every resolver.

Four ways to follow a reference, one class each, all implementing :class:`Executor`: ``reset(p0, R0)`` and
``command(t, p, R) -> Command`` (``p``, ``R``: the tool pose as the controller believes it). The command carries the
twist; its arrays belong to the executor and are overwritten by the next call (the loop copies what it keeps)::

    PathFollower   (the thesis's)  v = k_ff (p[i+1] - p[i]) + k_fb (p[i+1] - p_ee), |v| <= speed cap;
                   i advances while |p[i+1] - p_ee| < waypoint_tolerance (position feedback, not time)
    PathProgress                   s = arc length of the closest path point to p_ee (never decreasing),
                                   v = k_fb (path(s + lookahead) - p_ee), |v| <= speed cap: no waypoint to fall
                                   behind, so it cannot hold still away from the goal (the thesis follower can,
                                   after an overshoot: its feed-forward cancels its feedback behind a waypoint)
    TimeTracker                    v = xd_ref(t) + K (x_ref(t) - p_ee)
    OnlineDMP                      the DMP is stepped every tick with the error coupling e = error_gain |x_ref - p_ee|
                                   (its phase slows by c = 1 / (1 + e) when the robot lags), then v as TimeTracker

Orientation, every executor: w = w_ref + K_rot log(R_ref R^T) (:func:`orientation_error`, the SO(3) log in world
axes); the position primitives hold the start orientation (w_ref = 0). A non-finite reference or pose gives a zero
twist and ``Command.valid = False`` (the loop turns it into a STOPPED status); nothing raises.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any, Protocol, runtime_checkable

import numpy as np
import pinocchio as pin


@dataclass
class Command:
    """One executor tick: the desired twist, the reference pose it steered to, whether the goal is reached, whether
    it is valid, and the waypoint index (:class:`PathFollower`'s i; -1 for the executors without waypoints)."""

    x_ref: np.ndarray  #: (3,) reference position [m]
    R_ref: np.ndarray  #: (3, 3) reference orientation
    done: bool
    valid: bool = True
    #: (6,) desired tool twist [v; w], world axes [m/s, rad/s]
    twist: np.ndarray = field(default_factory=lambda: np.zeros(6))
    waypoint: int = -1


@runtime_checkable
class Executor(Protocol):
    """A reference follower (SPEC 4.3): the tool pose -> the desired twist, every tick."""

    def reset(self, p0: np.ndarray, R0: np.ndarray) -> None:
        """Start a run from the tool pose (p0 (3,) [m], R0 (3, 3)), world frame."""

    def command(self, t: float, p: np.ndarray, R: np.ndarray) -> Command:
        """The command at time t [s] for the believed tool pose (p, R). Never raises for finite inputs; a
        non-finite reference or pose gives ``valid = False`` and a zero twist. The returned arrays are reused."""


def orientation_error(R_ref: np.ndarray, R: np.ndarray) -> np.ndarray:
    """e_R = log(R_ref R^T) (3,) [rad], world axes: the rotation vector taking R to R_ref."""
    return pin.log3(R_ref @ R.T)


def cap_speed(v: np.ndarray, cap: float) -> None:
    """Scale v in place so that |v| <= cap (cap <= 0: no cap)."""
    n = math.sqrt(float(v @ v))
    if cap > 0.0 and n > cap:
        v *= cap / n


def _finish(cmd: Command, p: np.ndarray, R: np.ndarray) -> Command:
    twist = cmd.twist
    if not (np.all(np.isfinite(twist)) and np.all(np.isfinite(cmd.x_ref)) and np.all(np.isfinite(p))
            and np.all(np.isfinite(R))):
        twist[:] = 0.0
        cmd.valid = False
        cmd.done = False
    return cmd


class PathFollower:
    """The thesis's path follower (SPEC 4.3) over the planned path ``path`` (N, 3) [m].

    v = k_ff (p[i+1] - p[i]) + k_fb (p[i+1] - p_ee) capped at ``speed_cap`` [m/s]; at the last waypoint
    v = k_fb (p[N-1] - p_ee). Done when |p[N-1] - p_ee| < ``goal_tolerance`` [m].
    Gains: k_ff [1/s per waypoint step], k_fb [1/s]; thesis youBot values 60 and 10.
    """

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
        return _finish(cmd, p, R)


class PathProgress:
    """Progress along the planned path ``path`` (N, 3) [m] by the closest point, then pure pursuit.

    Every tick the tool position p is projected on the path's segments that start within ``window`` [m] of arc
    length ahead of the current progress s (the search never goes back, and does not jump to a later part of a path
    that passes close to itself); s becomes the projection's arc length if that is further. The target is the path
    point ``lookahead`` [m] of arc beyond s (the last point at the end), v = k_fb (target - p) [m/s] capped at
    ``speed_cap``. Done when the target is the last point and |p[N-1] - p| < ``goal_tolerance`` [m]. Since the target
    is always ahead of the tool's own projection, v is not zero until the goal; no waypoint can be left behind.
    """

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
        return _finish(cmd, p, R)


class TimeTracker:
    """Time-indexed tracking (SPEC 4.3): v = xd_ref(t) + K (x_ref(t) - p_ee), x_ref/xd_ref linearly interpolated in
    the samples (t (N,) [s], X (N, 3) [m], V (N, 3) [m/s]), held at the end. Optional speed cap [m/s]. Done when
    t >= t[N-1] and |X[N-1] - p_ee| < ``goal_tolerance``."""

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
        return _finish(cmd, p, R)


class OnlineDMP:
    """Online DMP stepping with error coupling (SPEC 4.3, 2.2). ``dmp``: a ``wbqp.dmp.DiscreteDMP`` already fitted
    (its ``dt`` is the control period); ``y0``, ``goal`` (3,) [m]; ``tau`` the speed factor; ``duration`` the run time
    of the primitive (1.0 normalised: the rollout lasts duration / tau [s]).

    Per tick: e = error_gain |y_prev - p_ee| (the last reference against the tool), (y, yd) = dmp.step(tau, e),
    v = yd + K (y - p_ee) (capped at ``speed_cap`` when > 0). The primitive's own clock advances by
    c dt = dt / (1 + e) per tick (the DMP's coupling); once it has covered the N = int(int(duration/dt)/tau) steps
    of an uncoupled rollout, the goal is held (v = K (goal - p_ee)). Done when |goal - p_ee| < ``goal_tolerance``
    after that.
    """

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
        return _finish(cmd, p, R)
