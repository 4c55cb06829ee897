"""Rigid-pose arithmetic for the recorder: quaternions are (x, y, z, w), positions in metres.

A pose ``T_a_b`` is the pose of frame ``b`` expressed in frame ``a``: a point ``p_b`` maps to
``p_a = R_a_b p_b + t_a_b``. Arrays of poses are stacked along the first axis (positions n x 3,
quaternions n x 4) and every function here is vectorised over that axis.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.spatial.transform import Rotation, Slerp


@dataclass(frozen=True)
class Pose:
    """One rigid pose: ``position`` (3,) [m] and unit ``quaternion`` (4,) (x, y, z, w)."""

    position: np.ndarray
    quaternion: np.ndarray

    @property
    def rotation(self) -> np.ndarray:
        """The 3 x 3 rotation matrix."""
        return Rotation.from_quat(self.quaternion).as_matrix()

    @staticmethod
    def identity() -> Pose:
        return Pose(np.zeros(3), np.array([0.0, 0.0, 0.0, 1.0]))

    def inverse(self) -> Pose:
        """``T^-1``: R^T, -R^T t."""
        rot = Rotation.from_quat(self.quaternion).inv()
        return Pose(-rot.apply(self.position), rot.as_quat())


def compose(a: Pose, positions: np.ndarray, quaternions: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Left-multiply n poses by ``a``: ``T_out = T_a T_i``, i.e. p = R_a p_i + t_a, R = R_a R_i.

    ``positions`` is n x 3 [m], ``quaternions`` n x 4 (x, y, z, w); returns the composed arrays (hemisphere
    of each quaternion made continuous along the sequence).
    """
    rot_a = Rotation.from_quat(a.quaternion)
    pos = rot_a.apply(np.asarray(positions, dtype=float).reshape(-1, 3)) + a.position
    quat = (rot_a * Rotation.from_quat(np.asarray(quaternions, dtype=float).reshape(-1, 4))).as_quat()
    return pos, continuous_quaternions(quat)


def continuous_quaternions(quaternions: np.ndarray) -> np.ndarray:
    """Flip signs so that consecutive quaternions have a non-negative dot product (q and -q are one rotation)."""
    q = np.array(quaternions, dtype=float).reshape(-1, 4)
    if len(q) == 0:
        return q
    if q[0, 3] < 0:
        q[0] = -q[0]
    dots = np.einsum("ij,ij->i", q[1:], q[:-1])
    signs = np.cumprod(np.where(dots < 0, -1.0, 1.0))
    q[1:] *= signs[:, None]
    return q


def rotation_angle_between(q1: np.ndarray, q2: np.ndarray) -> np.ndarray:
    """Angle [rad] of the relative rotation between quaternion arrays: theta = 2 acos(|q1 . q2|)."""
    a = np.asarray(q1, dtype=float).reshape(-1, 4)
    b = np.asarray(q2, dtype=float).reshape(-1, 4)
    a = a / np.linalg.norm(a, axis=1, keepdims=True)
    b = b / np.linalg.norm(b, axis=1, keepdims=True)
    dot = np.clip(np.abs(np.einsum("ij,ij->i", a, b)), 0.0, 1.0)
    return 2.0 * np.arccos(dot)


def interpolate_poses(t_known: np.ndarray, positions: np.ndarray, quaternions: np.ndarray,
                      t_query: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Poses at ``t_query`` from samples at increasing ``t_known`` [s]: positions linearly, orientations by slerp.

    Position: p(t) = p_i + (t - t_i) / (t_{i+1} - t_i) (p_{i+1} - p_i).
    Orientation: q(t) = slerp(q_i, q_{i+1}, (t - t_i) / (t_{i+1} - t_i)). ``t_query`` must lie in
    [t_known[0], t_known[-1]].
    """
    t_known = np.asarray(t_known, dtype=float)
    t_query = np.asarray(t_query, dtype=float)
    pos = np.column_stack([np.interp(t_query, t_known, positions[:, k]) for k in range(3)])
    if len(t_known) == 1:
        return pos, np.repeat(np.asarray(quaternions, dtype=float).reshape(1, 4), len(t_query), axis=0)
    slerp = Slerp(t_known, Rotation.from_quat(quaternions))
    return pos, continuous_quaternions(slerp(t_query).as_quat())


def rvec_to_quaternion(rvecs: np.ndarray) -> np.ndarray:
    """OpenCV rotation vectors (n x 3, axis * angle) to quaternions (n x 4, x y z w)."""
    return Rotation.from_rotvec(np.asarray(rvecs, dtype=float).reshape(-1, 3)).as_quat()
