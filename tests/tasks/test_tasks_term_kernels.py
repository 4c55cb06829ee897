"""The compiled kernels of the small terms (posture, manipulability, joint position and acceleration bounds) equal
their NumPy formulas (the functions the classes document) and their Python references."""

from __future__ import annotations

import math

import numpy as np
import pytest

from wbqp.jit import reference
from wbqp.robots import load_robot
from wbqp.tasks.acceleration_limit import acceleration_bounds, acceleration_braking_bounds, braking_speed
from wbqp.tasks.joint_position_limit import position_bounds, position_limit_bounds
from wbqp.tasks.manipulability_task import manipulability_gradient, manipulability_objective
from wbqp.tasks.posture_task import posture_rows

TOL = 1e-12


def _braking_numpy(qd_prev, q, a, q_min, q_max, mf, dt):
    """AccelerationLimit's bounds by the NumPy functions (its formula before the kernel)."""
    lo, hi = acceleration_bounds(qd_prev, a, dt, np.zeros_like(a), np.zeros_like(a))
    delta = a * (mf * dt * dt)
    with np.errstate(invalid="ignore"):
        v = braking_speed(q_max - q - delta, a, dt, np.zeros_like(a))
        hi = np.fmin(hi, v)
        v = braking_speed(q - q_min - delta, a, dt, np.zeros_like(a))
        lo = np.fmax(lo, -v)
    return lo, hi


@pytest.mark.parametrize("name", ["youbot", "hsr", "tiago"])
def test_the_bound_kernels_are_the_numpy_formulas(name):
    robot = load_robot(name)
    rng = np.random.default_rng(0)
    n = robot.nv
    a = rng.uniform(0.5, 8.0, n)
    q_min, q_max = robot.q_lower, robot.q_upper
    for c0 in (0, 3):
        for _ in range(50):
            q = robot.random_configuration(rng, margin=-0.05)  # inside and just outside the limits
            qd_prev = rng.uniform(-1.0, 1.0, n)
            expect = _braking_numpy(qd_prev[c0:], q[c0:], a[c0:], q_min[c0:], q_max[c0:], 1.25, 0.01)
            for fn in (acceleration_braking_bounds, reference(acceleration_braking_bounds)):
                lo, hi = np.zeros(n - c0), np.zeros(n - c0)
                fn(qd_prev, q, c0, a[c0:], q_min[c0:], q_max[c0:], 1.25, 0.01, lo, hi)
                np.testing.assert_allclose(lo, expect[0], rtol=0, atol=TOL)
                np.testing.assert_allclose(hi, expect[1], rtol=0, atol=TOL)
            e_lo, e_hi = position_limit_bounds(q[c0:], q_min[c0:], q_max[c0:], 0.01, 0.5, np.zeros(n - c0),
                                               np.zeros(n - c0))
            for fn in (position_bounds, reference(position_bounds)):
                lo, hi = np.zeros(n - c0), np.zeros(n - c0)
                fn(q, c0, q_min[c0:], q_max[c0:], 0.5 / 0.01, lo, hi)
                np.testing.assert_allclose(lo, e_lo, rtol=0, atol=TOL)
                np.testing.assert_allclose(hi, e_hi, rtol=0, atol=TOL)
    unbounded = np.array([-np.inf]), np.array([np.inf])
    lo, hi = np.zeros(1), np.zeros(1)
    acceleration_braking_bounds(np.array([0.2]), np.array([0.0]), 0, np.array([2.0]), *unbounded, 1.25, 0.01, lo, hi)
    assert lo[0] == pytest.approx(0.2 - 0.02, abs=TOL) and hi[0] == pytest.approx(0.2 + 0.02, abs=TOL)


def _manipulability_numeric(Jv):
    return math.sqrt(max(np.linalg.det(Jv @ Jv.T), 0.0))


@pytest.mark.parametrize("name", ["youbot", "hsr", "tiago"])
def test_the_manipulability_kernel_is_the_determinant_and_its_reference(name):
    robot = load_robot(name)
    rng = np.random.default_rng(1)
    fid = robot.frame_id(robot.tool_frame)
    n = robot.n_arm
    for _ in range(30):
        q = robot.random_configuration(rng)
        robot.update(q)
        J = robot.frame_jacobian_cached(fid)
        out = []
        for fn in (manipulability_gradient, reference(manipulability_gradient)):
            g = np.zeros(n)
            out.append((fn(J, 3, 1e-12, g), g))
        assert out[0][0] == pytest.approx(_manipulability_numeric(J[:3, 3:]), rel=1e-9, abs=1e-15)
        assert out[0][0] == pytest.approx(out[1][0], rel=1e-12, abs=1e-18)
        np.testing.assert_allclose(out[0][1], out[1][1], rtol=1e-10, atol=1e-16)
        A, b = np.zeros((2, 1, n + 3)), np.zeros((2, 1))
        for r, fn in enumerate((manipulability_objective, reference(manipulability_objective))):
            m = fn(J, 1e3, 2.0, 0.5, 3, np.zeros(n), A[r], b[r])  # m_min above every m: the row is on
            assert b[r, 0] == pytest.approx(2.0 * 0.5 * (1e3 - m), rel=1e-12)
        np.testing.assert_allclose(A[0], A[1], rtol=1e-10, atol=1e-16)
        np.testing.assert_allclose(A[0, 0, 3:], 2.0 * out[0][1], rtol=1e-12, atol=1e-18)
        assert not A[0, 0, :3].any()
        manipulability_objective(J, 0.0, 2.0, 0.5, 3, np.zeros(n), A[0], b[0])  # m_min 0: no row
        assert not A[0].any() and b[0, 0] == 0.0


def test_the_posture_kernel_is_the_weighted_error():
    rng = np.random.default_rng(2)
    target, q, wg = rng.standard_normal(5), rng.standard_normal(8), rng.uniform(0.0, 1.0, 5)
    for fn in (posture_rows, reference(posture_rows)):
        b = np.zeros(5)
        fn(target, q, wg, b)
        np.testing.assert_allclose(b, wg * (target - q[3:]), rtol=0, atol=TOL)


@pytest.mark.parametrize("layout", ["C", "F"])
def test_the_frame_rows_kernel_is_the_weighted_jacobian(layout):
    """FrameTask's rows A = W J[:, cols], b = W v (pinocchio gives J in either layout)."""
    from wbqp.tasks.frame_task import weighted_rows

    rng = np.random.default_rng(12)
    W, v = rng.normal(size=(6, 6)), rng.normal(size=6)
    J = np.asarray(rng.normal(size=(6, 11)), order=layout)
    for c0 in (0, 3):
        n = 11 - c0
        for fn in (weighted_rows, reference(weighted_rows)):
            A, b = np.zeros((6, n)), np.zeros(6)
            fn(W, J, c0, v, A, b)
            np.testing.assert_allclose(A, W @ J[:, c0:], rtol=1e-12, atol=1e-12)
            np.testing.assert_allclose(b, W @ v, rtol=1e-12, atol=1e-12)
