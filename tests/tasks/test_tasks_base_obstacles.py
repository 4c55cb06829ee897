"""Footprint distances and velocity-damper rows (SPEC 5); what the scan's REP 117 values clear, the edge
extrapolation's straight stretch, and the robot seeing itself (issue 27; issue 26 item 9)."""

from __future__ import annotations

import math

import numpy as np
import pytest

from wbqp.robots import load_robot
from wbqp.robots.spec import Footprint
from wbqp.tasks.base_obstacle_damper import (
    EDGE_RATIO,
    BeamGeometry,
    PointMemory,
    damper_rows,
    densify,
    edge_stretch,
    extrapolate_edges,
    footprint_distance,
    own_points,
    sector_points,
    sector_reduce,
    seen_free,
)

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


def test_densify_extrapolate_memory():
    pts = np.array([[0.0, 0.0], [0.05, 0.0], [0.5, 0.0]])
    dense = densify(pts, 0.1, 4)
    assert dense.shape[0] == 3 + 3 and np.allclose(dense[3:, 0], [0.0125, 0.025, 0.0375])
    ext = extrapolate_edges(np.array([[0.0, 0.0], [0.02, 0.0], [0.04, 0.0]]), 0.1, 0.02, 0.1)
    assert np.allclose(ext[:5, 0], [0.06, 0.08, 0.10, 0.12, 0.14]) and np.allclose(ext[5:, 0], -ext[:5, 0] + 0.04)
    mem = PointMemory(2, 1, 3)
    a = mem.points(np.array([[1.0, 1.0]]))
    b = mem.points(np.array([[2.0, 2.0]]))
    c = mem.points(np.array([[3.0, 3.0]]))
    assert a.shape[0] == 2 and b.shape[0] == 3 and c.shape[0] == 3  # the oldest scan is dropped
    assert not np.any(np.all(c == 1.0, axis=1))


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


def test_what_each_rep117_value_clears():
    """A point 0.5 m out on each of four beams: a hit at 1 m passed through it, +inf (no return within range_max)
    did too but only for the lenient rule of virtual points, NaN (invalid) and -inf (blocked at the window) never."""
    angles = np.array([-0.3, -0.1, 0.1, 0.3])
    ranges = np.array([1.0, np.inf, np.nan, -np.inf])
    pts = 0.5 * np.column_stack((np.cos(angles), np.sin(angles)))
    pose = (0.0, 0.0, 0.0)
    assert seen_free(pts, pose, angles, ranges).tolist() == [True, False, False, False]
    assert seen_free(pts, pose, angles, ranges, free_range=5.6).tolist() == [True, True, False, False]
    assert not seen_free(pts * 12.0, pose, angles, ranges, free_range=5.6)[1]  # beyond range_max: not seen


def test_remembered_hits_are_forgotten_by_hits_only_virtual_points_by_no_return_too():
    """An extrapolated wall must not close an open doorway (+inf clears virtual points); a remembered real obstacle
    must not be forgotten by a laser that returns nothing (only a hit beyond it proves it gone)."""
    angles = np.array([0.0, 0.1])
    pose = (0.0, 0.0, 0.0)
    real, virtual = np.array([[0.5, 0.0]]), np.array([[0.5 * math.cos(0.1), 0.5 * math.sin(0.1)]])
    for ranges, left in (([np.inf, np.inf], 1), ([2.0, 2.0], 0)):
        m = PointMemory(2, 1, 4)
        m.points(np.concatenate([real, virtual]), virtual=1)  # stored: one hit, one virtual point

        r = np.array(ranges)

        def free(points, is_virtual, r=r):
            return seen_free(points, pose, angles, r, free_range=5.6 if is_virtual else None)

        kept = m.points(np.zeros((0, 2)), store=False, seen_free=free)
        assert kept.shape[0] == left, (ranges, kept)
        if left:
            np.testing.assert_array_equal(kept, real)  # no return over both: the hit stays, the guess goes


def test_edge_stretch_follows_the_last_straight_leg():
    """Hits 1 cm apart along a wall, then around a corner: the direction is the wall's, the stretch ends at the
    corner; a stretch a few millimetres long gives a line sixteen times as long, not the full length."""
    wall = np.column_stack((np.arange(0.0, 0.30, 0.01), np.zeros(30)))  # along +x, the end hit last
    u, length = edge_stretch(wall, 0.1, 0.05)
    np.testing.assert_allclose(u, [1.0, 0.0], atol=1e-12)
    assert 0.05 <= length <= 0.06
    corner = np.concatenate([wall, [[0.29, 0.005], [0.29, 0.01]]])  # the last two hits turn along +y
    u, length = edge_stretch(corner, 0.1, 0.05)
    np.testing.assert_allclose(u, [0.0, 1.0], atol=1e-9)
    assert length == pytest.approx(0.01, abs=1e-9)  # from the corner hit (0.29, 0) to the end
    line = extrapolate_edges(corner[-2:], 0.8, 0.02, 0.1)  # two hits 5 mm apart: lines of 16 x 5 mm per end
    assert 0 < line.shape[0] <= 2 * int(EDGE_RATIO * 0.005 / 0.02)
    assert edge_stretch(np.array([[0.0, 0.0], [0.2, 0.0]]), 0.1, 0.05) is None  # a gap: no surface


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
