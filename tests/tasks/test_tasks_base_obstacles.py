"""Footprint distances and velocity-damper rows (SPEC 5); what the scan's REP 117 values clear in the damper's
obstacle grid, the rear of a front laser guarded by the grid's memory, the removed point-memory keys (issue 23), and
the robot seeing itself (issue 27; issue 26 item 9)."""

from __future__ import annotations

import math

import numpy as np
import pytest

from wbqp.config import Node
from wbqp.control.interface import ResolverInput
from wbqp.errors import ConfigError
from wbqp.robots import load_robot
from wbqp.robots.spec import Footprint
from wbqp.scan.beams import BeamGeometry
from wbqp.sim import RobotScanner
from wbqp.tasks.base import TickContext
from wbqp.tasks.base_obstacle_damper import REMOVED_KEYS, BaseObstacleDamper, damper_rows
from wbqp.world import Scene
from wbqp.world.footprint import footprint_distance, own_points, sector_points, sector_reduce

RECT = Footprint("rectangle", size=(0.6, 0.4), center=(0.05, 0.0))
CIRC = Footprint("circle", radius=0.25, center=(0.0, 0.02))


def _outline(fp, n=4000):
    if fp.kind == "circle":
        a = np.linspace(0, 2 * np.pi, n)
        return np.c_[np.cos(a), np.sin(a)] * fp.radius + fp.center
    c = fp.corners()
    t = np.linspace(0, 1, n // 4)[:, None]
    return np.concatenate([c[i] + t * (c[(i + 1) % 4] - c[i]) for i in range(4)])


@pytest.mark.parametrize("fp", [RECT, CIRC], ids=["rectangle", "circle"])
def test_footprint_distance_matches_sampled_outline(fp):
    rng = np.random.default_rng(0)
    pts = rng.uniform(-0.8, 0.8, (300, 2))
    d, c, n = footprint_distance(pts, fp)
    outline = _outline(fp)
    brute = np.min(np.hypot(*(pts[:, None, :] - outline[None]).transpose(2, 0, 1)), axis=1)
    np.testing.assert_allclose(np.abs(d), brute, atol=2e-3)
    np.testing.assert_allclose(np.hypot(n[:, 0], n[:, 1]), 1.0)
    outside = d > 0
    np.testing.assert_allclose(c[outside] + 0.0, pts[outside] + n[outside] * d[outside, None], atol=1e-12)


@pytest.mark.parametrize("fp", [RECT, CIRC], ids=["rectangle", "circle"])
def test_damper_row_is_the_distance_rate(fp):
    """n^T J_c qd equals the finite-difference rate of the footprint distance, base rotation included."""
    rng = np.random.default_rng(1)
    for _ in range(40):
        q = np.r_[rng.uniform(-1, 1, 2), rng.uniform(-np.pi, np.pi)]
        ang = rng.uniform(-np.pi, np.pi)
        p = q[:2] + (0.45 + 0.1 * rng.random()) * np.array([math.cos(ang), math.sin(ang)])
        G, h = np.zeros((8, 3)), np.zeros(8)
        (Gk, hk), dmin = damper_rows(q, p[None], fp, 0.05, 0.6, 0.2, 8, G, h)
        assert Gk.shape[0] == 1
        qd = rng.standard_normal(3)

        def dist(qq, p=p):
            c, s = math.cos(qq[2]), math.sin(qq[2])
            rel = p - qq[:2]
            pb = np.array([[c * rel[0] + s * rel[1], -s * rel[0] + c * rel[1]]])
            return footprint_distance(pb, fp)[0][0]

        eps = 1e-6
        rate = (dist(q + eps * qd) - dist(q - eps * qd)) / (2 * eps)
        assert np.isclose(-Gk[0] @ qd, rate, atol=1e-6)
        assert np.isclose(dmin, dist(q))
        assert np.isclose(hk[0], 0.2 * (dmin - 0.05) / (0.6 - 0.05))


def test_sectors_keep_the_closest_point_of_each():
    pts = np.array([[1.0, 0.0], [2.0, 0.1], [0.0, 1.0], [0.1, 3.0], [-1.0, -0.1]])
    d = np.hypot(pts[:, 0], pts[:, 1])
    keep = sector_reduce(pts, d, np.zeros(2), 4)
    assert sorted(keep.tolist()) == [0, 2, 4]


def test_side_wall_keeps_front_and_rear_corner_rows():
    wall = np.c_[np.linspace(-0.6, 0.6, 61), np.full(61, 0.35)]  # parallel to the long side, 15 cm away
    G, h = np.zeros((8, 3)), np.zeros(8)
    (Gk, _), _ = damper_rows(np.zeros(3), wall, Footprint("rectangle", size=(0.6, 0.4)), 0.05, 0.3, 0.2, 8, G, h)
    assert Gk.shape[0] == 4  # front corner, the two sectors of the side, rear corner
    yaw_coeff = Gk[:, 2]
    assert yaw_coeff.max() > 0 > yaw_coeff.min()  # turning either way is limited by one of the corners


def _sort_by_sector(points, center, sectors):
    """The reference reduction: per sector (by bearing from ``center``), the index of the smallest distance."""
    ang = np.arctan2(points[:, 1] - center[1], points[:, 0] - center[0])
    return np.minimum(((ang + math.pi) * sectors / (2 * math.pi)).astype(int), sectors - 1)


@pytest.mark.parametrize("fp", [RECT, CIRC], ids=["rectangle", "circle"])
def test_reduced_points_give_the_same_rows(fp):
    """sector_points then damper_rows(reduce=False) gives the rows of damper_rows on the whole scan, and the
    vectorised sector_reduce keeps the closest point of each sector (brute force per sector)."""
    rng = np.random.default_rng(4)
    for _ in range(50):
        q = np.r_[rng.uniform(-1, 1, 2), rng.uniform(-math.pi, math.pi)]
        ang = np.sort(rng.uniform(-math.pi, math.pi, 300))
        rad = rng.uniform(0.3, 1.2, 300)
        pts = q[:2] + np.c_[np.cos(ang), np.sin(ang)] * rad[:, None]
        G1, h1, G2, h2 = np.zeros((8, 5)), np.zeros(8), np.zeros((8, 5)), np.zeros(8)
        (Ga, ha), da = damper_rows(q, pts, fp, 0.05, 0.5, 0.2, 8, G1, h1)
        red = sector_points(q, pts, fp, 0.5, 8)
        (Gb, hb), db = damper_rows(q, red, fp, 0.05, 0.5, 0.2, 8, G2, h2, reduce=False)
        assert red.shape[0] == Ga.shape[0] > 0
        np.testing.assert_allclose(Gb, Ga, atol=1e-12)
        np.testing.assert_allclose(hb, ha, atol=1e-12)
        assert db <= da + 1e-12
        d = rng.uniform(0, 1, 300)
        keep = sector_reduce(pts, d, np.zeros(2), 8, limit=0.6)
        sec = _sort_by_sector(pts, np.zeros(2), 8)
        expect = [np.flatnonzero(sec == k)[np.argmin(d[sec == k])] for k in range(8) if np.any(sec == k)]
        expect = [i for i in expect if d[i] < 0.6]
        assert keep.tolist() == expect


@pytest.mark.parametrize("fp", [RECT, CIRC], ids=["rectangle", "circle"])
def test_few_reduced_points_give_the_rows_of_the_equations(fp):
    """damper_rows(reduce=False) on at most ``sectors`` points (computed in floats, or by the general code when a point
    is inside the footprint) gives G = [-(R n)^T, n_x c_y - n_y c_x], h = xi (d - d_s)/(d_i - d_s) for the points
    within d_i and the smallest distance of all, from footprint_distance in base_link."""
    rng = np.random.default_rng(9)
    d_s, d_i, xi = 0.05, 0.5, 0.2
    for trial in range(200):
        q = np.r_[rng.uniform(-1, 1, 2), rng.uniform(-math.pi, math.pi)]
        k = int(rng.integers(0, 9))
        ang = rng.uniform(-math.pi, math.pi, k)
        rad = rng.uniform(0.0 if trial % 10 == 0 else 0.3, 1.2, k)
        pb = np.c_[np.cos(ang), np.sin(ang)] * rad[:, None]
        c, s = math.cos(q[2]), math.sin(q[2])
        R = np.array([[c, -s], [s, c]])
        pts = q[:2] + pb @ R.T
        base_col = 2 * (trial % 2)
        G, h = np.zeros((8, 3 + base_col)), np.zeros(8)
        (Gk, hk), dmin = damper_rows(q, pts, fp, d_s, d_i, xi, 8, G, h, base_col=base_col, reduce=False)
        d, cb, nb = footprint_distance(pb, fp)
        near = d < d_i
        assert dmin == pytest.approx(d.min() if k else math.inf, abs=1e-12)
        assert Gk.shape[0] == int(near.sum())
        n, cn = nb[near], cb[near]
        np.testing.assert_allclose(Gk[:, base_col:base_col + 2], -(n @ R.T), atol=1e-12)
        np.testing.assert_allclose(Gk[:, base_col + 2], n[:, 0] * cn[:, 1] - n[:, 1] * cn[:, 0], atol=1e-12)
        np.testing.assert_allclose(hk, xi * (d[near] - d_s) / (d_i - d_s), atol=1e-12)
        assert not np.any(Gk[:, :base_col])


@pytest.mark.parametrize("fp", [RECT, CIRC], ids=["rectangle", "circle"])
@pytest.mark.parametrize("xi", [0.2, 50.0, 1e6])
def test_no_damper_gain_lets_one_tick_cross_the_safety_distance(fp, xi):
    """The damper's gain is capped at 1 / dt: the fastest approach its row allows, held for one tick, ends at or
    outside d_s whatever xi (issue 12: a large xi overshot depending on dt)."""
    d_s, d_i = 0.05, 0.3
    rng = np.random.default_rng(3)
    for dt in (0.002, 0.01, 0.05):
        for _ in range(50):
            q = np.array([*rng.uniform(-1, 1, 2), rng.uniform(-np.pi, np.pi)])
            ang = rng.uniform(-np.pi, np.pi)
            p = q[:2] + (0.45 + rng.uniform(0.0, 0.2)) * np.array([np.cos(ang), np.sin(ang)])
            G, h = np.zeros((8, 3)), np.zeros(8)
            (Gk, hk), d0 = damper_rows(q, p[None], fp, d_s, d_i, xi, 8, G, h, dt=dt)
            if hk.shape[0] == 0:
                continue
            v = -Gk[0] / np.dot(Gk[0], Gk[0]) * (-hk[0])  # on the row's boundary, towards the point
            q1 = q + v * dt
            c, s = np.cos(q1[2]), np.sin(q1[2])
            d1 = footprint_distance(((p - q1[:2]) @ np.array([[c, -s], [s, c]]))[None], fp)[0][0]
            assert d1 >= d_s - 0.02  # exact to first order; the base rotation adds a few mm at most
            assert hk[0] <= (d0 - d_s) / dt + 1e-12


def _input(q, angles, ranges, t):
    from wbqp.control.interface import ResolverInput

    return ResolverInput(t, 0.01, q.copy(), np.zeros(q.shape[0]), np.zeros(6), np.zeros(3), np.eye(3),
                         scan_angles=angles, scan_ranges=ranges, scan_time=t)


def test_what_each_rep117_value_clears():
    """A wall 0.5 m ahead remembered by the damper's grid, then each beam's REP 117 value: a hit beyond it (1 m)
    clears the remembered point, +inf (no return within range_max) only with ``clear_no_return``, NaN (invalid) and
    -inf (blocked at the window) never."""
    robot = load_robot("hsr")
    angles = robot.scanner.angles()
    n = angles.shape[0]
    q = robot.neutral()
    q[:3] = 0.0
    quarter = n // 4
    for clear_no_return, expect in ((False, [True, False, False, False]), (True, [True, True, False, False])):
        damper = BaseObstacleDamper(robot, slice(0, robot.nv), clear_no_return=clear_no_return)
        ctx = TickContext(robot, None)
        dx, dy, _ = damper.offset
        wall = np.where(np.abs(angles) < 1.2, 0.5 / np.cos(np.clip(angles, -1.2, 1.2)), np.inf)  # x = dx + 0.5
        damper.inequality(ctx.read(_input(q, angles, wall, 0.0)))
        later = np.empty(n)
        parts = [slice(0, quarter), slice(quarter, 2 * quarter), slice(2 * quarter, 3 * quarter), slice(3 * quarter, n)]
        for part, value in zip(parts, (1.0 / np.cos(np.clip(angles, -1.2, 1.2)), np.inf, np.nan, -np.inf)):
            later[part] = value[part] if isinstance(value, np.ndarray) else value
        later[np.abs(angles) >= 1.2] = np.inf
        damper.inequality(ctx.read(_input(q, angles, later, 0.1)))
        kept = damper.grid.points()
        on_wall = np.isclose(kept[:, 0], dx + 0.5, atol=1e-9)
        bearing = np.arctan2(kept[on_wall, 1] - dy, kept[on_wall, 0] - dx)
        for part, cleared in zip(parts, expect):
            lo, hi = angles[part][0], angles[part][-1]
            inside = (bearing > lo + 0.01) & (bearing < hi - 0.01) & (np.abs(bearing) < 1.19)
            seen = np.any((angles[part] > lo + 0.01) & (np.abs(angles[part]) < 1.19))
            if seen:
                assert (not inside.any()) == cleared, (clear_no_return, lo, hi, inside.sum())


def test_the_grid_guards_the_rear_of_a_front_laser():
    """The youBot (+-90 degree front laser) drives 0.8 m along a wall 0.15 m beside its footprint: the current scan
    no longer sees the wall beside the rear, the grid still does: a row at the rear corner. With ``decay`` 0 (the
    current scan only) that row is missing."""
    robot = load_robot("youbot")
    hy = robot.footprint.size[1] / 2
    hx = robot.footprint.size[0] / 2
    scene = Scene.from_dict({"obstacles": [{"type": "box", "center": [0.0, hy + 0.15 + 0.05, 0.3],
                                            "size": [6.0, 0.1, 0.6]}]})
    scanner = RobotScanner(robot, scene)
    rear = {}
    for decay in (10.0, 0.0):
        damper = BaseObstacleDamper(robot, slice(0, robot.nv), decay=decay)
        ctx = TickContext(robot, None)
        q = robot.neutral()
        q[:3] = 0.0
        for k in range(81):
            q[0] = 0.01 * k
            scan = scanner.scan(q)
            damper.inequality(ctx.read(_input(q, scan.angles, scan.ranges, 0.01 * k)))
        pb = damper.points - q[:2]
        rear[decay] = np.any((pb[:, 0] < -hx + 0.05) & (np.abs(pb[:, 1] - (hy + 0.15)) < 0.01))
        if decay > 0.0:
            d, _, _ = footprint_distance(pb, robot.footprint)
            assert np.isclose(d.min(), 0.15, atol=0.005)  # the wall itself, not a point nearer
    assert rear == {10.0: True, 0.0: False}


@pytest.mark.parametrize("key", sorted(REMOVED_KEYS))
def test_a_removed_point_memory_key_names_what_replaced_it(key):
    robot = load_robot("youbot")
    with pytest.raises(ConfigError, match=f"base_obstacles.{key}'.*removed \\(issue 23\\)"):
        BaseObstacleDamper.from_node(Node({key: 1}, "qp.yaml", "constraints.base_obstacles"), robot,
                                     slice(0, robot.nv), [])


def test_the_robot_seeing_itself():
    """HSR: its laser sits 62 mm inside its footprint, more than range_min, so a -inf beam is the robot itself (no
    obstacle place, NaN); a hit inside the footprint is its own (a cable, a bumper). youBot: its laser stands
    15 mm ahead of its footprint, so a -inf beam's obstacle can be at the window itself (range 0)."""
    hsr, youbot = BeamGeometry(load_robot("hsr")), BeamGeometry(load_robot("youbot"))
    assert np.all(np.isnan(hsr.t_block)) and np.all(youbot.t_block == 0.0)
    ranges = np.full(hsr.beams, np.inf)
    back = int(np.argmin(np.abs(hsr.u[:, 0] + 0.5)))  # a beam pointing back-sideways, into the footprint
    ranges[back] = 0.2
    ranges[hsr.beams // 2] = 1.0  # straight ahead: a real obstacle
    own = hsr.own(ranges)
    assert np.flatnonzero(own).tolist() == [back]
    eff = hsr.effective(ranges)
    assert math.isnan(eff[back]) and eff[hsr.beams // 2] == 1.0
    q = np.array([1.0, 2.0, 0.7])
    fp = load_robot("hsr").footprint
    pts = q[:2] + np.array([[0.1, 0.0], [0.5, 0.0]]) @ np.array([[math.cos(0.7), math.sin(0.7)],
                                                                [-math.sin(0.7), math.cos(0.7)]])
    assert own_points(q, pts, fp).tolist() == [True, False]
    yr = np.full(youbot.beams, np.inf)
    yr[0] = -np.inf
    assert youbot.blocked_points(yr, np.zeros(3)).tolist() == [[0.3, 0.0]]  # the laser's own position


@pytest.mark.parametrize("name", ["youbot", "hsr", "tiago"])
def test_own_beams_by_interval_are_the_hits_inside_the_footprint(name):
    """BeamGeometry.own (each beam's open interval inside the convex footprint) finds exactly the beams whose hit
    has a negative footprint distance, on random ranges (away from the boundary by 1e-9 m)."""
    geom = BeamGeometry(load_robot(name))
    rng = np.random.default_rng(2)
    for _ in range(20):
        r = rng.uniform(0.0, 0.8, geom.beams)
        r[rng.random(geom.beams) < 0.1] = np.nan
        hits = geom.origin + np.nan_to_num(r)[:, None] * geom.u
        d = footprint_distance(hits, geom.footprint)[0]
        clear = np.abs(d) > 1e-9
        expect = np.isfinite(r) & (d < 0.0)
        assert np.array_equal(geom.own(r)[clear], expect[clear])
    assert not geom.own(np.full(geom.beams, np.inf)).any() and not geom.own(np.full(geom.beams, -np.inf)).any()


def test_the_row_kernels_equal_their_python_reference():
    from wbqp.jit import reference
    from wbqp.tasks.base_obstacle_damper import _SCRATCH, sector_rows
    from wbqp.world.footprint import footprint_params, point_footprint

    rng = np.random.default_rng(5)
    for fp in (RECT, CIRC):
        params = footprint_params(fp)
        for _ in range(30):
            p = rng.uniform(-0.6, 0.6, 2)
            assert reference(point_footprint)(p[0], p[1], *params) == pytest.approx(point_footprint(p[0], p[1], *params),
                                                                                   abs=1e-15)
            pts = rng.uniform(-1.0, 1.0, (100, 2))
            q = rng.uniform(-0.2, 0.2, 3)
            out = []
            for fn in (sector_rows, reference(sector_rows)):
                G, h = np.zeros((8, 4)), np.zeros(8)
                k, dmin = fn(pts, q[0], q[1], q[2], *params, 1.0, 0.05, 0.3, 0.8, 8, True, 1, G, h, _SCRATCH)
                out.append((k, dmin, G[:k].copy(), h[:k].copy()))
            assert out[0][0] == out[1][0] and out[0][1] == pytest.approx(out[1][1], abs=1e-15)
            np.testing.assert_allclose(out[0][2], out[1][2], atol=1e-15)
            np.testing.assert_allclose(out[0][3], out[1][3], atol=1e-15)


def _tick_from_pieces(d: BaseObstacleDamper, q: np.ndarray, ranges: np.ndarray, stamp: float, reach: float,
                      near_only: bool, dt: float):
    """The oracle of scan_tick: the damper's scan tick as it was written before it (issue 25), from the public
    pieces (the grid's update and query, the own beams, the beams' points, the blocked places, the edge points,
    damper_rows), with numpy masks and np.concatenate: (points, rows G, h, d_min, own beams)."""
    from wbqp.scan.edges import edge_points
    from wbqp.scan.polar import beams_to_points, compose
    from wbqp.tasks.base_obstacle_damper import EDGE_GAP, EDGE_STEP, SEEN_MARGIN
    from wbqp.world.footprint import footprint_params

    own = d.beams.own(ranges)
    if math.isfinite(stamp):
        assert d.grid.update(stamp, q[:3], ranges) == ""
    spec = d.grid
    pose = compose(q, d.offset)
    hits, beam = np.zeros((ranges.shape[0], 2)), np.zeros(ranges.shape[0], np.int64)
    k = beams_to_points(ranges, spec._cos, spec._sin, spec.range_min, spec.range_max, *pose, hits, beam)
    hits = hits[:k][~own[beam[:k]]]
    rel = hits - q[:2]
    near = hits[np.einsum("ij,ij->i", rel, rel) < reach * reach] if near_only else hits
    parts = [d.grid.points_within(q[:2], reach).copy(), near, d.beams.blocked_points(ranges, q)]
    if d.extrapolate > 0.0:
        buf = np.zeros((200, 2))
        m = edge_points(hits, d.extrapolate, EDGE_STEP, EDGE_GAP, q[0], q[1], q[2], *footprint_params(d.footprint),
                        *pose, spec._a0, spec._inc, ranges, spec.range_max, SEEN_MARGIN, buf)
        parts.append(buf[:m])
    pts = np.concatenate(parts)
    G, h = np.zeros((d.max_rows, 3)), np.zeros(d.max_rows)
    (Gk, hk), d_min = damper_rows(q, pts, d.footprint, d.d_s, d.d_i, d.xi, d.max_rows, G, h, dt=dt)
    return pts, Gk.copy(), hk.copy(), d_min, int(np.count_nonzero(own))


@pytest.mark.parametrize("name", ["youbot", "hsr"])
def test_the_scan_tick_is_the_tick_of_its_pieces_compiled_and_reference(name):
    """The damper's fused scan tick (scan_tick, compiled and its Python reference) against the tick assembled from
    its pieces (the oracle above, on a second damper fed the same scans): the same points in the same order, rows,
    smallest distance and own beams, within 1e-12, along a path beside a wall and a pillar, with -inf, NaN and
    own-hit beams, scans presented twice (the grid not updated) and an arm reading the points (a reach)."""
    from wbqp.jit import reference
    from wbqp.tasks import base_obstacle_damper as bod

    robot = load_robot(name)
    scene = Scene.from_dict({"obstacles": [
        {"type": "box", "center": [0.0, 0.55, 0.3], "size": [6.0, 0.1, 0.6]},
        {"type": "cylinder", "center": [0.9, -0.45, 0.5], "radius": 0.1, "height": 1.0}]})
    scanner = RobotScanner(robot, scene)
    dampers = [BaseObstacleDamper(robot, slice(0, robot.nv), extrapolate=0.8) for _ in range(3)]
    kernels = (bod.scan_tick, reference(bod.scan_tick))
    rng = np.random.default_rng(6)
    geom = dampers[0].beams
    inside = np.flatnonzero(geom.t_in + 0.01 < geom.t_out)
    q = robot.neutral()
    stamp = 0.0
    for k in range(40):
        q[:3] = (0.02 * k, 0.1 * math.sin(0.2 * k), 0.05 * k)
        scan = scanner.scan(q)
        ranges = scan.ranges.copy()
        ranges[rng.random(ranges.shape[0]) < 0.05] = np.nan
        ranges[rng.random(ranges.shape[0]) < 0.03] = -np.inf
        if inside.shape[0]:  # a hit on the robot itself (the youBot's laser, ahead of its footprint, sees none)
            ranges[inside[0]] = 0.5 * (geom.t_in[inside[0]] + geom.t_out[inside[0]])
        if k % 4 != 3:
            stamp = 0.01 * k  # else the same scan again: the grid is not updated
        reach = 1.5 if k % 2 else 0.0
        results = []
        for d, fn in zip(dampers[:2], kernels):
            bod.scan_tick = fn
            try:
                ctx = TickContext(robot, _input(q, scan.angles, ranges, 0.01 * k))
                ctx.inp.scan_time = stamp
                ctx.scan_reach = reach
                G, h = d.inequality(ctx)
            finally:
                bod.scan_tick = kernels[0]
            results.append((d.points.copy(), G[:, :3].copy(), h.copy(), d.d_min, d.own_count))
        fresh = stamp != getattr(dampers[2], "_oracle_stamp", math.nan)
        dampers[2]._oracle_stamp = stamp
        oracle = _tick_from_pieces(dampers[2], q, ranges, stamp if fresh else math.nan,
                                   max(dampers[2]._reach, reach), reach > 0.0, 0.01)
        for got in results:
            assert got[0].shape == oracle[0].shape and got[1].shape == oracle[1].shape
            np.testing.assert_allclose(got[0], oracle[0], rtol=0, atol=1e-12)
            np.testing.assert_allclose(got[1], oracle[1], rtol=0, atol=1e-12)
            np.testing.assert_allclose(got[2], oracle[2], rtol=0, atol=1e-12)
            assert got[3] == pytest.approx(oracle[3], abs=1e-12) and got[4] == oracle[4] == min(1, inside.shape[0])
    assert dampers[0].grid.count == dampers[2].grid.count > 0


@pytest.mark.parametrize("name", ["youbot", "hsr"])
@pytest.mark.parametrize("reduce", [True, False])
def test_the_points_tick_is_own_points_then_damper_rows(name, reduce):
    """The damper's tick on obstacle points given without ranges (points_tick, one compiled call) against its pieces
    as they were written before it (issue 25): own_points left out, then damper_rows on the rest; compiled and
    reference, with points inside the footprint or not, up to 300 points (the reach cut above 64)."""
    from wbqp.jit import reference
    from wbqp.tasks.base_obstacle_damper import points_tick

    robot = load_robot(name)
    d = BaseObstacleDamper.from_node(Node({"d_s": 0.05, "d_i": 0.6, "xi": 0.3, "sectors": 8, "reduce": reduce},
                                          None), robot, slice(0, robot.nv), [])
    rng = np.random.default_rng(31)
    seen_own = seen_none = 0
    for trial in range(40):
        n = int(rng.choice([0, 3, 8, 70, 300]))
        q = np.r_[rng.uniform(-1, 1, 2), rng.uniform(-np.pi, np.pi), np.zeros(robot.nv - 3)]
        pts = q[:2] + rng.uniform(-1.2, 1.2, (n, 2))
        if trial % 3 == 0:
            pts = pts[~own_points(q, pts, robot.footprint)] if n else pts  # none inside
        own = own_points(q, pts, robot.footprint) if n else np.zeros(0, bool)
        seen_own += bool(own.any())
        seen_none += not own.any()
        G0, h0 = np.zeros((8, robot.nv)), np.zeros(8)
        (Gw, hw), dw = damper_rows(q, pts[~own], robot.footprint, 0.05, 0.6, 0.3, 8, G0, h0, reduce=reduce, dt=0.01)
        for fn in (points_tick, reference(points_tick)):
            G, h = np.zeros((8, robot.nv)), np.zeros(8)
            own_buf, kept = np.zeros(max(n, 1), bool), np.zeros((max(n, 1), 2))
            k, d_min, count = fn(pts, q, d._params, d._gain_of(0.01), own_buf, kept, G, h, np.zeros((8, 2)))
            assert count == np.count_nonzero(own) and k == hw.shape[0]
            assert d_min == pytest.approx(dw, abs=1e-15) if math.isfinite(dw) else d_min == dw
            np.testing.assert_allclose(G[:k], Gw, atol=1e-15)
            np.testing.assert_allclose(h[:k], hw, atol=1e-15)
            if count:
                np.testing.assert_array_equal(kept[:n - count], pts[~own])
        # the damper's own tick: its rows, points and info
        ctx = TickContext(robot, None, [d])
        ctx.read(ResolverInput(0.0, 0.01, q, np.zeros(robot.nv), np.zeros(6), np.zeros(3), np.eye(3),
                               obstacle_points=pts))
        Gd, hd = d.inequality(ctx)
        np.testing.assert_allclose(Gd, Gw, atol=1e-15)
        np.testing.assert_allclose(hd, hw, atol=1e-15)
        np.testing.assert_array_equal(d.points, pts[~own])
        assert d.info()["own_points"] == float(np.count_nonzero(own))
    assert seen_own and seen_none
