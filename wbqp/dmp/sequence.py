"""Sequencing of discrete primitives with continuous position and velocity (SPEC 2.2)."""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from wbqp.dmp.discrete import DiscreteDMP, Rollout
from wbqp.errors import InputError


def rollout_sequence(primitives: Sequence[DiscreteDMP], goals: Sequence | None = None, tau: float = 1.0,
                     dt: float | None = None, y0: np.ndarray | Sequence | None = None,
                     duration: float = 1.0) -> Rollout:
    """Roll out ``primitives`` one after the other: primitive k+1 starts at the last position AND velocity of
    primitive k (no position or velocity jump at a junction), its times continuing after k's.

    ``goals[k]`` is primitive k's goal (None: its learned goal); ``y0`` the first start (None: learned).
    All primitives must have the same number of dofs; ``dt`` defaults to each primitive's own; ``duration`` is each
    part's rollout duration (:meth:`DiscreteDMP.rollout`).
    """
    if not primitives:
        raise InputError("rollout_sequence needs at least one primitive")
    goals = [None] * len(primitives) if goals is None else list(goals)
    if len(goals) != len(primitives):
        raise InputError(f"{len(goals)} goals for {len(primitives)} primitives")
    d = primitives[0].n_dofs
    parts: list[Rollout] = []
    start, velocity, t0 = y0, None, 0.0
    for dmp, goal in zip(primitives, goals, strict=True):
        if dmp.n_dofs != d:
            raise InputError(f"all primitives of a sequence must have {d} dofs, got {dmp.n_dofs}")
        part = dmp.rollout(y0=start, goal=goal, tau=tau, dt=dt, yd0=velocity, duration=duration)
        parts.append(Rollout(part.t + t0, part.y, part.yd, part.ydd))
        start, velocity, t0 = part.y[-1].copy(), part.yd[-1].copy(), t0 + part.t[-1]
    return Rollout(*(np.concatenate([getattr(p, f) for p in parts]) for f in Rollout._fields))
