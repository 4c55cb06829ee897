"""Shared fixtures of the recorder tests: the example camera and board models."""

from __future__ import annotations

import pytest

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

