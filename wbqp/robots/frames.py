"""The planar base's frames: Rz(yaw), written once, and points between ``base_link`` and the world.

A mobile base at pose (x, y, yaw) carries ``base_link`` at (x, y, base_height), rotated by::

    Rz(yaw) = [[cos yaw, -sin yaw, 0],
               [sin yaw,  cos yaw, 0],
               [0,        0,       1]]

so that p_world = (x, y, base_height) + Rz(yaw) p_base (:func:`base_to_world`) and
p_base = Rz(yaw)^T (p_world - (x, y, base_height)) (:func:`world_to_base`).
"""

from __future__ import annotations

import math

import numpy as np

from wbqp.errors import InputError


def wrap_angle(a: float) -> float:
    """a wrapped to [-pi, pi) [rad]; an angle already in that range is returned as it is (not rounded by the
    wrapping's arithmetic: the scanner pose of a base yaw in range is bit for bit the sum yaw + dyaw)."""
    if -math.pi <= a < math.pi:
        return a
    return (a + math.pi) % (2.0 * math.pi) - math.pi


def yaw_matrix(yaw: float) -> np.ndarray:
    """Rz(yaw) (3, 3): the rotation about the world z axis by ``yaw`` [rad]."""
    c, s = np.cos(yaw), np.sin(yaw)
    return np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])


def _points(p: np.ndarray) -> np.ndarray:
    p = np.asarray(p, dtype=float)
    if p.shape[-1] != 3:
        raise InputError(f"expected points with 3 coordinates, got shape {p.shape}")
    return p


def base_to_world(robot, base: np.ndarray, p_base: np.ndarray) -> np.ndarray:
    """A point given in ``base_link`` of the robot at base pose ``base`` = (x, y, yaw) -> world [m]
    (p_w = (x, y, base_height) + Rz(yaw) p_b). Accepts (3,) or (N, 3)."""
    return _points(p_base) @ yaw_matrix(base[2]).T + np.array([base[0], base[1], robot.base_height])


def world_to_base(robot, base: np.ndarray, p_world: np.ndarray) -> np.ndarray:
    """Inverse of :func:`base_to_world`: p_b = Rz(yaw)^T (p_w - (x, y, base_height)). Accepts (3,) or (N, 3)."""
    return (_points(p_world) - np.array([base[0], base[1], robot.base_height])) @ yaw_matrix(base[2])


def pose_from_transform(p: np.ndarray, R: np.ndarray, tol: float = 1e-6) -> tuple[float, float, float, float]:
    """(x, y, z, yaw) of a scanner frame given its world position ``p`` (3,) and rotation ``R`` (3, 3).

    yaw = atan2(R[1, 0], R[0, 0]). The scan plane must be horizontal: raises ValueError when the frame's z axis
    deviates from the world's by more than ``tol`` (|1 - R[2, 2]| > tol).
    """
    if abs(1.0 - R[2, 2]) > tol:
        raise ValueError(f"the scanner frame is not horizontal (its z axis is {R[:, 2].tolist()})")
    return float(p[0]), float(p[1]), float(p[2]), float(np.arctan2(R[1, 0], R[0, 0]))
