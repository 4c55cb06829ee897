"""The reference of one (primitive, goal) of an experiment: the demonstration synthesised (and recorded back, if
asked), learned as a DMP (or not) and rolled out to the goal, everything mapped from ``base_link`` at the start pose
to the world.

:func:`plan` is the one place an experiment's reference is made; the reference objects it builds
(:class:`~wbqp.control.reference.Plan`, :func:`~wbqp.control.reference.rolled_path`,
:func:`~wbqp.control.reference.world_plan`) are the control layer's (wbqp.control.reference).
"""

from __future__ import annotations

import dataclasses
from typing import TYPE_CHECKING

import numpy as np

from wbqp.control.reference import Plan, rolled_path, world_plan
from wbqp.errors import InputError

if TYPE_CHECKING:
    from wbqp.experiment.spec import Experiment


def plan(exp: Experiment, primitive: int = 0, goal: int = 0) -> Plan:
    """Synthesise the demo, learn it (or not) and roll it out to goal ``goal`` (0-based) of primitive ``primitive``;
    everything mapped to world."""
    from wbqp.dmp import rollout_sequence
    from wbqp.experiment.shapes import min_jerk_progress, shape_path, synthesize

    prim = exp.primitive(primitive)
    if not 0 <= goal < prim.goals.shape[0]:
        raise InputError(f"{exp.path}: primitive {prim.name} has goals 0..{prim.goals.shape[0] - 1}, got {goal}")
    p0_base, _ = exp.robot.frame_pose_in_base(exp.start_of(primitive))
    demo_t, demo = synthesize(prim.demo.shape)
    if prim.demo.recorded:
        demo_t, demo = recorded_demo(demo_t, demo, prim.demo.shape.seed)
    g_base = prim.goals[goal]
    dmp = None
    if prim.learn:
        pr = prim.dmp
        dmp = pr.fit(demo, demo_t)
        if prim.then is None:
            roll = dmp.rollout(y0=p0_base, goal=g_base, tau=pr.tau, duration=pr.duration)
        else:  # sequence: part 2 starts at the end position and velocity of part 1 (SPEC 2.2 sequencing)
            t2, demo2 = synthesize(prim.then.demo.shape)
            dmp2 = prim.then.dmp.fit(demo2, t2)
            roll = rollout_sequence([dmp, dmp2], [prim.via, g_base], tau=pr.tau, y0=p0_base, duration=pr.duration)
            demo = np.vstack([demo, demo2])
        t, path, vel = rolled_path(p0_base, roll)
    else:
        spec_goal = dataclasses.replace(prim.demo.shape, start=tuple(p0_base), end=tuple(g_base), shake=0.0)
        path = shape_path(spec_goal, min_jerk_progress(demo_t.shape[0]))
        t = demo_t
        vel = np.gradient(path, t, axis=0)
    return world_plan(exp.robot, exp.base, demo, t, path, vel, g_base, dmp, prim.dmp.as_dict())


#: recorded demonstrations of this process, by (seed, samples): recording takes seconds, every run reuses it
_RECORDED: dict[tuple[int, bytes], tuple[np.ndarray, np.ndarray]] = {}


def recorded_demo(t: np.ndarray, positions: np.ndarray, seed: int) -> tuple[np.ndarray, np.ndarray]:
    """``demo: {recorded: true}``: the synthesised path (``base_link``) rendered as a synthetic ArUco video and
    recorded back (wbqp.record.synthetic_demonstration: render -> detect -> PnP -> filter), so the demonstration
    carries the recorder's real errors. Deterministic for a seed; cached per process. Returns (timestamps, n x 3)."""
    import tempfile

    from wbqp.record import synthetic_demonstration

    key = (seed, np.ascontiguousarray(positions).tobytes() + np.ascontiguousarray(t).tobytes())
    if key not in _RECORDED:
        with tempfile.TemporaryDirectory(prefix="wbqp_demo_") as tmp:
            made = synthetic_demonstration(t, positions, tmp, seed=seed)
        _RECORDED[key] = (np.asarray(made.demo.timestamps, float), np.asarray(made.demo.positions, float)[:, :3])
    return _RECORDED[key]
