"""2D scanner against analytic ranges (noise off, 1e-9), REP 117 (+inf no return within range, -inf nearer than
range_min, NaN dropout), noise/dropout seeding, in-place scanning."""

from __future__ import annotations

import math
import tracemalloc

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from wbqp.errors import InputError
from wbqp.robots.frames import pose_from_transform
from wbqp.robots.spec import ScannerSpec
from wbqp.sim.scanner import Scanner
from wbqp.world.scene import Scene


def spec(angle_min=-math.pi / 2, angle_max=math.pi / 2, beams=181, range_min=0.05, range_max=20.0, **kw):
    return ScannerSpec("laser", angle_min, angle_max, beams, range_min, range_max, **kw)


def scene(*obstacles):
    return Scene.from_dict({"obstacles": list(obstacles)})


def test_box_face_and_misses():
    sc = Scanner(spec(), scene({"type": "box", "center": [2, 0, 0.5], "size": [1, 1, 1]}), 0.2)
    s = sc.scan(0.0, 0.0, 0.0)
    a = s.angles
    hits = np.abs(1.5 * np.tan(a)) <= 0.5
    np.testing.assert_allclose(s.ranges[hits], 1.5 / np.cos(a[hits]), rtol=0, atol=1e-9)
    assert np.all(s.ranges[~hits] == np.inf) and (~hits).sum() > 100  # free space up to range_max
    np.testing.assert_allclose(s.points_world[hits, 0], 1.5, atol=1e-9)
    np.testing.assert_allclose(s.points_world[hits, 2], 0.2)
    assert np.all(np.isnan(s.points_world[~hits]))
    assert s.hit_points(2).shape == (hits.sum(), 2)


def test_rotated_box_vertex_edge_from_a_moved_scanner():
    # a square of side sqrt(2) turned 45 deg: vertices at (3 +- 1, 0) and (3, +-1) in a frame shifted by (1, -2)
    # and turned by pi/2; the scanner sits at the shifted origin, looking along the rotated x axis
    th, ox, oy = math.pi / 2, 1.0, -2.0
    cx, cy = ox + 3 * math.cos(th), oy + 3 * math.sin(th)
    box = {"type": "box", "center": [cx, cy, 0.0], "size": [2 ** 0.5, 2 ** 0.5, 1], "yaw": th + math.pi / 4}
    sc = Scanner(spec(angle_min=-0.5, angle_max=0.5, beams=101), scene(box), 0.0)
    s = sc.scan(ox, oy, th)
    a = np.abs(s.angles)
    expected = np.where(a <= math.atan(1 / 3), 2 / (np.cos(a) - np.sin(a)), np.inf)
    np.testing.assert_allclose(s.ranges, expected, rtol=0, atol=1e-9)
    assert s.ranges[50] == pytest.approx(2.0, abs=1e-12)


def test_cylinder_and_behind():
    d, r = 3.0, 0.4
    cylinder = scene({"type": "cylinder", "center": [d, 0, 0.5], "radius": r, "height": 1.0})
    sc = Scanner(spec(angle_min=-math.pi, angle_max=math.pi, beams=721), cylinder, 0.5)
    s = sc.scan(0.0, 0.0, 0.0)
    a = s.angles
    front = (np.abs(d * np.sin(a)) <= r) & (np.cos(a) > 0)
    expected = d * np.cos(a[front]) - np.sqrt(r ** 2 - (d * np.sin(a[front])) ** 2)
    np.testing.assert_allclose(s.ranges[front], expected, rtol=0, atol=1e-9)
    assert front.sum() >= 3 and np.all(s.ranges[~front] == np.inf)
    # the same scene seen with the scanner turned around: the cylinder is behind, nothing returns
    half = Scanner(spec(), cylinder, 0.5)
    assert np.all(half.scan(0.0, 0.0, math.pi).ranges == np.inf)


def test_table_legs_top_and_above():
    # legs of radius 0.05 at (2 +- 0.45, +-0.45); top slab z in [0.67, 0.70]
    table = {"type": "table", "center": [2, 0], "size": [1.0, 1.0], "height": 0.7, "leg_radius": 0.05}
    near = math.atan2(0.45, 1.55)
    three = spec(angle_min=-near, angle_max=near, beams=3)
    legs = Scanner(three, scene(table), 0.2).scan(0.0, 0.0, 0.0)
    np.testing.assert_allclose(legs.ranges[[0, 2]], math.hypot(1.55, 0.45) - 0.05, rtol=0, atol=1e-9)
    assert legs.ranges[1] == np.inf  # between the legs, under the top: the top is above the plane, not seen
    top = Scanner(three, scene(table), 0.69).scan(0.0, 0.0, 0.0)
    np.testing.assert_allclose(top.ranges, 1.5 / np.cos(top.angles), rtol=0, atol=1e-9)
    assert np.all(Scanner(three, scene(table), 0.75).scan(0.0, 0.0, 0.0).ranges == np.inf)


def test_range_window_occlusion_and_inside():
    near_box = {"type": "box", "center": [0.52, 0, 0.5], "size": [1, 0.2, 1]}  # starts 0.02 ahead: < range_min
    far_box = {"type": "box", "center": [3, 0, 0.5], "size": [1, 4, 1]}
    one = spec(angle_min=0.0, angle_max=0.0, beams=1)
    assert Scanner(one, scene(near_box, far_box), 0.1).scan(0.0, 0.0, 0.0).ranges[0] == -np.inf  # occluded
    assert Scanner(one, scene(far_box), 0.1).scan(0.0, 0.0, 0.0).ranges[0] == pytest.approx(2.5, abs=1e-12)
    short = spec(angle_min=0.0, angle_max=0.0, beams=1, range_max=2.4)
    assert Scanner(short, scene(far_box), 0.1).scan(0.0, 0.0, 0.0).ranges[0] == np.inf  # beyond range_max
    inside = {"type": "cylinder", "center": [0, 0, 0.5], "radius": 1.0, "height": 1.0}
    s = Scanner(spec(), scene(inside, far_box), 0.1)
    inner = s.scan(0.0, 0.0, 0.0)
    assert np.all(inner.ranges == -np.inf) and np.all(np.isnan(inner.points_world))  # range 0 on every beam
    assert s.section.containing(0.0, 0.0) == ("cylinder0",) and s.section.containing(3.0, 3.0) == ()


def test_empty_scene_returns_nothing():
    s = Scanner(spec(), Scene(), 0.1).scan(1.0, 2.0, 3.0)
    assert np.all(s.ranges == np.inf) and s.hit_points().shape == (0, 3) and np.all(np.isnan(s.points_world))


@settings(max_examples=30, deadline=None, derandomize=True)  # seeded: the same examples every run
@given(x=st.floats(-5, 5), y=st.floats(-5, 5), yaw=st.floats(-4, 4))
def test_rigid_motion_invariance(x, y, yaw):
    """Moving the scanner and the scene by the same planar motion leaves the ranges unchanged."""
    base = [{"type": "box", "center": [2, 1, 0.5], "size": [1, 0.5, 1], "yaw": 0.3},
            {"type": "cylinder", "center": [-1, 2, 0.5], "radius": 0.3, "height": 1},
            {"type": "table", "center": [0, -2], "size": [1.2, 0.8], "height": 0.4, "leg_radius": 0.04}]
    c, s = math.cos(yaw), math.sin(yaw)

    def move(ob):
        ob = dict(ob)
        px, py = ob["center"][:2]
        ob["center"] = [x + c * px - s * py, y + s * px + c * py, *ob["center"][2:]]
        if ob["type"] != "cylinder":
            ob["yaw"] = ob.get("yaw", 0.0) + yaw
        return ob

    sp = spec(angle_min=-math.pi, angle_max=math.pi, beams=361)
    r0 = Scanner(sp, scene(*base), 0.2).scan(0.0, 0.0, 0.0).ranges
    r1 = Scanner(sp, scene(*map(move, base)), 0.2).scan(x, y, yaw).ranges
    np.testing.assert_allclose(r1, r0, rtol=0, atol=1e-9)
    assert np.array_equal(np.isfinite(r0), np.isfinite(r1)) and np.sum(np.isfinite(r0)) > 30


def test_noise_and_dropout_are_seeded():
    wall = scene({"type": "box", "center": [2, 0, 0.5], "size": [0.2, 40, 1]})
    noisy = spec(noise=0.01, dropout=0.2, beams=2001)
    a = Scanner(noisy, wall, 0.1, seed=4).scan(0.0, 0.0, 0.0)
    b = Scanner(noisy, wall, 0.1, seed=4).scan(0.0, 0.0, 0.0)
    c = Scanner(noisy, wall, 0.1).scan(0.0, 0.0, 0.0, rng=np.random.default_rng(5))
    np.testing.assert_array_equal(a.ranges, b.ranges)
    assert not np.array_equal(np.isnan(a.ranges), np.isnan(c.ranges))
    truth = Scanner(spec(beams=2001), wall, 0.1).scan(0.0, 0.0, 0.0).ranges
    err = a.ranges[a.valid] - truth[a.valid]
    assert 0.15 < np.isnan(a.ranges[np.isfinite(truth)]).mean() < 0.25  # dropouts are NaN (invalid)
    assert not np.any(np.isnan(truth)) and set(a.ranges[~a.valid & ~np.isnan(a.ranges)]) <= {np.inf}
    assert abs(err.mean()) < 0.002 and 0.009 < err.std() < 0.011


def test_scan_in_place_allocates_nothing():
    obstacles = [{"type": "box", "center": [2 + i, (-1) ** i, 0.5], "size": [0.3, 0.3, 1], "yaw": 0.1 * i}
                 for i in range(10)]
    obstacles += [{"type": "cylinder", "center": [-2 - i, i, 0.5], "radius": 0.2, "height": 1} for i in range(10)]
    sc = Scanner(spec(beams=721, noise=0.01, dropout=0.1), scene(*obstacles), 0.3)
    out = sc.new_scan()
    sc.scan(0.1, 0.2, 0.3, out=out)
    tracemalloc.start()
    for _ in range(5):
        result = sc.scan(0.1, 0.2, 0.3, out=out)
    _, peak = tracemalloc.get_traced_memory()
    # what is still held, counting only memory allocated from wbqp's code: tracemalloc sees every thread, and a
    # pytest-xdist worker's I/O thread allocates while the scans run (1074 bytes seen once in the full suite)
    kept = tracemalloc.take_snapshot().filter_traces([tracemalloc.Filter(True, "*/wbqp/*", all_frames=True)])
    current = sum(st.size for st in kept.statistics("filename"))
    tracemalloc.stop()
    # nothing is kept, and the only transient memory is numpy's broadcasting buffers (a few x bufsize doubles),
    # far below one beams x obstacles array per intermediate (the scan has ~20 of those)
    assert result is out and current < 1024, current
    assert peak <= 3 * np.getbufsize() * 8, peak


def test_pose_from_transform():
    yaw = 0.7
    R = np.array([[math.cos(yaw), -math.sin(yaw), 0], [math.sin(yaw), math.cos(yaw), 0], [0, 0, 1]])
    assert pose_from_transform(np.array([1.0, 2.0, 0.3]), R) == pytest.approx((1.0, 2.0, 0.3, yaw))
    tilted = np.array([[1, 0, 0], [0, math.cos(0.1), -math.sin(0.1)], [0, math.sin(0.1), math.cos(0.1)]])
    with pytest.raises(ValueError, match="not horizontal"):
        pose_from_transform(np.zeros(3), tilted)


def test_in_place_scan_equals_a_fresh_scan():
    sc = Scanner(spec(beams=361), scene({"type": "box", "center": [2, 0.5, 0.5], "size": [1, 1, 1], "yaw": 0.2},
                                        {"type": "cylinder", "center": [-1, 1, 0.5], "radius": 0.3, "height": 1}),
                 0.2)
    out = sc.new_scan()
    for pose in ((0.0, 0.0, 0.0), (0.3, -0.2, 2.0), (1.0, 1.0, -1.0)):
        fresh = sc.scan(*pose)
        again = sc.scan(*pose, out=out)
        np.testing.assert_array_equal(again.ranges, fresh.ranges)
        np.testing.assert_array_equal(again.points_world, fresh.points_world)


@pytest.mark.parametrize("bad", [{"beams": 0}, {"range_min": 5.0, "range_max": 1.0}, {"noise": -0.1},
                                 {"dropout": 1.5}])
def test_bad_spec_is_rejected(bad):
    with pytest.raises(InputError, match="scanner laser"):
        Scanner(spec(**bad), Scene(), 0.1)
