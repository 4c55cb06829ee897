"""Quaternion DMP: a 6D demo is reproduced (orientation error < 1 degree, unit norm), phase shared with the
position part, online goal change."""

import numpy as np
from scipy.spatial.transform import Rotation, Slerp

from wbqp.dmp import PoseDMP, QuaternionDMP
from wbqp.dmp.quaternion import quat_conjugate, quat_exp, quat_log, quat_multiply

S = np.linspace(0.0, 1.0, 150)
MJ = 10 * S**3 - 15 * S**4 + 6 * S**5


def pose_demo():
    rotvec = np.stack((0.8 * np.sin(2 * MJ), 0.5 * MJ**2, 1.2 * MJ - 0.3 * np.sin(3 * MJ)), axis=1)
    q = Rotation.from_rotvec(rotvec).as_quat()
    q[::2] *= -1  # the demo's sign flips must not matter (q and -q are the same orientation)
    p = np.stack((0.5 + 0.1 * MJ, -0.2 + 0.4 * MJ, 0.1 + 0.1 * np.sin(np.pi * MJ)), axis=1)
    return p, q


def angle_between(a, b):
    return np.linalg.norm(quat_log(quat_multiply(a, quat_conjugate(b))), axis=-1)


def test_log_exp_round_trip():
    rng = np.random.default_rng(0)
    r = rng.uniform(-1.5, 1.5, (50, 3))
    np.testing.assert_allclose(quat_log(quat_exp(r)), r, atol=1e-12)
    q = Rotation.from_rotvec(r).as_quat()
    np.testing.assert_allclose(quat_exp(r), q, atol=1e-12)
    product = (Rotation.from_quat(q[:5]) * Rotation.from_quat(q[5:10])).as_quat()
    np.testing.assert_allclose(angle_between(quat_multiply(q[:5], q[5:10]), product), 0.0, atol=1e-7)


def test_pose_dmp_reproduces_6d_demo():
    p, q = pose_demo()
    dmp = PoseDMP(n_bfs=300, dt=0.002).fit(p, q, dt=0.01)
    roll = dmp.rollout()
    truth = Slerp(S, Rotation.from_quat(q))(np.clip(roll.t, 0, 1)).as_quat()
    err = np.degrees(angle_between(roll.q, truth))
    assert err.max() < 1.0
    assert np.abs(np.linalg.norm(roll.q, axis=1) - 1).max() < 1e-12
    assert np.degrees(angle_between(roll.q[-1], q[-1])) < 0.5
    assert roll.y.shape == (roll.t.size, 3) and roll.q.shape == (roll.t.size, 4)


def test_orientation_reaches_a_new_goal_and_online_step_matches():
    p, q = pose_demo()
    dmp = PoseDMP(n_bfs=50, dt=0.005, formulation="robust").fit(p, q, dt=0.01)
    q_goal = Rotation.from_rotvec([0.3, -0.4, 0.2]).as_quat()
    roll = dmp.rollout(q_goal=q_goal, duration=1.5)
    assert np.degrees(angle_between(roll.q[-1], q_goal)) < 0.5
    dmp.reset(q_goal=q_goal)
    qs = np.array([dmp.step()[2] for _ in range(roll.t.size)])
    np.testing.assert_allclose(np.abs(np.sum(qs * roll.q, axis=1)), 1.0, atol=1e-12)
    assert dmp.orientation.x == dmp.position.x  # one shared phase


def test_error_coupling_slows_both_parts_together():
    p, q = pose_demo()
    dmp = PoseDMP(n_bfs=50, dt=0.01).fit(p, q, dt=0.01)
    free = QuaternionDMP(n_bfs=50, dt=0.01).fit(q, dt=0.01)
    dmp.reset()
    free.reset()
    for _ in range(30):
        dmp.step(error=1.0)
        free.step()
    assert dmp.orientation.x == dmp.position.x > free.x
    assert angle_between(dmp.orientation.q, q[0]) < angle_between(free.q, q[0])


def test_pose_dmp_with_exact_integrator_shares_the_exact_phase():
    p, q = pose_demo()
    dmp = PoseDMP(n_bfs=100, dt=0.01, formulation="robust", integrator="exact").fit(p, q, dt=0.01)
    roll = dmp.rollout(tau=10.0, duration=1.5)  # Euler would diverge here (alpha_y tau dt = 2.5)
    assert np.abs(roll.y[-1] - p[-1]).max() < 1e-3
    assert np.degrees(angle_between(roll.q[-1], q[-1])) < 1.0
    assert np.abs(np.linalg.norm(roll.q, axis=1) - 1).max() < 1e-12
    dmp.reset()
    steps = [dmp.step(tau=10.0) for _ in range(roll.t.size)]
    np.testing.assert_allclose(np.array([s[0] for s in steps]), roll.y, atol=1e-7)
    np.testing.assert_allclose(angle_between(np.array([s[2] for s in steps]), roll.q), 0.0, atol=1e-7)
