"""Shared helpers of the recorder tests: example camera/board models and board trajectories facing the camera."""

from __future__ import annotations

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from wbqp.record.models import BoardModel, CameraModel, data_path, load_board, load_camera


@pytest.fixture(scope="session")
def small_camera() -> CameraModel:
    """640 x 400 px, 30 fps, mild barrel distortion (fast tests)."""
    return load_camera(data_path("camera_640x400.yaml"))


@pytest.fixture(scope="session")
def hd_camera() -> CameraModel:
    """1280 x 800 px, 30 fps (the accuracy targets' camera)."""
    return load_camera(data_path("camera_1280x800.yaml"))


@pytest.fixture(scope="session")
def board() -> BoardModel:
    return load_board(data_path("board_4x5.yaml"))


def facing_poses(centres: np.ndarray, tilt_rotvecs: np.ndarray, board: BoardModel
                 ) -> tuple[np.ndarray, np.ndarray]:
    """Board poses in the camera frame whose board centre is at ``centres`` (n x 3) [m], the board facing the camera
    and tilted by ``tilt_rotvecs`` (n x 3, axis * angle [rad]). Returns (positions of the board origin, quaternions)."""
    rot = Rotation.from_rotvec(tilt_rotvecs)
    half = np.array([board.size[0] / 2, board.size[1] / 2, 0.0])
    return centres - rot.apply(half), rot.as_quat()


def sweep(n: int, fps: float, board: BoardModel, z: tuple[float, float] = (0.6, 1.0), tilt_deg: float = 30.0,
          lateral: float = 0.08) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """A smooth camera-frame trajectory of ``n`` frames: depth from z[0] to z[1], a lateral ellipse, a tilt
    turning about an in-plane axis with amplitude ``tilt_deg``. Returns (t, positions, quaternions)."""
    t = np.arange(n) / fps
    s = np.linspace(0.0, 1.0, n)
    depth = z[0] + (z[1] - z[0]) * s
    centres = np.column_stack([lateral * np.sin(2 * np.pi * s) * depth, 0.5 * lateral * np.cos(2 * np.pi * s) * depth,
                               depth])
    angle = np.deg2rad(tilt_deg) * np.sin(np.pi * s + 0.3)
    axis = np.column_stack([np.cos(2 * np.pi * s), np.sin(2 * np.pi * s), np.zeros(n)])
    pos, quat = facing_poses(centres, axis * angle[:, None], board)
    return t, pos, quat

