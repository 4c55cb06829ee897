"""Limits as velocity bounds and rows (SPEC 5)."""

from __future__ import annotations

import numpy as np
import pytest

from wbqp.control.interface import ResolverInput, base_twist_in_base_axes
from wbqp.control.qp.problem import intersect_bounds
from wbqp.robots import load_robot
from wbqp.tasks import (
    AccelerationLimit,
    BaseVelocityLimit,
    JointPositionLimit,
    JointVelocityLimit,
    TickContext,
)
from wbqp.tasks.velocity_limit import base_velocity_rows


@pytest.fixture(scope="module")
def youbot():
    return load_robot("youbot")


def _ctx(robot, q, qd_prev=None, dt=0.01):
    inp = ResolverInput(0.0, dt, q, np.zeros(robot.nv) if qd_prev is None else qd_prev, np.zeros(6), np.zeros(3),
                        np.eye(3))
    return TickContext(robot, inp)


def test_position_limit_bounds(youbot):
    q = youbot.neutral()
    lo, hi = JointPositionLimit(youbot, slice(0, youbot.nv), gain=0.5).bounds(_ctx(youbot, q, dt=0.02))
    np.testing.assert_allclose(lo[3:], (youbot.q_lower[3:] - q[3:]) / 0.02 * 0.5)
    np.testing.assert_allclose(hi[3:], (youbot.q_upper[3:] - q[3:]) / 0.02 * 0.5)
    assert np.all(np.isinf(lo[:3])) and np.all(np.isinf(hi[:3]))


def test_velocity_limits_and_base_rows(youbot):
    lo, hi = JointVelocityLimit(youbot, slice(0, youbot.nv)).bounds(_ctx(youbot, youbot.neutral()))
    np.testing.assert_allclose(lo, -hi)
    np.testing.assert_allclose(hi[2:], youbot.v_max[2:])
    assert np.all(np.isinf(hi[:2]))  # translation limits are rows in base axes
    rng = np.random.default_rng(0)
    lim = BaseVelocityLimit(youbot, slice(0, youbot.nv))
    for _ in range(50):
        q = youbot.random_configuration(rng)
        G, h = lim.inequality(_ctx(youbot, q))
        qd = rng.uniform(-1, 1, youbot.nv)
        vb = base_twist_in_base_axes(q, qd)
        inside = np.all(np.abs(vb[:2]) <= youbot.v_max[:2])
        assert inside == bool(np.all(G @ qd <= h))
    G, h = base_velocity_rows(0.0, 1.0, 2.0, np.zeros((4, 3)), np.zeros(4))
    np.testing.assert_allclose(G[:, :2], [[1, 0], [-1, 0], [0, 1], [0, -1]])
    np.testing.assert_allclose(h, [1, 1, 2, 2])


def test_acceleration_bounds(youbot):
    a = np.full(youbot.nv, 2.0)
    prev = np.linspace(-0.5, 0.5, youbot.nv)
    lo, hi = AccelerationLimit(youbot, slice(0, youbot.nv), a).bounds(_ctx(youbot, youbot.neutral(), prev, 0.01))
    np.testing.assert_allclose(lo, prev - 0.02)
    np.testing.assert_allclose(hi, prev + 0.02)
    with pytest.raises(Exception, match="positive"):
        AccelerationLimit(youbot, slice(0, youbot.nv), -a)


def test_bounds_intersection_by_precedence():
    lo, hi = np.array([-1.0, -1.0, -1.0]), np.array([1.0, 1.0, 1.0])
    conflict = intersect_bounds(lo, hi, np.array([-0.5, 2.0, -3.0]), np.array([0.5, 3.0, -2.0]))
    assert conflict
    np.testing.assert_allclose(lo, [-0.5, 1.0, -1.0])
    np.testing.assert_allclose(hi, [0.5, 1.0, -1.0])
    assert not intersect_bounds(lo, hi, np.full(3, -np.inf), np.full(3, np.inf))


def test_the_base_velocity_kernel_is_its_reference():
    from wbqp.jit import reference
    from wbqp.tasks.velocity_limit import base_velocity_into

    for yaw in np.linspace(-4.0, 4.0, 17):
        out = []
        for fn in (base_velocity_into, reference(base_velocity_into)):
            G, h = np.zeros((4, 5)), np.zeros(4)
            fn(float(yaw), 0.8, 0.6, G, h)
            out.append((G, h))
        np.testing.assert_allclose(out[0][0], out[1][0], rtol=0, atol=1e-15)
        np.testing.assert_array_equal(out[0][1], [0.8, 0.8, 0.6, 0.6])
        c, s = np.cos(yaw), np.sin(yaw)
        np.testing.assert_allclose(out[0][0][:, :2], [[c, s], [-c, -s], [-s, c], [s, -c]], rtol=0, atol=1e-15)
