"""Infeasibility never escapes (SPEC 5): safe command and a status for the documented fallbacks."""

from __future__ import annotations

import numpy as np
import yaml

from wbqp.control.interface import ResolverInput, Status, base_twist_in_base_axes, safe_solve
from wbqp.control.qp import default_config_path, load_qp


def _inp(robot, q, twist, pts):
    return ResolverInput(0.0, 0.01, q, np.zeros(robot.nv), np.asarray(twist, float), np.zeros(3), np.eye(3),
                         obstacle_points=np.asarray(pts, float).reshape(-1, 2))


def _within_velocity_limits(robot, q, qd, tol=1e-7):
    vb = base_twist_in_base_axes(q, qd)
    return np.all(np.abs(vb) <= robot.v_max[:3] + tol) and np.all(np.abs(qd[3:]) <= robot.v_max[3:] + tol)


def test_start_inside_safety_distance_between_two_walls(robots):
    """Obstacles 1 cm in front and behind (inside d_s = 5 cm): the dampers ask to move away both ways ->
    slack, a degraded but safe command."""
    robot = robots["youbot"]
    res = load_qp(default_config_path("youbot"), robot)
    q = robot.neutral()
    hx = robot.footprint.size[0] / 2
    ys = np.linspace(-0.15, 0.15, 7)
    pts = np.r_[np.c_[np.full(7, hx + 0.01), ys], np.c_[np.full(7, -hx - 0.01), ys]]
    out, _ = safe_solve(res, _inp(robot, q, [0.2, 0, 0, 0, 0, 0], pts))
    assert out.status == Status.DEGRADED
    assert "slack" in out.reason and out.info["slack"] > 0
    assert np.all(np.isfinite(out.qd)) and _within_velocity_limits(robot, q, out.qd)
    assert abs(out.qd[0]) < 1e-3  # no push into either wall


def test_start_inside_safety_distance_moves_away(robots):
    robot = robots["hsr"]
    res = load_qp(default_config_path("hsr"), robot)
    q = robot.neutral()
    r = robot.footprint.radius
    pts = np.c_[np.full(5, r + 0.02), np.linspace(-0.05, 0.05, 5)]
    out, _ = safe_solve(res, _inp(robot, q, [0.2, 0, 0, 0, 0, 0], pts))
    assert out.status != Status.STOPPED
    assert out.qd[0] < 0.0  # backs away although the twist points at the obstacle


def test_joint_outside_its_limits(robots):
    """Encoder noise put joint 1 below its limit by more than one tick at v_max can undo: the bound collapses onto
    the velocity limit (moving back inside at full speed)."""
    robot = robots["youbot"]
    res = load_qp(default_config_path("youbot"), robot)
    q = robot.neutral()
    q[3] = robot.q_lower[3] - 0.2
    # one far scan point: an input without any scan is a scan fault (tests/control/test_fault_injection.py)
    out, _ = safe_solve(res, _inp(robot, q, [0.05, 0, 0, 0, 0, 0], [[3.0, 3.0]]))
    assert out.status == Status.DEGRADED and "limits conflict" in out.reason
    assert np.isclose(out.qd[3], robot.v_max[3])
    assert _within_velocity_limits(robot, q, out.qd)


def test_non_finite_input_is_stopped(robots):
    robot = robots["youbot"]
    res = load_qp(default_config_path("youbot"), robot)
    q = robot.neutral()
    out, _ = safe_solve(res, _inp(robot, q, [np.nan, 0, 0, 0, 0, 0], []))
    assert out.status == Status.STOPPED
    assert np.all(out.qd == 0.0)


def test_slack_relaxes_obstacle_rows_never_the_velocity_limits(robots, tmp_path):
    """A base inside the safety distance whose dampers (a stiff xi = 10 m/s) ask to back away faster than the base
    can go: the fallback relaxes the dampers only; the base velocity limits (rows in base axes) stay hard. (Points
    inside the footprint are the robot itself and make no row: test_tasks_base_obstacles.py.)"""
    robot = robots["hsr"]
    cfg = tmp_path / "qp_stiff.yaml"  # one tick from rest: no acceleration bound (it would cap the base at a dt)
    text = default_config_path("hsr").read_text().replace("xi: 0.15 ", "xi: 10.0 ")
    cfg.write_text(text.replace("  acceleration:\n    max:", "  acceleration_off:\n    max:"))
    data = yaml.safe_load(cfg.read_text())
    del data["constraints"]["acceleration_off"]
    cfg.write_text(yaml.safe_dump(data))
    res = load_qp(cfg, robot)
    q = robot.neutral()
    q[2] = 0.7  # rotated base: the limits are rows on the world-axis velocity
    c, s = np.cos(q[2]), np.sin(q[2])
    r = robot.footprint.radius + 0.01  # 1 cm outside the footprint, 4 cm inside d_s: h = 40 (0.01 - 0.05) m/s
    local = np.c_[np.full(5, r), np.linspace(-0.04, 0.04, 5)]
    pts = local @ np.array([[c, s], [-s, c]])
    out, _ = safe_solve(res, _inp(robot, q, [0.2 * c, 0.2 * s, 0, 0, 0, 0], pts))
    assert out.status == Status.DEGRADED and "slack" in out.reason
    assert _within_velocity_limits(robot, q, out.qd)
    vb = base_twist_in_base_axes(q, out.qd)
    assert vb[0] < -0.9 * robot.v_max[0]  # backs away at (nearly) full speed
