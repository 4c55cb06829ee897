"""Mirror check (SPEC 5): base locked, one end-effector task with Wx, damping lambda, no active constraint ->
the QP solution equals the WDLS of SPEC 4.1 to 1e-8."""

from __future__ import annotations

import numpy as np
import pytest

from wbqp.control.baseline.wdls import wdls
from wbqp.control.interface import ResolverInput, Status
from wbqp.control.qp import qp_from_mapping


def _spd(rng, n):
    A = rng.standard_normal((n, n))
    return A @ A.T / n + 0.5 * np.eye(n)


@pytest.mark.parametrize("robot_name", ["youbot", "hsr"])
@pytest.mark.parametrize("weights", ["diagonal", "full"])
def test_qp_equals_wdls_with_base_locked(robot_name, weights):
    from wbqp.robots import load_robot

    robot = load_robot(robot_name)
    robot.v_max[:] *= 1e6  # no velocity limit active (a config's velocity.scale may not exceed 1)
    rng = np.random.default_rng(11)
    n = robot.n_arm
    if weights == "diagonal":
        Wx = np.diag([1.0, 1.0, 1.0, 0.0, 0.0, 0.0])
        Wq = np.diag(rng.uniform(0.5, 2.0, n))
    else:
        Wx = _spd(rng, 6)
        Wq = _spd(rng, n)
    lam = 0.05
    cfg = {"base": "locked", "damping": lam, "joint_weights": Wq.tolist(),
           "tasks": [{"type": "frame", "Wx": Wx.tolist()}],
           "constraints": {"velocity": {"scale": 1.0}, "joint_position": {"gain": 1.0}}}
    res = qp_from_mapping(cfg, robot)
    checked = 0
    for _ in range(60):
        q = robot.random_configuration(rng, margin=0.2)
        twist = rng.standard_normal(6) * 0.02
        out = res.solve(ResolverInput(0.0, 0.01, q, np.zeros(robot.nv), twist, np.zeros(3), np.eye(3)))
        qd_wdls, _ = wdls(robot.frame_jacobian(q)[:, 3:], twist, Wx, Wq, lam)
        assert out.status == Status.OK, out.reason  # nothing active: the mirror case
        assert np.all(out.qd[:3] == 0.0)
        np.testing.assert_allclose(out.qd[3:], qd_wdls, rtol=0, atol=1e-8)
        checked += 1
    assert checked == 60
