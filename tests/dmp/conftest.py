"""Shared demos of the DMP tests (minimum-jerk timing, so that every demo starts and ends at rest)."""

import numpy as np
import pytest

S = np.linspace(0.0, 1.0, 100)
MJ = 10 * S**3 - 15 * S**4 + 6 * S**5


@pytest.fixture
def reach_demo():
    """3D reach whose z is constant (g == y0 in z: the no-take-off case)."""
    return np.stack((0.45 + 0.3 * MJ, -0.1 + 0.4 * MJ, np.full_like(S, 0.11)), axis=1)


@pytest.fixture
def parabola_demo():
    """Thesis parabola 3 shape: x bulges outwards by 0.1 m while going 0.446 -> 0.470."""
    return np.stack((0.446 + 0.024 * MJ + 0.4 * MJ * (1 - MJ), 0.23 - 0.207 * MJ, 0.063 + 0.011 * MJ), axis=1)


@pytest.fixture
def line_demo():
    """Monotone 2D motion from (0, 0) to (1, 0.5)."""
    return np.stack((MJ, 0.5 * MJ), axis=1)
