"""The simulator's compiled kernels (the laser's casting, the ground truth's footprint distances and coal's
bounding-box culling) against their Python reference (:func:`wbqp.jit.reference`): the same source run by the
interpreter, within 1e-12 m."""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest

from wbqp.jit import reference
from wbqp.robots import Footprint, load_robot
from wbqp.robots.spec import ScannerSpec
from wbqp.sim import distances, scanner
from wbqp.world.scene import Scene

TOL = 1e-12

SCENE = Scene.from_dict({"obstacles": [
    {"type": "box", "center": [1.0, 0.2, 0.5], "size": [0.2, 2.0, 1.0], "name": "wall"},
    {"type": "box", "center": [-0.8, -0.6, 0.15], "size": [0.4, 0.3, 0.3], "yaw": 0.7, "name": "crate"},
    {"type": "cylinder", "center": [0.1, 1.1, 0.5], "radius": 0.1, "height": 1.0, "name": "post"},
    {"type": "table", "center": [-1.2, 0.9], "size": [0.8, 0.6], "height": 0.7, "leg_radius": 0.04},
]})


def _close(a: np.ndarray, b: np.ndarray) -> None:
    """Equal within TOL, with the same infinities and NaNs in the same places."""
    assert np.array_equal(np.isnan(a), np.isnan(b))
    assert np.array_equal(np.isinf(a) & (a > 0), np.isinf(b) & (b > 0))
    assert np.array_equal(np.isinf(a) & (a < 0), np.isinf(b) & (b < 0))
    fin = np.isfinite(a)
    np.testing.assert_allclose(a[fin], b[fin], rtol=0.0, atol=TOL)


@pytest.mark.parametrize("fp", [Footprint("rectangle", size=(0.6, 0.4), center=(0.05, -0.02)),
                                Footprint("circle", radius=0.23)], ids=["rectangle", "circle"])
def test_footprint_distances_equal_their_reference(fp):
    clear = distances.FootprintClearance(fp, SCENE)
    assert clear.section.rect_names and clear.section.circ_names  # both obstacle kinds in the band
    ref = reference(distances._footprint_distances)
    rng = np.random.default_rng(3)
    for x, y, yaw in rng.uniform([-1.5, -1.5, -math.pi], [1.5, 1.5, math.pi], (200, 3)):
        got = clear(x, y, yaw)
        out = np.empty_like(got.distances)
        r, (ccx, ccy, cr) = clear._rects, clear._circ
        kind, a, b = clear._params
        best = ref(x, y, yaw, kind, *clear._center, a, b, r.cx, r.cy, r.hx, r.hy, r.cos, r.sin, r.x, r.y, r.lo, r.hi,
                   ccx, ccy, cr, np.empty((2, 4)), out)
        _close(got.distances, out)
        assert clear.min_distance(x, y, yaw) == pytest.approx(best, abs=TOL)
        assert clear.min_distance(x, y, yaw) == got.min_distance


def test_footprint_min_distance_without_obstacles_and_with_a_nan_pose():
    assert distances.FootprintClearance(Footprint("rectangle", size=(0.6, 0.4)), Scene()).min_distance(0, 0, 0) \
        == math.inf
    assert math.isnan(distances.FootprintClearance(Footprint("circle", radius=0.2), SCENE).min_distance(
        math.nan, 0.0, 0.0))


def test_collision_bounds_and_visiting_order_equal_their_reference():
    robot = load_robot("youbot")
    cd = distances.CollisionDistances(robot, SCENE)
    rng = np.random.default_rng(4)
    q0 = robot.neutral()
    for _ in range(20):
        q = q0.copy()
        q[:3] = rng.uniform([-1.0, -1.0, -math.pi], [1.0, 1.0, math.pi])
        cd._place(q)
        got = cd._bounds().copy()
        want = np.empty_like(got)
        reference(distances._pair_bounds)(cd._T, cd._center_robot, cd._half_robot, cd._obs_lo, cd._obs_hi,
                                          np.empty((2, 3)), want)
        np.testing.assert_allclose(got, want, rtol=0.0, atol=TOL)
        full = cd.pair_distances(q)
        assert np.all(got <= np.maximum(full, 0.0) + 1e-9)  # a lower bound of every pair's distance
        rows = np.array([g == "base" for g in cd.groups])
        base, arm = cd.group_minima(q)
        assert base == pytest.approx(float(full[rows].min()), abs=1e-6)  # coal's GJK tolerance: other pairs' order
        assert arm == pytest.approx(float(full[~rows].min()), abs=1e-6)


@pytest.mark.parametrize("n", [1, 2, 7, 16, 33])
def test_visit_order_is_a_stable_ascending_sort(n):
    rng = np.random.default_rng(n)
    bounds = np.round(rng.uniform(0.0, 1.0, 2 * n), 1)  # ties
    bounds[::3] = 0.0
    pairs = rng.permutation(2 * n)[:n].astype(np.int64)
    for fn in (distances._visit_order, reference(distances._visit_order)):
        sub, order, scratch = np.empty(n), np.empty(n, np.int64), np.empty(n, np.int64)
        fn(bounds, pairs, sub, order, scratch)
        np.testing.assert_array_equal(sub, bounds[pairs])
        np.testing.assert_array_equal(order, np.argsort(bounds[pairs], kind="stable"))


SPEC = ScannerSpec(frame="laser", angle_min=-2.0, angle_max=2.0, beams=181, range_min=0.05, range_max=3.0)


@pytest.mark.parametrize("spec", [SPEC, dataclasses.replace(SPEC, noise=0.01, dropout=0.1)], ids=["exact", "noisy"])
def test_scan_kernels_equal_their_reference(spec):
    sc = scanner.Scanner(spec, SCENE, 0.1, seed=2)
    sec = sc.section
    assert sec.rect_names and sec.circ_names
    rng = np.random.default_rng(6)
    scan = sc.new_scan()
    for x, y, yaw in rng.uniform([-1.5, -1.5, -math.pi], [1.5, 1.5, math.pi], (40, 3)):
        draws = np.random.default_rng(int(1e6 * abs(x)))
        sc.scan(x, y, yaw, rng=draws, out=scan)
        dx, dy = np.empty(spec.beams), np.empty(spec.beams)
        reference(scanner._beam_directions)(sc._cos_a, sc._sin_a, yaw, dx, dy)
        np.testing.assert_allclose(dx, sc._dx, rtol=0.0, atol=TOL)
        np.testing.assert_allclose(dy, sc._dy, rtol=0.0, atol=TOL)
        ranges, points = np.empty(spec.beams), np.empty((spec.beams, 3))
        reference(scanner._cast_section)(x, y, dx, dy, sec.rect_center, sec.rect_half, sc._rect_cos,
                                         sc._rect_sin, sec.circ_center, sec.circ_radius, ranges)
        draws = np.random.default_rng(int(1e6 * abs(x)))
        noise, uniform = np.zeros(spec.beams), np.zeros(spec.beams)
        if spec.noise > 0.0:
            draws.standard_normal(out=noise)
        if spec.dropout > 0.0:
            draws.random(out=uniform)
        reference(scanner._finish_scan)(ranges, noise, spec.noise, spec.range_min, spec.range_max, uniform,
                                        spec.dropout, x, y, sc.height, dx, dy, points)
        _close(scan.ranges, ranges)
        _close(scan.points_world, points)


def test_ray_kernels_equal_their_reference_and_a_ray_along_an_edge_hits():
    sec = SCENE.cross_section(0.1)
    ang = np.linspace(-math.pi, math.pi, 91)
    dx, dy = np.cos(ang), np.sin(ang)
    yaw = sec.rect_yaw
    for ox, oy in ((0.0, 0.0), (1.0, 1.3), (-0.8, -0.6)):  # the last inside the crate: t = 0
        got = scanner.ray_rectangles(ox, oy, dx, dy, sec)
        want = np.empty_like(got)
        reference(scanner._ray_rectangles)(ox, oy, dx, dy, sec.rect_center, sec.rect_half, np.cos(yaw), np.sin(yaw),
                                           want)
        _close(got, want)
        got = scanner.ray_circles(ox, oy, dx, dy, sec)
        want = np.empty_like(got)
        reference(scanner._ray_circles)(ox, oy, dx, dy, sec.circ_center, sec.circ_radius, want)
        _close(got, want)
    assert np.all(scanner.ray_rectangles(-0.8, -0.6, dx, dy, sec)[sec.rect_names.index("crate")] == 0.0)  # inside
    # parallel to the wall's long edges (d'_y = 0: the slab's reciprocal is inf), within its y-range: x = 0.9
    along = scanner.ray_rectangles(0.0, -0.5, np.array([1.0]), np.array([0.0]), sec)
    assert along[0, 0] == pytest.approx(0.9, abs=TOL)


def test_simulator_kernels_equal_their_reference():
    from wbqp.sim import simulator

    rng = np.random.default_rng(8)
    n = 8
    v_max = rng.uniform(0.2, 1.0, n)
    v_max[4] = 0.0  # a locked joint
    decay = rng.uniform(0.0, 0.9, n)
    passthrough = rng.random(n) < 0.3
    lo, hi = -rng.uniform(0.5, 2.0, n - 3), rng.uniform(0.5, 2.0, n - 3)
    for _ in range(50):
        qd = rng.normal(0.0, 1.0, n)
        yaw = rng.uniform(-math.pi, math.pi)
        state = [np.zeros(n), rng.normal(0.0, 0.3, n), np.zeros(n - 3)]
        outs = []
        for fn in (simulator._to_actuators, reference(simulator._to_actuators)):
            u, v, arm = (s.copy() for s in state)
            fn(qd, yaw, v_max, -v_max, decay, passthrough, u, v, arm)
            outs.append((u, v, arm))
        for a, b in zip(*outs):
            np.testing.assert_allclose(a, b, rtol=0.0, atol=TOL)
        q = np.r_[rng.normal(0.0, 1.0, 3), rng.uniform(-2.5, 2.5, n - 3)]  # some joints outside their limits
        arm = outs[0][2]
        limited = [fn(arm.copy(), q[3:], lo, hi, 0.01, v_max[3:]) for fn in
                   (simulator.position_limited_velocity, reference(simulator.position_limited_velocity))]
        np.testing.assert_allclose(limited[0], limited[1], rtol=0.0, atol=TOL)
        inside = (q[3:] >= lo) & (q[3:] <= hi)
        assert np.all(q[3:][inside] + 0.01 * limited[0][inside] <= hi[inside] + 1e-12)
        ends = []
        for fn in (simulator._integrate_kinematic, reference(simulator._integrate_kinematic)):
            qq, qo, qdd = q.copy(), q.copy(), np.r_[np.zeros(3), limited[0]]
            fn(qq, qo, qdd, 0.1, -0.2, 0.3, 0.1, -0.2, 0.25, 0.01, lo, hi)
            ends.append((qq, qo, qdd))
        for a, b in zip(*ends):
            np.testing.assert_allclose(a, b, rtol=0.0, atol=TOL)
