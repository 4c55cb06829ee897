"""Joint and base velocity limits (SPEC 5)."""

from __future__ import annotations

import math

import numpy as np

from wbqp.jit import kernel
from wbqp.tasks.base import BoundConstraint, Bounds, Inequality, RowConstraint, TickContext, n_columns


class JointVelocityLimit(BoundConstraint):
    """|qd_j| <= scale v_max_j for every variable whose limit is not expressed elsewhere: the arm joints and the base
    yaw rate (bounds). With ``base_axes`` the base translation limits are rows in base axes
    (:class:`BaseVelocityLimit`) and only yaw is bounded here; otherwise |xdot|, |ydot| are bounded in world axes.

    YAML section ``velocity`` (always present; ``velocity: {}`` = the defaults): ``scale`` (<= 1: more would
    switch the robot's limit off), ``base_axes``, ``relaxable`` (of the base rows; default false)."""

    kind = "velocity"
    keys = ("scale", "base_axes", "relaxable")
    precedence = 10

    @classmethod
    def from_node(cls, node, robot, cols: slice, built: list) -> list:
        node.check_keys(cls.keys)
        base_axes = node.boolean("base_axes", True)
        scale = node.number("scale", 1.0, max=1.0, quantity="ratio")
        out: list = [cls(robot, cols, scale=scale, base_axes=base_axes)]
        if (cols.start or 0) == 0 and base_axes:
            out.append(BaseVelocityLimit(robot, cols, scale=scale,
                                         relaxable=node.boolean("relaxable", BaseVelocityLimit.relaxable)))
        return out

    def __init__(self, robot, cols: slice, *, scale: float = 1.0, base_axes: bool = True,
                 name: str = "joint_velocity"):
        self.name = name
        vmax = scale * robot.v_max[cols]
        if (cols.start or 0) == 0 and base_axes:
            vmax = vmax.copy()
            vmax[:2] = np.inf
        self._lo = -vmax
        self._hi = vmax.copy()
        self._bounds = Bounds(self._lo, self._hi)  # the pair bounds() returns (renewed by bind_bounds)

    def bounds(self, ctx: TickContext) -> Bounds:
        return self._bounds


@kernel
def base_velocity_into(yaw: float, vx_max: float, vy_max: float, G: np.ndarray, h: np.ndarray) -> None:
    """The rows of :func:`base_velocity_rows` into ``G`` (4, n), ``h`` (4,) (the other columns of ``G`` set to 0)."""
    c, s = math.cos(yaw), math.sin(yaw)
    for i in range(4):
        for j in range(2, G.shape[1]):
            G[i, j] = 0.0
    G[0, 0], G[0, 1], G[1, 0], G[1, 1] = c, s, -c, -s
    G[2, 0], G[2, 1], G[3, 0], G[3, 1] = -s, c, s, -c
    h[0] = vx_max
    h[1] = vx_max
    h[2] = vy_max
    h[3] = vy_max


def base_velocity_rows(yaw: float, vx_max: float, vy_max: float, G: np.ndarray, h: np.ndarray) -> Inequality:
    """Base translation limits in ``base_link`` axes as rows on the world-axis velocity (xdot, ydot):
    |c xdot + s ydot| <= vx_max, |-s xdot + c ydot| <= vy_max, c = cos(yaw), s = sin(yaw) (what a base driver and the
    simulator saturate). Writes the 4 rows into columns 0, 1 of ``G`` (4, n) and into ``h`` (4,)."""
    base_velocity_into(yaw, vx_max, vy_max, G, h)
    return Inequality(G, h)


class BaseVelocityLimit(RowConstraint):
    """Base translation limits in base axes (:func:`base_velocity_rows`), scaled by ``scale`` (made by the
    ``velocity`` section, :class:`JointVelocityLimit`)."""

    max_rows = 4
    precedence = 10

    def __init__(self, robot, cols: slice, *, scale: float = 1.0, relaxable: bool = False,
                 name: str = "base_velocity"):
        self.name, self.relaxable = name, bool(relaxable)
        n = n_columns(robot, cols)
        self.vx_max, self.vy_max = scale * robot.v_max[0], scale * robot.v_max[1]
        self._G = np.zeros((4, n))
        self._h = np.zeros(4)
        self._rows = Inequality(self._G, self._h)

    def inequality(self, ctx: TickContext) -> Inequality:
        base_velocity_into(float(ctx.q[2]), self.vx_max, self.vy_max, self._G, self._h)
        return self._rows

    def rows_into(self, ctx: TickContext, G: np.ndarray, h: np.ndarray) -> int:
        base_velocity_into(float(ctx.q[2]), self.vx_max, self.vy_max, G, h)
        return 4
