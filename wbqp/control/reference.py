"""The reference an executor follows, world frame: :class:`Plan` (a planned path with its times and velocities, the
goal and the DMP), made from a DMP rollout (:func:`rolled_path`) given in ``base_link`` of the robot at a base pose
and mapped to the world (:func:`world_plan`); :class:`WorldDMP` steps a ``base_link`` DMP in world coordinates.

An experiment's reference is made by :func:`wbqp.experiment.plan.plan`; the ROS controller core maps its own
rollouts with :func:`rolled_path` and :func:`world_plan`.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np

from wbqp.robots.frames import base_to_world, yaw_matrix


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


class WorldDMP:
    """A base_link DMP stepped in world coordinates (the rigid start-base transform applied to y and yd); what
    :class:`~wbqp.control.executors.OnlineDMP` steps."""

    def __init__(self, dmp: Any, robot, base: np.ndarray):
        self.dmp, self.dt = dmp, dmp.dt
        self._R = yaw_matrix(base[2])
        self._o = np.array([base[0], base[1], robot.base_height])

    def reset(self, y0: np.ndarray, goal: np.ndarray) -> None:
        self.dmp.reset(y0=(y0 - self._o) @ self._R, goal=(goal - self._o) @ self._R)

    def step(self, tau: float, error: float):
        y, yd, ydd = self.dmp.step(tau=tau, error=error)
        return y @ self._R.T + self._o, yd @ self._R.T, ydd @ self._R.T
