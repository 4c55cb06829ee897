"""The controller node's input checks without ROS: the last valid value of each input topic and what is wrong with it.

:class:`Inputs` takes every sensor message as plain values (``on_*``), keeps its steady-clock arrival time, stamp and
lag (:class:`Input`) and the values a tick reads (arm joints by name, odometry base pose, the true base pose, the
last valid scan). :meth:`Inputs.problem` names the first input that is too old (``input_timeout``) or invalid (an arm
joint missing or unknown, NaN or inf in a value used, another frame than expected); :meth:`Inputs.one_stamp` is the
``sync: stamp`` rule. Nothing here raises on a bad message: its error is kept for the next tick (docs/ros.md).
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np


@dataclass
class Input:
    """One input topic: steady-clock time of its last message [s], its stamp [ns], how old the stamp already was
    when it arrived [s] (``lag``), its error ("" = valid)."""

    name: str
    rx: float = -math.inf
    stamp: int = -1
    error: str = ""
    lag: float = 0.0

    def received(self, now: float, stamp: int, lag: float) -> None:
        self.rx, self.stamp, self.error, self.lag = now, stamp, "", max(lag, 0.0)


@dataclass
class ScanView:
    """The last valid scan as ``loop.BelievedHits`` reads it: angles [rad] and ranges [m] (REP 117's +inf, -inf
    and NaN kept)."""

    angles: np.ndarray
    ranges: np.ndarray


def finite(values: Any) -> bool:
    return bool(np.all(np.isfinite(np.asarray(values, dtype=float))))


def yaw_of(qx: float, qy: float, qz: float, qw: float) -> float:
    """Yaw [rad] of a quaternion (x, y, z, w): atan2(2 (w z + x y), 1 - 2 (y^2 + z^2))."""
    return math.atan2(2.0 * (qw * qz + qx * qy), 1.0 - 2.0 * (qy * qy + qz * qz))


class Inputs:
    """The sensor inputs of the controller of ``robot`` (module doc): ``odom_frame`` the frame odometry must be in,
    ``timeout`` [s] the oldest an input may be, ``scan``: whether the scan is an input (the robot has a scanner and
    the scan topic is on)."""

    def __init__(self, robot, odom_frame: str, timeout: float, scan: bool):
        self.robot, self.odom_frame, self.timeout = robot, odom_frame, timeout
        self.arm = np.zeros(robot.n_arm)
        self.base = np.zeros(3)
        self.truth = np.full(3, np.nan)
        self.topics = {"joint_states": Input("joint_states"), "odom": Input("odom")}
        if scan:
            self.topics["scan"] = Input("scan")
        self.truth_input = Input("ground_truth")
        self.scan = ScanView(np.zeros(0), np.zeros(0))
        self._names: tuple[str, ...] = ()
        self._index: np.ndarray | None = None
        self._index_error = ""

    def on_joint_state(self, names: Sequence[str], positions: Sequence[float], stamp: int, now: float,
                       lag: float = 0.0) -> None:
        """A sensor_msgs/JointState: the arm joints by name (any order, other joints ignored). Every ``on_*``
        input takes its stamp [ns], the steady-clock time ``now`` [s] and ``lag`` [s], the age of its stamp on
        arrival (node clock minus stamp; 0 when not checked)."""
        inp = self.topics["joint_states"]
        inp.received(now, stamp, lag)
        key = tuple(names)
        if key != self._names:
            self._names, self._index, self._index_error = key, *self._joint_index(key)
        if self._index is None:
            inp.error = self._index_error
            return
        if len(positions) != len(key):
            inp.error = f"joint_states: {len(key)} names but {len(positions)} positions"
            return
        arm = self.arm
        for i, j in enumerate(self._index):
            arm[i] = positions[j]
        if not finite(arm):
            bad = [self.robot.arm_joints[i] for i in np.flatnonzero(~np.isfinite(arm))]
            inp.error = f"joint_states: non-finite position of {', '.join(bad)}"

    def _joint_index(self, names: tuple[str, ...]) -> tuple[np.ndarray | None, str]:
        where = {n: i for i, n in enumerate(names)}
        if len(where) != len(names):
            return None, "joint_states: a joint name appears twice"
        missing = [n for n in self.robot.arm_joints if n not in where]
        if missing:
            unknown = sorted(set(names) - set(self.robot.arm_joints))
            extra = f" (it has {', '.join(unknown)})" if unknown else ""
            return None, f"joint_states: no {', '.join(missing)}{extra}"
        return np.array([where[n] for n in self.robot.arm_joints]), ""

    def on_odom(self, frame: str, x: float, y: float, quat: Sequence[float], stamp: int, now: float,
                lag: float = 0.0) -> None:
        """A nav_msgs/Odometry: the base pose (x, y, yaw of the quaternion) in the odom frame."""
        inp = self.topics["odom"]
        inp.received(now, stamp, lag)
        if frame != self.odom_frame:
            inp.error = f"odom: frame '{frame}', expected '{self.odom_frame}'"
        elif not (finite((x, y)) and finite(quat)):
            inp.error = "odom: non-finite pose"
        else:
            self.base[:] = x, y, yaw_of(*quat)

    def on_ground_truth(self, x: float, y: float, quat: Sequence[float], stamp: int, now: float) -> None:
        """The true base pose (simulator only): recorded as ``q_true``, never used to control."""
        ti = self.truth_input
        ti.rx, ti.stamp = now, stamp
        self.truth[:] = (x, y, yaw_of(*quat)) if finite((x, y)) and finite(quat) else np.nan

    def on_scan(self, frame: str, angle_min: float, angle_increment: float, range_min: float, range_max: float,
                ranges: Sequence[float], stamp: int, now: float, lag: float = 0.0) -> None:
        """A sensor_msgs/LaserScan of the base laser, its ranges as REP 117 defines them: +inf no return within
        range_max, -inf nearer than range_min, NaN an invalid reading; they are kept as they are (the resolvers'
        scan monitor judges them). A finite range outside [range_min, range_max] (a legacy driver's code, which
        the message's own documentation says to discard) becomes NaN: it proves nothing. NaN angles or window
        make the message invalid."""
        inp = self.topics.get("scan")
        if inp is None:
            return
        inp.received(now, stamp, lag)
        expected = self.robot.scanner.frame
        r = np.asarray(ranges, dtype=float)
        if frame != expected:
            inp.error = f"scan: frame '{frame}', expected '{expected}'"
        elif not finite((angle_min, angle_increment, range_min)) or math.isnan(range_max):
            inp.error = "scan: NaN angle or range window in the message"
        else:
            if self.scan.ranges.shape != r.shape:
                self.scan = ScanView(np.zeros(r.shape), np.zeros(r.shape))
            s = self.scan
            np.multiply(np.arange(r.shape[0]), angle_increment, out=s.angles)
            s.angles += angle_min
            with np.errstate(invalid="ignore"):
                legacy = np.isfinite(r) & ((r < range_min) | (r > range_max))
            s.ranges[:] = np.where(legacy, np.nan, r)

    def one_stamp(self, with_truth: bool) -> bool:
        """Every input topic (and, ``with_truth``, the ground truth once seen) carries the joint state's stamp."""
        js = self.topics["joint_states"].stamp
        stamps = [i.stamp for i in self.topics.values()]
        if with_truth and self.truth_input.stamp >= 0:
            stamps.append(self.truth_input.stamp)
        return all(s == js for s in stamps)

    def problem(self, now: float) -> tuple[str, str]:
        """("stale" | "invalid", why) for the first input that is too old or invalid, else ("", "")."""
        for inp in self.topics.values():
            if inp.rx == -math.inf:
                return "stale", f"no {inp.name} received"
            age = now - inp.rx + inp.lag
            if age > self.timeout:
                return "stale", f"{inp.name} is {age:.3f} s old (timeout {self.timeout:.3f} s)"
        for inp in self.topics.values():
            if inp.error:
                return "invalid", inp.error
        return "", ""
