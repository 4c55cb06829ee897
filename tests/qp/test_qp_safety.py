"""Issue 19, items 1-3: no obstacle point where the laser saw free space (the obstacle grid's clearing, issue 23), a
slack fallback that returns the feasible point when DAQP gives up on a relaxed problem, and obstacle rows never relaxed
past d = 0."""

from __future__ import annotations

import math

import numpy as np
import pytest
import yaml

from wbqp.control.interface import ResolverInput, Status
from wbqp.control.qp import default_config_path, load_qp, qp_from_mapping
from wbqp.control.qp.backends import DaqpDirect, SolveResult, installed_qpsolvers
from wbqp.sim import RobotScanner
from wbqp.tasks.base import TickContext
from wbqp.tasks.base_obstacle_damper import BaseObstacleDamper
from wbqp.world import Scene

DOORWAY = {"obstacles": [  # a 0.9 m doorway in a wall at x = 1.0, in a closed room
    {"type": "box", "name": "jamb_left", "center": [1.05, 1.45, 0.5], "size": [0.1, 2.0, 1.0]},
    {"type": "box", "name": "jamb_right", "center": [1.05, -1.45, 0.5], "size": [0.1, 2.0, 1.0]},
    {"type": "box", "name": "far", "center": [3.0, 0.0, 0.5], "size": [0.1, 6.0, 1.0]},
    {"type": "box", "name": "back", "center": [-2.0, 0.0, 0.5], "size": [0.1, 6.0, 1.0]},
    {"type": "box", "name": "left", "center": [0.5, 2.5, 0.5], "size": [5.0, 0.1, 1.0]},
    {"type": "box", "name": "right", "center": [0.5, -2.5, 0.5], "size": [5.0, 0.1, 1.0]}]}
MARGIN = 0.02  # [m] of the grid's clearing: a point closer than the beam's hit by more than this lies on the ray


def _scan_input(robot, scanner, q_true, q_believed, t=0.0):
    """The resolver input of one tick as the loop builds it: hits mapped through the believed scanner pose."""
    scan = scanner.scan(q_true)
    x, y, yaw = scanner.pose(q_believed)
    ok = ~np.isnan(scan.ranges)
    ang = scan.angles[ok] + yaw
    pts = np.column_stack((x + scan.ranges[ok] * np.cos(ang), y + scan.ranges[ok] * np.sin(ang)))
    return ResolverInput(t, 0.01, q_believed.copy(), np.zeros(robot.nv), np.zeros(6), np.zeros(3), np.eye(3),
                         obstacle_points=pts, scan_angles=scan.angles, scan_ranges=scan.ranges, scan_time=t)


def _on_seen_ray(points, pose, angles, ranges, margin=MARGIN):
    """Indices of the points that lie on a ray of the scan before its hit, checked against every beam: within half
    a beam spacing of the ray (perpendicular distance <= rho sin(inc / 2), in front) and nearer than the hit by
    more than margin (a no-return beam proves nothing)."""
    if points.shape[0] == 0:
        return []
    x, y, yaw = pose
    inc = (angles[-1] - angles[0]) / (len(angles) - 1)
    rel = points - (x, y)
    rho = np.hypot(rel[:, 0], rel[:, 1])[:, None]
    ux, uy = np.cos(angles + yaw)[None, :], np.sin(angles + yaw)[None, :]
    along = rel[:, :1] * ux + rel[:, 1:] * uy
    perp = np.abs(-rel[:, :1] * uy + rel[:, 1:] * ux)
    with np.errstate(invalid="ignore"):
        hit = (along > 0) & (perp <= rho * math.sin(inc / 2)) & (along < ranges[None, :] - margin)
    return np.flatnonzero(hit.any(axis=1)).tolist()


def _damper(robot, **kw):
    args = {"d_s": 0.05, "d_i": 0.3, "xi": 0.2, "sectors": 8, "decay": 10.0, "extrapolate": 0.8}
    args.update(kw)
    return BaseObstacleDamper(robot, slice(0, robot.nv), **args)


@pytest.fixture(scope="module")
def doorway_poses():
    """Poses in the doorway (deterministic), where the two hits at an edge of the youBot's view straddle a jamb (the
    old edge extrapolation drew a wall across the doorway from them)."""
    rng = np.random.default_rng(4)
    found = []
    for _ in range(4):
        q = np.zeros(3)
        q[:3] = [rng.uniform(0.5, 1.0), rng.uniform(-0.2, 0.2), rng.uniform(-0.6, 0.6)]
        found.append(q)
    return found


def test_no_remembered_point_on_a_ray_seen_free(robots, doorway_poses):
    """The damper's points (the obstacle grid's within reach: current hits and remembered ones; the extrapolated
    ones) after a drive through the doorway with odometry drift (the believed pose 4 cm off the truth, growing): none lies on a ray of
    the current scan before its hit, though the drift puts remembered hits there (the grid clears them)."""
    robot = robots["youbot"]
    scanner = RobotScanner(robot, Scene.from_dict(DOORWAY))
    checked = 0
    for base in doorway_poses:
        q_end = robot.neutral()
        q_end[:3] = base
        damper = _damper(robot)
        ctx = TickContext(robot, None)  # each tick's input by ctx.read
        for k in range(12):  # approach q_end from 0.3 m back, the belief drifting by up to 4 cm
            q_true = q_end.copy()
            q_true[0] -= 0.3 * (1.0 - k / 11)
            q_bel = q_true.copy()
            q_bel[1] += 0.04 * k / 11
            inp = _scan_input(robot, scanner, q_true, q_bel, t=0.01 * k)
            ctx.scan_reach = 3.0  # every remembered point near the doorway
            ctx.read(inp)
            damper.inequality(ctx)
        pts = damper.points
        bad = _on_seen_ray(pts, scanner.pose(q_bel), inp.scan_angles, inp.scan_ranges)
        assert not bad, pts[bad]
        cur = inp.obstacle_points[np.all(np.isfinite(inp.obstacle_points), axis=1)]
        current = np.any(np.all(np.abs(pts[:, None, :] - cur[None, :, :]) <= 1e-12, axis=2), axis=1)
        checked += int(np.count_nonzero(~current))
    assert checked > 0  # remembered points were there to be checked


def test_the_rear_stays_covered_in_a_corridor(robots):
    """Walls on both sides, seen only in front (the youBot's laser: +-90 deg), at the start (nothing remembered):
    the walls go on beside and behind the base as extrapolated points outside the view."""
    robot = robots["youbot"]
    scene = Scene.from_dict({"obstacles": [
        {"type": "box", "center": [0.0, 0.45, 0.3], "size": [8.0, 0.1, 0.6]},
        {"type": "box", "center": [0.0, -0.45, 0.3], "size": [8.0, 0.1, 0.6]}]})
    scanner = RobotScanner(robot, scene)
    q = robot.neutral()
    damper = _damper(robot, decay=0.0)
    inp = _scan_input(robot, scanner, q, q)
    damper.inequality(TickContext(robot, inp))
    behind = damper.points[damper.points[:, 0] < -0.1]
    assert behind.shape[0] >= 20
    assert np.all(np.abs(np.abs(behind[:, 1]) - 0.4) < 0.02)  # on the walls' faces
    assert _damper(robot, decay=0.0, extrapolate=0.0).inequality(TickContext(robot, inp)).G.shape[0] < \
        damper.inequality(TickContext(robot, inp)).G.shape[0]  # without it, fewer rows: the rear's are missing


class _GivesUpOnRelaxed(DaqpDirect):
    """DAQP that reports the relaxed level 1 of the slack fallback infeasible (as it did in issue 19's doorway
    runs while quadprog and OSQP solved it): every problem over the resolver's variables that is not its own
    buffers, once per tick."""

    def __init__(self, n):
        super().__init__()
        self.n, self.refused = n, 0

    def solve(self, qp):
        if qp.n == self.n and qp.stacked is None and self.refused == 0:
            self.refused += 1
            return SolveResult(np.zeros(qp.n), False)
        return super().solve(qp)


def _between_walls(robot, front_gap=0.01, rear_gap=0.01):
    hx = robot.footprint.size[0] / 2
    ys = np.linspace(-0.15, 0.15, 7)
    pts = np.r_[np.c_[np.full(7, hx + front_gap), ys], np.c_[np.full(7, -hx - rear_gap), ys]]
    return ResolverInput(0.0, 0.01, robot.neutral(), np.zeros(robot.nv), np.array([0.2, 0.0, 0.0, 0.0, 0.0, 0.0]),
                         np.zeros(3), np.eye(3), obstacle_points=pts)


def _youbot_qp_base_rows_only(robot):
    """The shipped youBot QP without its arm rows against the scan (the rows checked are the base dampers')."""
    data = yaml.safe_load(default_config_path("youbot").read_text())
    del data["constraints"]["arm_obstacles"]
    return qp_from_mapping(data, robot)


@pytest.mark.skipif("quadprog" not in installed_qpsolvers(), reason="quadprog not installed")
def test_fallback_returns_the_feasible_point_when_daqp_gives_up(robots):
    robot = robots["youbot"]
    ref = load_qp(default_config_path("youbot"), robot)
    out_ref = ref.solve(_between_walls(robot))
    assert "relaxed" in out_ref.reason
    res = load_qp(default_config_path("youbot"), robot)
    res.backend = _GivesUpOnRelaxed(res.n)
    out = res.solve(_between_walls(robot))
    assert res.backend.refused == 1
    assert out.status == Status.DEGRADED and "relaxed" in out.reason
    assert np.abs(out.qd - out_ref.qd).max() < 1e-6  # quadprog's solution of the relaxed QP = DAQP's own


def test_fallback_without_a_second_backend_returns_the_phase_one_point(robots):
    robot = robots["youbot"]
    res = load_qp(default_config_path("youbot"), robot)
    res.backend = _GivesUpOnRelaxed(res.n)
    res._second = "none"
    inp = _between_walls(robot)
    out = res.solve(inp)
    assert out.status == Status.DEGRADED and "first QP's point" in out.reason
    qp = res.last_qp
    assert np.all(out.qd >= qp.lb - 1e-9) and np.all(out.qd <= qp.ub + 1e-9)
    k = int(out.info["rows"])
    viol = qp.C[:k] @ out.qd - qp.cu[:k]
    assert np.all(viol[:4] <= 1e-9)  # the base velocity rows (not relaxable) hold
    assert np.all(viol <= out.info["slack"] + 1e-6)  # the obstacle rows within the relaxation


def test_relaxed_rows_never_let_the_base_past_d_zero(robots):
    """Three front sectors against one rear one, all 0.1 mm away: the smallest relaxation alone would back the
    base into the rear wall at ~0.02 m/s (0.2 mm in a tick); the cap keeps every row's approach <= d / dt."""
    robot = robots["youbot"]
    res = _youbot_qp_base_rows_only(robot)
    hx, hy = robot.footprint.size[0] / 2, robot.footprint.size[1] / 2
    gap = 1e-4
    front = [[hx + gap, 0.0], [hx + gap * 0.7, hy + gap * 0.7], [hx + gap * 0.7, -hy - gap * 0.7]]
    pts = np.array(front + [[-hx - gap, 0.0]])
    inp = ResolverInput(0.0, 0.01, robot.neutral(), np.zeros(robot.nv), np.array([0.2, 0.0, 0.0, 0.0, 0.0, 0.0]),
                        np.zeros(3), np.eye(3), obstacle_points=pts)
    res.reset(inp.q)
    out = res.solve(inp)
    assert out.status == Status.DEGRADED and "relaxed" in out.reason
    qp = res.last_qp
    k = int(out.info["rows"])
    d = 0.05 + qp.cu[4:k] * (0.3 - 0.05) / 0.2  # the damper rows' distances
    approach = qp.C[4:k] @ out.qd  # = -d' per row
    assert np.all(approach * 0.01 <= np.maximum(d, 0.0) + 1e-9), (approach, d)
