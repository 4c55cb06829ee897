"""Joint position limits as velocity bounds (SPEC 5)."""

from __future__ import annotations

import numpy as np

from wbqp.jit import kernel
from wbqp.tasks.base import BoundConstraint, Bounds, TickContext


def position_limit_bounds(q: np.ndarray, q_min: np.ndarray, q_max: np.ndarray, dt: float, gain: float,
                          lower: np.ndarray, upper: np.ndarray) -> Bounds:
    """(q_min - q) / dt * gain <= qd <= (q_max - q) / dt * gain, into ``lower``/``upper`` (inf for unbounded
    joints). ``gain`` in (0, 1]: the fraction of the remaining range that one tick may use."""
    k = gain / dt
    np.subtract(q_min, q, out=lower)
    lower *= k
    np.subtract(q_max, q, out=upper)
    upper *= k
    return Bounds(lower, upper)


class JointPositionLimit(BoundConstraint):
    """Position limits of the arm joints (base positions are unbounded) as velocity bounds
    (:func:`position_limit_bounds`). A joint found outside its limits (sensor noise) gets a bound that pushes it
    back inside; the resolver intersects it with the velocity limit (see ``docs/qp.md``, fallbacks).
    YAML section ``joint_position`` (present by default; ``false`` switches it off): ``gain`` in [0, 1]."""

    kind = "joint_position"
    keys = ("gain",)
    precedence = 20

    @classmethod
    def from_node(cls, node, robot, cols: slice, built: list) -> JointPositionLimit:
        node.check_keys(cls.keys)
        return cls(robot, cols, gain=node.number("gain", 0.5, max=1, quantity="ratio"))

    def __init__(self, robot, cols: slice, *, gain: float = 0.5, name: str = "joint_position"):
        self.name, self.gain = name, float(gain)
        self.cols = cols
        self.q_min = robot.q_lower[cols].copy()
        self.q_max = robot.q_upper[cols].copy()
        n = self.q_min.shape[0]
        self._lo = np.zeros(n)
        self._hi = np.zeros(n)
        self._bounds = Bounds(self._lo, self._hi)  # the pair bounds() returns (renewed by bind_bounds)

    def bounds(self, ctx: TickContext) -> Bounds:
        position_bounds(ctx.q, self.cols.start or 0, self.q_min, self.q_max, self.gain / ctx.dt, self._lo, self._hi)
        return self._bounds


@kernel
def position_bounds(q: np.ndarray, c0: int, q_min: np.ndarray, q_max: np.ndarray, k: float, lower: np.ndarray,
                    upper: np.ndarray) -> None:
    """:func:`position_limit_bounds` with k = gain / dt for the variables c0.. of the public q."""
    for j in range(lower.shape[0]):
        lower[j] = (q_min[j] - q[c0 + j]) * k
        upper[j] = (q_max[j] - q[c0 + j]) * k
