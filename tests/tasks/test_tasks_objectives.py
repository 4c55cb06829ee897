"""Task rows (SPEC 5): frame task with Wx, posture, base regularisation, base orientation, manipulability."""

from __future__ import annotations

import numpy as np
import pinocchio as pin
import pytest

from wbqp.control.interface import ResolverInput
from wbqp.robots import load_robot
from wbqp.robots.frames import wrap_angle
from wbqp.tasks import (
    BaseOrientationTask,
    BaseRegularizationTask,
    FrameTask,
    ManipulabilityTask,
    PostureTask,
    TickContext,
)
from wbqp.tasks.base import variable_columns
from wbqp.tasks.manipulability_task import manipulability_and_gradient
from wbqp.tasks.posture_task import posture_target


@pytest.fixture(scope="module")
def robots():
    return {n: load_robot(n) for n in ("youbot", "hsr")}


def _ctx(robot, q, twist=None, x_ref=None, R_ref=None):
    robot.update(q)
    inp = ResolverInput(0.0, 0.01, q, np.zeros(robot.nv), np.zeros(6) if twist is None else twist,
                        np.zeros(3) if x_ref is None else x_ref, np.eye(3) if R_ref is None else R_ref)
    return TickContext(robot, inp)


@pytest.mark.parametrize("locked", [False, True])
def test_frame_task_rows_are_weighted_jacobian_and_twist(robots, locked):
    robot = robots["youbot"]
    rng = np.random.default_rng(0)
    Wx = rng.standard_normal((6, 6))
    cols = variable_columns(robot.nv, locked)
    task = FrameTask(robot, cols, Wx, weight=2.0)
    q = robot.random_configuration(rng)
    tw = rng.standard_normal(6)
    A, b = task.objective(_ctx(robot, q, tw))
    J = robot.frame_jacobian(q)[:, cols]
    np.testing.assert_allclose(A, 2.0 * Wx @ J, atol=1e-12)
    np.testing.assert_allclose(b, 2.0 * Wx @ tw, atol=1e-12)


def test_frame_task_feedback_gain(robots):
    robot = robots["hsr"]
    rng = np.random.default_rng(1)
    q = robot.random_configuration(rng)
    x, R = robot.frame_pose(q)
    x_ref, R_ref = x + [0.1, -0.2, 0.05], pin.exp3(np.array([0.1, 0.0, -0.2])) @ R
    task = FrameTask(robot, slice(0, robot.nv), np.eye(6), gain=2.0)
    _, b = task.objective(_ctx(robot, q, np.zeros(6), x_ref, R_ref))
    np.testing.assert_allclose(b[:3], 2.0 * np.array([0.1, -0.2, 0.05]), atol=1e-12)
    np.testing.assert_allclose(b[3:], 2.0 * np.array([0.1, 0.0, -0.2]), atol=1e-9)


def test_posture_task_pulls_to_limits_midpoint(robots):
    robot = robots["youbot"]
    task = PostureTask(robot, slice(0, robot.nv), weight=0.5, gain=2.0)
    q = robot.neutral()
    A, b = task.objective(_ctx(robot, q))
    mid = 0.5 * (robot.q_lower[3:] + robot.q_upper[3:])
    np.testing.assert_allclose(task.q_target, mid)
    qd = np.linalg.lstsq(A, b, rcond=None)[0]
    np.testing.assert_allclose(qd[3:], 2.0 * (mid - q[3:]), atol=1e-12)
    assert np.allclose(A[:, :3], 0.0)
    np.testing.assert_allclose(posture_target(robot, "home"), robot.configurations["home"][3:])


def test_base_tasks(robots):
    robot = robots["hsr"]
    cols = slice(0, robot.nv)
    A, b = BaseRegularizationTask(robot, cols, weight=2.0, base_weights=[1, 1, 0.5]).objective(
        _ctx(robot, robot.neutral()))
    np.testing.assert_allclose(A[:, :3], np.diag([2.0, 2.0, 1.0]))
    assert np.all(b == 0)
    q = robot.neutral()
    q[:3] = [1.0, 1.0, 3.0]
    task = BaseOrientationTask(robot, cols, weight=1.0, gain=2.0)
    _, b = task.objective(_ctx(robot, q, x_ref=np.array([2.0, 2.0, 0.5])))
    assert np.isclose(b[0], 2.0 * wrap_angle(np.pi / 4 - 3.0))
    with pytest.raises(Exception, match="base is locked"):
        BaseRegularizationTask(robot, slice(3, robot.nv))


@pytest.mark.parametrize("name", ["youbot", "hsr"])
def test_manipulability_gradient_matches_finite_differences(robots, name):
    robot = robots[name]
    rng = np.random.default_rng(2)
    for _ in range(5):
        q = robot.random_configuration(rng, margin=0.1)
        J = robot.frame_jacobian(q)
        m, g = manipulability_and_gradient(J[:3, 3:], J[3:, 3:])

        def manip(qq):
            Jv = robot.frame_jacobian(qq)[:3, 3:]
            return np.sqrt(np.linalg.det(Jv @ Jv.T))

        h = 1e-6
        fd = np.array([(manip(q + h * e) - manip(q - h * e)) / (2 * h) for e in np.eye(robot.nv)[3:]])
        assert np.isclose(m, manip(q))
        np.testing.assert_allclose(g, fd, atol=1e-8)


def test_manipulability_task_active_only_below_threshold(robots):
    robot = robots["youbot"]
    task = ManipulabilityTask(robot, slice(0, robot.nv), m_min=1.0, gain=1.0)
    q = robot.random_configuration(np.random.default_rng(3), margin=0.2)
    A, b = task.objective(_ctx(robot, q))
    assert b[0] > 0 and np.any(A[0, 3:] != 0) and np.all(A[0, :3] == 0)
    task.m_min = 0.0
    A, b = task.objective(_ctx(robot, q))
    assert np.all(A == 0) and b[0] == 0


def test_a_weight_changed_between_ticks_changes_the_next_command(robots):
    """``task.weight = w`` on a live resolver's task takes effect at the next tick (the rows rebuilt by the
    setter): a heavier posture task pulls the arm towards its target faster for the same twist (its share of the
    frame task's null space), setting it back gives the first command again, and a bad weight is refused."""
    import yaml

    from wbqp.control.qp import default_config_path, qp_from_mapping

    robot = robots["youbot"]
    cfg = yaml.safe_load(default_config_path("youbot").read_text())
    # the weight alone: no acceleration bound (from qd_prev = 0 it caps every joint at a_max dt and hides the
    # posture's share) and no Levenberg-Marquardt term (its rho carries from one call to the next)
    del cfg["constraints"]["acceleration"]
    cfg["lm_damping"] = 0.0
    res = qp_from_mapping(cfg, robot)
    posture = next(t for t in res.tasks if t.kind == "posture")
    q = robot.neutral()
    q[3:] = [2.95, 1.0, -1.6, 2.2, 2.95]
    inp = ResolverInput(0.0, 0.01, q, np.zeros(robot.nv), np.array([0.05, 0.02, 0.0, 0.0, 0.0, 0.0]), np.zeros(3),
                        np.eye(3))
    spec = robot.scanner  # a scan of free space 2 m around (a scan is needed: no scan is a fault)
    inp.scan_angles = np.linspace(spec.angle_min, spec.angle_max, spec.beams)
    inp.scan_ranges = np.full(spec.beams, 2.0)
    res.reset(q)

    def approach() -> float:  # d/dt of ||q_arm - target||^2 / 2 under the command
        return float((q[3:] - posture.q_target) @ res.solve(inp).qd[3:])

    light = approach()
    posture.weight = 3.0
    heavy = approach()
    assert heavy < light - 1e-3
    posture.weight = 0.1
    assert approach() == pytest.approx(light, rel=1e-9, abs=1e-12)
    with pytest.raises(ValueError, match="weight"):
        posture.weight = -1.0


def test_the_context_takes_the_inputs_arrays_at_read(robots):
    """TickContext.read takes the input's arrays by reference (no copies) and clears scan_points; setting ``inp``
    takes them and keeps scan_points; an input without the scan's attributes reads as no points and no beams."""
    from types import SimpleNamespace

    robot = robots["youbot"]
    q = robot.neutral()
    a = ResolverInput(0.0, 0.01, q, np.zeros(robot.nv), np.arange(6.0), np.ones(3), np.eye(3),
                      obstacle_points=np.ones((4, 2)), scan_angles=np.zeros(5), scan_ranges=np.ones(5))
    ctx = TickContext(robot, None)
    assert ctx.q is None and ctx.inp is None
    ctx.read(a)
    for name in ("q", "twist", "x_ref", "R_ref", "qd_prev", "obstacle_points", "scan_angles", "scan_ranges"):
        assert getattr(ctx, name) is getattr(a, name), name
    assert ctx.dt == 0.01 and ctx.inp is a
    ctx.scan_points = np.zeros((1, 2))
    b = ResolverInput(0.0, 0.02, q.copy(), np.zeros(robot.nv), np.zeros(6), np.zeros(3), np.eye(3))
    ctx.inp = b  # setting it: b's arrays, the points of the tick kept
    assert ctx.q is b.q and ctx.dt == 0.02 and ctx.scan_points is not None and ctx.obstacle_points.shape == (0, 2)
    assert ctx.read(a).scan_points is None
    bare = SimpleNamespace(q=q, dt=0.01, twist=np.zeros(6), x_ref=np.zeros(3), R_ref=np.eye(3),
                           qd_prev=np.zeros(robot.nv))
    ctx.read(bare)
    assert ctx.obstacle_points.shape == (0, 2) and ctx.scan_angles.shape == (0,) and ctx.scan_ranges.shape == (0,)
    with pytest.raises(AttributeError):
        ctx.read(SimpleNamespace(q=q.copy()))  # the tick's own data are required, and nothing changed
    assert ctx.inp is bare and ctx.q is q
