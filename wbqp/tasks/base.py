"""Protocols of the task-priority QP (SPEC 5) and their named results.

A **task** says, for the current tick, its weighted residual rows::

    cost_k = || W_k (J_k qd - v_k) ||^2 = || A qd - b ||^2,   A = W_k J_k (m x n),  b = W_k v_k (m,)

(:class:`Objective`). A **constraint** says either simple bounds ``lower <= qd <= upper`` (:class:`Bounds`) or
inequality rows ``G qd <= h`` (:class:`Inequality`). ``qd`` is the QP variable: the public joint velocities
[xdot, ydot, yawdot, arm...] (base in world axes), restricted to the columns ``cols`` of the resolver (all joints,
or the arm joints alone when the base is locked). Units: qd in m/s and rad/s; a task's rows are in its own
velocity units times its weight.

Results are views into buffers owned by the task (reused every tick): copy them to keep them past the tick.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import NamedTuple, Protocol, runtime_checkable

import numpy as np

from wbqp.control.interface import ResolverInput


class Objective(NamedTuple):
    """Weighted residual rows of a task: cost = ||A qd - b||^2 (A (m, n), b (m,))."""

    A: np.ndarray
    b: np.ndarray


class Bounds(NamedTuple):
    """Simple bounds lower <= qd <= upper (both (n,); -inf / +inf for none)."""

    lower: np.ndarray
    upper: np.ndarray


class Inequality(NamedTuple):
    """Inequality rows G qd <= h (G (r, n), h (r,)); r may be 0."""

    G: np.ndarray
    h: np.ndarray


@dataclass
class TickContext:
    """What tasks and constraints read at one tick. ``robot.update(q)`` has been called for ``q``.

    Attributes:
        robot: the :class:`~wbqp.robots.RobotModel`.
        q: believed configuration (nq,), public layout.
        dt: control period [s].
        inp: the resolver input of this tick (twist, reference pose, obstacle points, previous command).
    """

    robot: object
    q: np.ndarray
    dt: float
    inp: ResolverInput


@runtime_checkable
class Task(Protocol):
    """A weighted least-squares task at a priority level (0 = highest)."""

    name: str
    priority: int

    def objective(self, ctx: TickContext) -> Objective:
        """The task's weighted rows (A, b) at this tick."""


@runtime_checkable
class BoundConstraint(Protocol):
    """A hard constraint given as simple bounds on qd."""

    name: str

    def bounds(self, ctx: TickContext) -> Bounds:
        """(lower, upper) at this tick."""


@runtime_checkable
class RowConstraint(Protocol):
    """A hard constraint given as inequality rows G qd <= h."""

    name: str
    max_rows: int

    def inequality(self, ctx: TickContext) -> Inequality:
        """(G, h) at this tick, at most ``max_rows`` rows."""


def variable_columns(nv: int, base_locked: bool) -> slice:
    """The columns of the public qd that are QP variables: all ``nv``, or the arm (3..nv) with the base locked."""
    return slice(3, nv) if base_locked else slice(0, nv)
