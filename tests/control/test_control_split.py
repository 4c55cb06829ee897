"""The linear split policy (SPEC 4.2): every branch, v_ee + v_b = v when not aborted, the front distance."""

from __future__ import annotations

import numpy as np
import pytest

from wbqp.control.baseline.split import (
    SplitParams,
    front_distance,
    manipulability_cap,
    obstacle_cap,
    split_velocity,
)

YB = SplitParams(s_low=0.01, s_high=0.085)
HSR = SplitParams(s_low=0.15, s_high=0.25, obstacles=True, d_low=0.05, d_high=0.15, abort_threshold=0.05)


def test_manipulability_cap_branches():
    assert manipulability_cap(0.2, 0.01, 0.085) == 1.0  # above s_h: arm only
    assert manipulability_cap(0.085, 0.01, 0.085) == pytest.approx(1.0)  # at s_h
    assert manipulability_cap(0.0475, 0.01, 0.085) == pytest.approx(0.5)  # between: linear
    assert manipulability_cap(0.005, 0.01, 0.085) == 0.0  # below s_l: base only


def test_obstacle_cap_branches():
    assert obstacle_cap(np.inf, 0.05, 0.15) == 1.0
    assert obstacle_cap(0.3, 0.05, 0.15) == 1.0
    assert obstacle_cap(0.10, 0.05, 0.15) == pytest.approx(0.5)
    assert obstacle_cap(0.02, 0.05, 0.15) == 0.0
    assert obstacle_cap(float("nan"), 0.05, 0.15) == 0.0


@pytest.mark.parametrize("s_min,arm", [(0.3, 1.0), (0.0475, 0.5), (0.001, 0.0)])
def test_split_without_obstacles(s_min, arm):
    v = np.array([0.03, -0.02, 0.01])
    sp = split_velocity(s_min, YB)
    assert not sp.aborted and np.isnan(sp.b_cap)
    assert sp.arm_share == pytest.approx(arm) and sp.base_share == pytest.approx(1.0 - arm)
    np.testing.assert_allclose(sp.arm_share * v + sp.base_share * v, v, atol=1e-15)


@pytest.mark.parametrize("s_min,d,m_cap,b_cap", [
    (0.3, np.inf, 1.0, 1.0),     # free space, arm fine: half and half (the thesis's formula)
    (0.3, 0.08, 1.0, 0.3),       # obstacle near: the base share shrinks
    (0.2, 0.10, 0.5, 0.5),       # both between
    (0.16, 0.06, 0.1, 0.1),      # both low but above the abort threshold
    (0.1, 0.3, 0.0, 1.0),        # arm singular, free space: base only
])
def test_split_with_obstacles_not_aborted(s_min, d, m_cap, b_cap):
    v = np.array([0.04, 0.01, -0.02])
    sp = split_velocity(s_min, HSR, d)
    assert not sp.aborted
    assert sp.m_cap == pytest.approx(m_cap) and sp.b_cap == pytest.approx(b_cap)
    assert sp.arm_share == pytest.approx(m_cap / (m_cap + b_cap))
    np.testing.assert_allclose(sp.arm_share * v + sp.base_share * v, v, atol=1e-15)


def test_obstacle_near_slows_the_base():
    far = split_velocity(0.3, HSR, 0.5)
    near = split_velocity(0.3, HSR, 0.07)
    assert near.base_share < far.base_share


@pytest.mark.parametrize("s_min,d", [(0.1, 0.02), (0.152, 0.053), (0.0, float("nan"))])
def test_split_aborts_below_threshold(s_min, d):
    sp = split_velocity(s_min, HSR, d)
    assert sp.m_cap + sp.b_cap < 0.05
    assert sp.aborted and sp.arm_share == 0.0 and sp.base_share == 0.0


def test_front_distance():
    angles = np.array([-1.2, -0.3, 0.0, 0.3, 1.2])
    ranges = np.array([0.5, 1.0, np.nan, 0.5, 0.2])
    assert front_distance(angles, ranges, 0.5) == pytest.approx(0.5 * np.cos(0.3))
    assert front_distance(angles, ranges, np.pi / 2) == pytest.approx(0.2 * np.cos(1.2))
    # corridor: the beams at +-1.2 rad hit 0.19 m and 0.47 m to the side; a 0.15 m corridor excludes them
    assert front_distance(angles, ranges, np.pi / 2, 0.15) == pytest.approx(0.5 * np.cos(0.3))
    assert front_distance(angles, np.full(5, np.nan), 1.0) == np.inf
    assert front_distance(np.zeros(0), np.zeros(0), 1.0) == np.inf
