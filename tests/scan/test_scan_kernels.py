"""The scan path's small kernels (issue 25): the polynomial atan2 and the exact bearing bins built on it, the
compiled pose composition, the blocked beams' places, the grid's one-call update and the scan monitor's pass, each
compiled against its Python reference (wbqp.jit) at a stated tolerance, and the bins against libm's atan2 formula
exactly (they are integers)."""

from __future__ import annotations

import math

import numpy as np
import pytest
from drive import laser

from wbqp.jit import reference
from wbqp.robots import load_robot
from wbqp.robots.frames import wrap_angle
from wbqp.scan import monitor
from wbqp.scan import obstacle_grid as og
from wbqp.scan.beams import BeamGeometry, blocked_places
from wbqp.scan.polar import (
    ATAN_ERROR,
    angle_bin,
    atan2_approx,
    atan_guard,
    compose,
    compose_pose,
    nearest_beam,
)
from wbqp.sim.scanner import RobotScanner
from wbqp.world.scene import Scene

#: beam spacings [rad] of the youBot (150 beams over 3.14 rad) and the HSR (721 over 4.2 rad), and a coarse one
SPACINGS = [(-1.57, 3.14 / 149), (-2.1, 4.2 / 720), (-0.5, 0.25)]


def _directions(rng, n: int) -> np.ndarray:
    """Unit directions at random bearings and on the axes and diagonals (both signed zeros), at random lengths."""
    th = rng.uniform(-math.pi, math.pi, n)
    v = np.column_stack((np.cos(th), np.sin(th))) * rng.uniform(1e-3, 20.0, n)[:, None]
    axes = np.array([[1.0, 0.0], [1.0, -0.0], [-1.0, 0.0], [-1.0, -0.0], [0.0, 1.0], [-0.0, 1.0], [0.0, -1.0],
                     [1.0, 1.0], [-1.0, 1.0], [-1.0, -1.0], [1.0, -1.0]])
    return np.vstack((v, axes))


def test_the_polynomial_atan2_is_within_its_bound_everywhere():
    """Within ATAN_ERROR / 8 of math.atan2 on 200 000 directions (the polynomial's own error is 1.15e-5 rad), the
    sign of zero as atan2's; compiled and reference within 1e-15."""
    v = _directions(np.random.default_rng(0), 200_000)
    ref = reference(atan2_approx)
    worst = 0.0
    for y, x in v[:, ::-1]:
        a = atan2_approx(y, x)
        worst = max(worst, abs(a - math.atan2(y, x)))
        if math.atan2(y, x) in (math.pi, -math.pi):
            assert a == math.atan2(y, x)
    assert worst < ATAN_ERROR / 8
    for y, x in v[:2000, ::-1]:
        assert abs(ref(y, x) - atan2_approx(y, x)) <= 1e-15


def _beam_formula(lx: float, ly: float, a0: float, inc: float) -> int:
    """The beam of the grid's clearing as it was written before nearest_beam (libm's atan2)."""
    a = math.atan2(ly, lx) - a0
    if a < -0.5 * inc:
        a += 2.0 * math.pi
    return int(a * (1.0 / inc) + 0.5)


@pytest.mark.parametrize("a0, inc", SPACINGS)
def test_the_nearest_beam_is_the_atan2_formulas_integer(a0, inc):
    """nearest_beam equals the atan2 formula on random directions and on directions within 1e-12 .. 1e-4 rad of
    every half-beam boundary (where the polynomial alone would pick the neighbour), compiled and reference."""
    rng = np.random.default_rng(1)
    v = list(_directions(rng, 20_000))
    edges = a0 + (np.arange(-1, int(2 * math.pi / inc) + 2) - 0.5) * inc
    for e in edges:
        for off in (1e-12, -1e-12, 1e-9, -1e-9, 3e-6, -3e-6, 1e-4, -1e-4):
            v.append(np.array([math.cos(e + off), math.sin(e + off)]) * rng.uniform(0.01, 10.0))
    inv, guard = 1.0 / inc, atan_guard(1.0 / inc)
    ref = reference(nearest_beam)
    for lx, ly in v:
        want = _beam_formula(lx, ly, a0, inc)
        assert nearest_beam(lx, ly, a0, inc, inv, guard) == want
    for lx, ly in v[::10]:
        assert ref(lx, ly, a0, inc, inv, guard) == _beam_formula(lx, ly, a0, inc)


@pytest.mark.parametrize("sectors", [1, 8, 64])
def test_the_angle_bin_is_the_atan2_formulas_integer(sectors):
    """angle_bin (the base rows' sector) equals int((atan2 + pi) sectors / 2 pi) at random and near every bin
    edge, compiled and reference."""
    rng = np.random.default_rng(2)
    v = list(_directions(rng, 20_000))
    for e in -math.pi + np.arange(sectors + 1) * (2.0 * math.pi / sectors):
        for off in (1e-13, -1e-13, 1e-8, -1e-8, 1e-5, -1e-5):
            v.append(np.array([math.cos(e + off), math.sin(e + off)]))
    scale = sectors / (2.0 * math.pi)
    guard = atan_guard(scale)
    ref = reference(angle_bin)
    for x, y in v:
        want = int((math.atan2(y, x) + math.pi) * scale)
        assert angle_bin(y, x, math.pi, scale, guard) == want
    for x, y in v[::10]:
        assert ref(y, x, math.pi, scale, guard) == int((math.atan2(y, x) + math.pi) * scale)


def test_compose_pose_is_the_formula_and_wraps():
    """compose_pose: (x_a + c x_b - s y_b, y_a + s x_b + c y_b, wrap(yaw_a + yaw_b)), compiled and reference within
    1e-15 of it and of each other, yaws past +-pi included; compose is it on sequences."""
    rng = np.random.default_rng(3)
    ref = reference(compose_pose)
    for _ in range(500):
        a = rng.uniform(-4.0, 4.0, 3)
        b = rng.uniform(-4.0, 4.0, 3)
        c, s = math.cos(a[2]), math.sin(a[2])
        want = (a[0] + c * b[0] - s * b[1], a[1] + s * b[0] + c * b[1], wrap_angle(a[2] + b[2]))
        for fn in (compose_pose, ref):
            got = fn(*a, *b)
            assert got == pytest.approx(want, abs=1e-15, rel=0)
            assert -math.pi <= got[2] < math.pi
        assert compose(a, tuple(b)) == compose_pose(*a, *b)


def test_blocked_places_compiled_and_reference_agree_with_the_rotation():
    """The -inf beams' places in the world: (x, y) + R(yaw) place, only where a place exists, in beam order;
    compiled and reference within 1e-15 of the matrix product."""
    geom = BeamGeometry(load_robot("youbot"))
    rng = np.random.default_rng(4)
    place = geom.place.copy()
    place[::7] = np.nan  # beams without a place
    for _ in range(20):
        ranges = rng.uniform(0.1, 3.0, geom.beams)
        ranges[rng.random(geom.beams) < 0.3] = -np.inf
        q = rng.uniform(-2.0, 2.0, 3)
        k = (ranges == -np.inf) & np.isfinite(place[:, 0])
        c, s = math.cos(q[2]), math.sin(q[2])
        want = q[:2] + place[k] @ np.array([[c, s], [-s, c]])
        for fn in (blocked_places, reference(blocked_places)):
            out = np.zeros((geom.beams, 2))
            m = fn(ranges, place, q[0], q[1], q[2], out)
            assert m == int(k.sum())
            np.testing.assert_allclose(out[:m], want, rtol=0, atol=1e-15)


def test_the_grid_scan_kernel_agrees_with_its_reference():
    """grid_scan (the scanner pose, the returns, steps 1-4 and the update count in one call), compiled and reference
    on two grids fed the same scans along a path: the same entries (slots exactly, points within 1e-12), returns
    and update count."""
    robot, spec = laser("hsr")
    rs = RobotScanner(robot, Scene.from_dict({"obstacles": [
        {"type": "box", "center": [1.2, 0.3, 0.5], "size": [0.4, 2.0, 1.0], "yaw": 0.2},
        {"type": "cylinder", "center": [-0.8, -0.6, 0.5], "radius": 0.2, "height": 1.0}]}), spec=spec, seed=2)
    grids = [og.ObstacleGrid(robot.footprint, rs.scanner.angles, rs.offset, spec.range_min, spec.range_max,
                             clear_no_return=True) for _ in range(2)]
    q = robot.neutral()
    for k in range(10):
        q[:3] = (0.08 * k, 0.04 * k, 0.3 * k)
        ranges = rs.scan(q).ranges
        ranges[k::13] = np.inf
        out = []
        for g, fn in zip(grids, (og.grid_scan, reference(og.grid_scan))):
            n = fn(*g.state, 0.1 * k, ranges, g._cos, g._sin, g._hits, g._beam, g.config, q[0], q[1], q[2])
            out.append((n, g._hits[:n].copy(), g._beam[:n].copy()))
        assert out[0][0] == out[1][0] > 0 and np.array_equal(out[0][2], out[1][2])
        np.testing.assert_allclose(out[0][1], out[1][1], rtol=0, atol=1e-12)
    a, b = grids
    assert a.count == b.count > 0 and a._count[1] == b._count[1] == 10
    assert np.array_equal(a._slot[:a.count], b._slot[:b.count]) and np.array_equal(a._pos, b._pos)
    np.testing.assert_allclose(a.points(), b.points(), rtol=0, atol=1e-12)


def test_the_scan_health_kernel_agrees_with_its_reference():
    """scan_health on random scans (hits, NaN, +-inf, out of the window; repeated, with and without motion, with
    and without a reference): the compiled and the reference verdicts and states are equal (verdicts exactly,
    copied ranges bit for bit: they are copies)."""
    robot = load_robot("youbot")
    geom = BeamGeometry(robot)
    n = geom.beams
    limits = np.array([robot.scanner.range_min, robot.scanner.range_max, 0.95, 1.0, 0.25, 5.0])
    rng = np.random.default_rng(5)
    states = [[np.full(n, np.nan), np.full(n, np.nan)] for _ in range(2)]
    last_r = rng.uniform(0.2, 0.9, n)
    seen = set()
    for k in range(600):
        repeat = rng.random() < 0.5
        r = last_r.copy() if repeat else rng.uniform(0.2, 0.9, n)
        kind = -1 if repeat else k % 11
        if kind == 1:
            r[rng.random(n) < 0.5] = np.inf  # a near surface vanishing
        elif kind == 2:
            r[:] = -np.inf
        elif kind == 3:
            r[:] = np.nan
        elif kind == 4:
            r[rng.random(n) < 0.2] = 100.0
        elif kind == 5:
            r[:] = geom.t_in + 0.5 * (geom.t_out - geom.t_in)  # the robot itself on every beam
        last_r = r
        flags = tuple(bool(v) for v in rng.random(4) < (0.8, 0.9, 0.5, 0.9))  # new scan, has last, moved, has ref
        got = []
        for (ref, last), fn in zip(states, (monitor.scan_health, reference(monitor.scan_health))):
            got.append(fn(r, ref, last, geom.t_in, geom.t_out, True, limits, *flags))
        assert got[0] == got[1]
        seen.add(got[0][0])
        assert np.array_equal(states[0][0], states[1][0], equal_nan=True)
        assert np.array_equal(states[0][1], states[1][1], equal_nan=True)
    assert seen == {monitor.USABLE, monitor.BLOCKED, monitor.INVALID, monitor.FROZEN, monitor.IMPLAUSIBLE}
