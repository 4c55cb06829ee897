"""Optional acceleration limits (SPEC 5)."""

from __future__ import annotations

import numpy as np

from wbqp.errors import InputError
from wbqp.tasks.base import BoundConstraint, Bounds, TickContext


def acceleration_bounds(qd_prev: np.ndarray, a_max: np.ndarray, dt: float, lower: np.ndarray,
                        upper: np.ndarray) -> Bounds:
    """qd_prev - a_max dt <= qd <= qd_prev + a_max dt (a_max [m/s^2, rad/s^2])."""
    np.multiply(a_max, dt, out=upper)
    np.subtract(qd_prev, upper, out=lower)
    upper += qd_prev
    return Bounds(lower, upper)


class AccelerationLimit(BoundConstraint):
    """|qd - qd_prev| <= a_max dt per variable (:func:`acceleration_bounds`). Lowest precedence among the bounds:
    where it cannot be met together with the velocity and position limits the resolver keeps those
    (``docs/qp.md``). YAML section ``acceleration``: ``max`` (nv values > 0) [m/s^2, rad/s^2]."""

    kind = "acceleration"
    keys = ("max",)
    precedence = 30

    @classmethod
    def from_node(cls, node, robot, cols: slice, built: list) -> AccelerationLimit:
        node.check_keys(cls.keys)
        a_max = node.vector("max", robot.nv, quantity="acceleration")
        if np.any(a_max <= 0):
            raise node.error("max", f"expected acceleration limits > 0 [m/s^2, rad/s^2], got {a_max.tolist()}")
        return cls(robot, cols, a_max)

    def __init__(self, robot, cols: slice, a_max: np.ndarray, *, name: str = "acceleration"):
        self.name, self.cols = name, cols
        a = np.asarray(a_max, dtype=float)
        if a.shape != (robot.nv,) or np.any(a <= 0):
            raise InputError(f"constraint {name}: a_max needs {robot.nv} positive values, got {a.tolist()}")
        self.a_max = a[cols].copy()
        self._lo = np.zeros_like(self.a_max)
        self._hi = np.zeros_like(self.a_max)

    def bounds(self, ctx: TickContext) -> Bounds:
        return acceleration_bounds(ctx.qd_prev[self.cols], self.a_max, ctx.dt, self._lo, self._hi)
