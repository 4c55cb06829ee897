"""Optional acceleration limits (SPEC 5), with the braking distance they imply at the position limits."""

from __future__ import annotations

import math

import numpy as np

from wbqp.errors import InputError
from wbqp.jit import kernel
from wbqp.tasks.base import BoundConstraint, Bounds, TickContext
from wbqp.tasks.joint_position_limit import JointPositionLimit


def acceleration_bounds(qd_prev: np.ndarray, a_max: np.ndarray, dt: float, lower: np.ndarray,
                        upper: np.ndarray) -> Bounds:
    """qd_prev - a_max dt <= qd <= qd_prev + a_max dt (a_max [m/s^2, rad/s^2])."""
    np.multiply(a_max, dt, out=upper)
    np.subtract(qd_prev, upper, out=lower)
    upper += qd_prev
    return Bounds(lower, upper)


def braking_speed(distance: np.ndarray, a_max: np.ndarray, dt: float, out: np.ndarray) -> np.ndarray:
    """The largest speed [m/s, rad/s] from which a joint decelerating by a_max dt per tick stops within
    ``distance`` [m, rad] (clipped at 0) of its limit: v_b = -a dt / 2 + sqrt((a dt / 2)^2 + 2 a d), the root of
    v^2 / (2 a) + v dt / 2 = d (the distance of the discrete stop v dt + (v - a dt) dt + ...). It is consistent
    from tick to tick: after a step at v <= v_b(d), v - a dt <= v_b(d - v dt), so a command that met it can always
    meet it again within the acceleration bound. inf for an unbounded joint."""
    half = 0.5 * a_max * dt
    np.maximum(distance, 0.0, out=out)
    out *= 2.0 * a_max
    out += half * half
    np.sqrt(out, out=out)
    out -= half
    return out


class AccelerationLimit(BoundConstraint):
    """|qd - qd_prev| <= a_max dt per variable (:func:`acceleration_bounds`), and no faster towards a position limit
    than the joint can stop at a_max: qd <= v_b(q_max - q - delta), -qd <= v_b(q - q_min - delta)
    (:func:`braking_speed`). Without it the position limit's bound gain (q_max - q) / dt asks a joint arriving at
    speed to halve its speed every tick, at many times a_max (measured: 1.08 a_max on TIAGo's arm_1_joint).

    The margin delta = a_max dt^2 (1 + g^2) / (2 g^2), g the position limit's gain (delta = a_max dt^2 / 2 without a
    position limit), makes the two bounds consistent: from any command that met both, the next tick can meet both
    within a_max dt (v_b(x) (1 + g) <= g (x + delta) / dt + a_max dt for every x >= 0, the condition that the
    position bound after the step is not below qd - a_max dt). So a joint comes to rest between about 0.6 delta and
    delta short of its limit (youBot 1.6 mrad, TIAGo's arm 2.7 mrad, at 100 Hz).

    Lowest precedence among the bounds: where it cannot be met together with the velocity and position limits (a
    joint started outside its limits) the resolver keeps those (``docs/qp.md``). YAML section ``acceleration``:
    ``max`` (nv values > 0) [m/s^2, rad/s^2]; the position limit's gain comes from the file's ``joint_position``."""

    kind = "acceleration"
    keys = ("max",)
    precedence = 30

    @classmethod
    def from_node(cls, node, robot, cols: slice, built: list) -> AccelerationLimit:
        node.check_keys(cls.keys)
        a_max = node.vector("max", robot.nv, quantity="acceleration")
        if np.any(a_max <= 0):
            raise node.error("max", f"expected acceleration limits > 0 [m/s^2, rad/s^2], got {a_max.tolist()}")
        position = next((c for c in built if isinstance(c, JointPositionLimit)), None)
        return cls(robot, cols, a_max, position_gain=position.gain if position is not None else None)

    def __init__(self, robot, cols: slice, a_max: np.ndarray, *, position_gain: float | None = None,
                 name: str = "acceleration"):
        self.name, self.cols = name, cols
        a = np.asarray(a_max, dtype=float)
        if a.shape != (robot.nv,) or np.any(a <= 0):
            raise InputError(f"constraint {name}: a_max needs {robot.nv} positive values, got {a.tolist()}")
        self.a_max = a[cols].copy()
        self.q_min, self.q_max = robot.q_lower[cols].copy(), robot.q_upper[cols].copy()
        self._lo = np.zeros_like(self.a_max)
        self._hi = np.zeros_like(self.a_max)
        self._bounds = Bounds(self._lo, self._hi)  # the pair bounds() returns (renewed by bind_bounds)
        g = position_gain
        #: delta = margin_factor a_max dt^2 (class docstring)
        self.margin_factor = 0.5 if g is None or g <= 0.0 else (1.0 + g * g) / (2.0 * g * g)

    def bounds(self, ctx: TickContext) -> Bounds:
        acceleration_braking_bounds(ctx.qd_prev, ctx.q, self.cols.start or 0, self.a_max, self.q_min, self.q_max,
                                    self.margin_factor, ctx.dt, self._lo, self._hi)
        return self._bounds


@kernel
def acceleration_braking_bounds(qd_prev: np.ndarray, q: np.ndarray, c0: int, a_max: np.ndarray, q_min: np.ndarray,
                                q_max: np.ndarray, margin_factor: float, dt: float, lower: np.ndarray,
                                upper: np.ndarray) -> None:
    """The bounds of :class:`AccelerationLimit` into ``lower``, ``upper`` (n,) for the variables c0.. of the public
    ``qd_prev`` and ``q``: :func:`acceleration_bounds`, then qd <= v_b(q_max - q - delta) and
    -qd <= v_b(q - q_min - delta) (:func:`braking_speed`, delta = margin_factor a_max dt^2); an unbounded joint
    (inf) gets no braking bound."""
    f = margin_factor * dt * dt
    for j in range(lower.shape[0]):
        a = a_max[j]
        step = a * dt
        lo = qd_prev[c0 + j] - step
        hi = step + qd_prev[c0 + j]
        delta = a * f
        half = 0.5 * a * dt
        lower[j] = max(lo, -_braking(q[c0 + j] - q_min[j] - delta, a, half))
        upper[j] = min(hi, _braking(q_max[j] - q[c0 + j] - delta, a, half))


@kernel
def _braking(distance: float, a: float, half: float) -> float:
    """v_b of :func:`braking_speed` for one joint (half = a dt / 2)."""
    x = max(distance, 0.0) * (2.0 * a)
    return math.sqrt(x + half * half) - half
