"""The reference of one (primitive, goal): the demonstration synthesised (and recorded back, if asked), learned as a
DMP (or not) and rolled out to the goal, everything mapped from ``base_link`` at the start pose to the world.

:func:`plan` is the one place an experiment's reference is made; the ROS controller core maps its own rollouts with
:func:`rolled_path` and :func:`world_plan`.
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

import numpy as np

from wbqp.errors import InputError
from wbqp.robots.frames import base_to_world, yaw_matrix

if TYPE_CHECKING:
    from wbqp.experiment.spec import Experiment


@dataclass(frozen=True, eq=False)
class Plan:
    """The reference of one (primitive, goal), world frame: demo (K, 3), planned path (P, 3) with times (P,) [s] and
    velocities (P, 3) [m/s], the goal (3,), the fitted DMP (None with ``learn: false``) and its parameters."""

    demo: np.ndarray
    t: np.ndarray
    path: np.ndarray
    velocity: np.ndarray
    goal: np.ndarray
    dmp: Any
    dmp_params: dict[str, Any]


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


def rolled_path(p0_base: np.ndarray, roll) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """A DMP rollout as a planned path: (t (P,) [s], positions (P, 3), velocities (P, 3)) with the start
    ``p0_base`` at rest prepended (t = 0)."""
    return np.concatenate([[0.0], roll.t]), np.vstack([p0_base, roll.y]), np.vstack([np.zeros(3), roll.yd])


def world_plan(robot, base: np.ndarray, demo: np.ndarray, t: np.ndarray, path: np.ndarray, vel: np.ndarray,
               g_base: np.ndarray, dmp: Any, dmp_params: dict[str, Any]) -> Plan:
    """A plan given in ``base_link`` of the robot at base pose ``base`` (x, y, yaw) mapped to world."""
    R = yaw_matrix(base[2])
    return Plan(base_to_world(robot, base, demo), t, base_to_world(robot, base, path), vel @ R.T,
                base_to_world(robot, base, g_base), dmp, dict(dmp_params))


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


class WorldDMP:
    """A base_link DMP stepped in world coordinates (the rigid start-base transform applied to y and yd); what
    :class:`~wbqp.control.executor.OnlineDMP` steps."""

    def __init__(self, dmp: Any, robot, base: np.ndarray):
        self.dmp, self.dt = dmp, dmp.dt
        self._R = yaw_matrix(base[2])
        self._o = np.array([base[0], base[1], robot.base_height])

    def reset(self, y0: np.ndarray, goal: np.ndarray) -> None:
        self.dmp.reset(y0=(y0 - self._o) @ self._R, goal=(goal - self._o) @ self._R)

    def step(self, tau: float, error: float):
        y, yd, ydd = self.dmp.step(tau=tau, error=error)
        return y @ self._R.T + self._o, yd @ self._R.T, ydd @ self._R.T
