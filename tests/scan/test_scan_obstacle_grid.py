"""The obstacle memory grid: marking, clearing, footprint clearing, decay, the rolling window, and the dampers'
per-sector query."""

from __future__ import annotations

import math

import numpy as np
import pytest
from drive import laser, seen_free

from wbqp.jit import reference
from wbqp.robots.spec import Footprint
from wbqp.scan import obstacle_grid as og
from wbqp.scan.obstacle_grid import ObstacleGrid
from wbqp.scan.polar import beams_to_points, compose
from wbqp.sim.scanner import RobotScanner
from wbqp.world.footprint import footprint_distance, sector_points, sector_reduce
from wbqp.world.scene import Scene

ANGLES = np.linspace(-1.5, 1.5, 301)
FOOT = Footprint("rectangle", size=(0.5, 0.3))


def grid(**kwargs) -> ObstacleGrid:
    return ObstacleGrid(FOOT, ANGLES, (0.2, 0.0, 0.0), 0.05, 5.0, **kwargs)


def wall_ranges(x_wall: float, scanner_x: float = 0.2) -> np.ndarray:
    """Ranges of a wall x = x_wall in front of a scanner at (scanner_x, 0) looking along +x (inf beyond 5 m)."""
    r = (x_wall - scanner_x) / np.cos(ANGLES)
    return np.where((r > 0) & (r <= 5.0), r, np.inf)


def test_a_return_marks_its_cell_with_its_exact_position():
    g = grid()
    ranges = wall_ranges(1.513)
    g.update(0.0, (0.0, 0.0, 0.0), ranges)
    pts = g.points()
    hits = np.column_stack((0.2 + ranges * np.cos(ANGLES), ranges * np.sin(ANGLES)))[np.isfinite(ranges)]
    assert np.allclose(pts[:, 0], 1.513, atol=1e-12)  # on the wall, not at cell centres
    cells = {tuple(c) for c in np.floor(hits / g.resolution).astype(int) if max(abs(c[0]), abs(c[1])) < 100}
    assert g.count == len({tuple(c) for c in np.floor(pts / g.resolution).astype(int)}) == len(cells)
    # every kept point is the hit nearest the scanner among this scan's hits in its cell
    for p in pts:
        same = np.all(np.floor(hits / g.resolution) == np.floor(p / g.resolution), axis=1)
        d = np.hypot(hits[same, 0] - 0.2, hits[same, 1])
        assert math.isclose(math.hypot(p[0] - 0.2, p[1]), d.min(), rel_tol=1e-12)


def test_clearing_removes_exactly_the_points_a_beam_saw_through():
    """Remembered points from a cluttered scan, then a scan of an emptier scene from elsewhere: the points removed
    are exactly those :func:`seen_free` (the beam nearest the bearing returned farther than the point + margin)
    finds free; no other point is lost."""
    robot, spec = laser("hsr", noise=0.0)
    clutter = Scene.from_dict({"obstacles": [
        {"type": "box", "center": [1.5, 0.3, 0.5], "size": [0.4, 0.4, 1.0], "yaw": 0.3},
        {"type": "cylinder", "center": [1.0, -0.8, 0.5], "radius": 0.15, "height": 1.0},
        {"type": "box", "center": [3.0, 0.0, 0.5], "size": [0.1, 4.0, 1.0]}]})
    later = Scene.from_dict({"obstacles": [
        {"type": "cylinder", "center": [1.0, -0.8, 0.5], "radius": 0.15, "height": 1.0},
        {"type": "box", "center": [3.0, 0.0, 0.5], "size": [0.1, 4.0, 1.0]}]})
    first, second = RobotScanner(robot, clutter, spec=spec), RobotScanner(robot, later, spec=spec)
    g = ObstacleGrid(robot.footprint, first.scanner.angles, first.offset, spec.range_min, spec.range_max,
                     size=8.0)
    q = robot.neutral()
    q[:3] = (0.0, 0.0, 0.0)
    g.update(0.0, q[:3], first.scan(q).ranges)
    before = g.points().copy()
    q[:3] = (0.4, -0.3, 0.25)
    scan = second.scan(q)
    free = seen_free(before, compose(q[:3], first.offset), scan.angles, scan.ranges, margin=g.margin)
    assert free.sum() >= 10 and len(before) - free.sum() >= 100  # the box is seen through, the pillar and wall not
    g.update(0.1, q[:3], scan.ranges)

    def cell(p):
        return tuple(np.floor(np.asarray(p) / g.resolution).astype(int))

    now = {cell(p): tuple(p) for p in g.points()}
    hits = scan.points_world[scan.valid, :2]
    remarked = {cell(p) for p in hits}
    for p, f in zip(before, free):
        if not f:
            assert cell(p) in now  # nothing a beam did not see through is lost (a new hit may replace it)
            if cell(p) not in remarked:
                assert now[cell(p)] == tuple(p)
        elif cell(p) not in remarked:
            assert cell(p) not in now  # seen through and not hit again: cleared


def test_no_return_beams_clear_only_when_asked():
    for clear in (False, True):
        g = grid(clear_no_return=clear)
        g.update(0.0, (0.0, 0.0, 0.0), wall_ranges(1.5))
        n = g.count
        g.update(0.1, (0.0, 0.0, 0.0), np.full(ANGLES.shape, np.inf))  # the wall is gone: no echo at all
        assert g.count == (0 if clear else n)
    g = grid(clear_no_return=True)
    g.update(0.0, (0.0, 0.0, 0.0), wall_ranges(1.5))
    ranges = np.full(ANGLES.shape, np.nan)  # invalid and too-close beams prove nothing
    ranges[::2] = -np.inf
    g.update(0.1, (0.0, 0.0, 0.0), ranges)
    assert g.count > 0


def test_clear_range_and_mark_range():
    g = grid(clear_range=1.0)
    g.update(0.0, (0.0, 0.0, 0.0), wall_ranges(1.5))
    n = g.count
    g.update(0.1, (0.0, 0.0, 0.0), wall_ranges(2.5))  # seen through, but 1.3 m or more away: beyond clear_range
    assert np.sum(np.isclose(g.points()[:, 0], 1.5)) == n and np.any(np.isclose(g.points()[:, 0], 2.5))
    g = grid()
    g.update(0.0, (0.0, 0.0, 0.0), wall_ranges(1.5))
    g.update(0.1, (0.0, 0.0, 0.0), wall_ranges(2.5))  # the default clearing range is range_max
    assert not np.any(np.isclose(g.points()[:, 0], 1.5))
    g = grid(mark_range=1.0)
    g.update(0.0, (0.0, 0.0, 0.0), wall_ranges(1.5))
    assert np.all(np.hypot(g.points()[:, 0] - 0.2, g.points()[:, 1]) <= 1.0)


def test_the_footprint_is_cleared():
    g = grid()
    g.update(0.0, (0.0, 0.0, 0.0), wall_ranges(1.0))
    assert g.count > 0
    g.update(0.1, (1.0, 0.0, 0.0), np.full(ANGLES.shape, np.nan))  # the base now stands where the wall was seen
    pts = g.points()
    c = math.cos(0.0)
    d, _, _ = footprint_distance((pts - (1.0, 0.0)) * c, FOOT)
    assert np.all(d >= 0.0) and g.count > 0  # only the points outside the footprint stay


def test_cells_not_seen_again_decay():
    g = grid(decay=2.0)
    g.update(0.0, (0.0, 0.0, 0.0), wall_ranges(1.5))
    n = g.count
    blocked = np.full(ANGLES.shape, 0.5)  # something close in front hides the wall from now on
    g.update(1.9, (0.0, 0.0, 0.0), blocked)
    assert np.sum(np.isclose(g.points()[:, 0], 1.5)) == n
    g.update(2.1, (0.0, 0.0, 0.0), blocked)
    assert np.sum(np.isclose(g.points()[:, 0], 1.5)) == 0
    g.update(2.2, (0.0, 0.0, 0.0), wall_ranges(1.5))  # seen again: marked afresh
    assert np.sum(np.isclose(g.points()[:, 0], 1.5)) == n


def test_the_window_rolls_with_the_base():
    g = grid(size=2.0)
    g.update(0.0, (0.0, 0.0, 0.0), wall_ranges(0.9))
    assert g.count > 0 and np.all(np.abs(g.points()) <= 1.0)
    g.update(0.1, (2.5, 0.0, 0.0), np.full(ANGLES.shape, np.nan))  # the wall is now 1.6 m behind: out of the window
    assert g.count == 0
    g.update(0.2, (2.5, 0.0, 0.0), wall_ranges(3.4, 2.7))  # the slots are reused for the new cells
    assert g.count > 0 and np.allclose(g.points()[:, 0], 3.4)


def test_the_sector_query_is_sector_reduce_on_the_same_points():
    robot, spec = laser("youbot")
    scene = Scene.from_dict({"obstacles": [
        {"type": "box", "center": [0.0, 0.45, 0.5], "size": [3.0, 0.1, 1.0]},
        {"type": "box", "center": [0.6, -0.4, 0.5], "size": [0.3, 0.2, 1.0], "yaw": 0.5}]})
    rs = RobotScanner(robot, scene, spec=spec, seed=0)
    g = ObstacleGrid(robot.footprint, rs.scanner.angles, rs.offset, spec.range_min, spec.range_max)
    q = robot.neutral()
    for k in range(30):
        q[:3] = (-0.5 + 0.02 * k, 0.0, 0.05 * math.sin(k / 5))
        g.update(0.05 * k, q[:3], rs.scan(q).ranges)
    d_i, sectors = 0.3, 8
    got = g.sector_points(q[:3], d_i, sectors)
    pts = g.points().copy()
    assert np.array_equal(got, sector_points(q, pts, robot.footprint, d_i, sectors))
    c, s = math.cos(q[2]), math.sin(q[2])
    pb = (pts - q[:2]) @ np.array([[c, -s], [s, c]])
    d, cb, _ = footprint_distance(pb, robot.footprint)
    keep = sector_reduce(cb, d, np.asarray(robot.footprint.center), sectors, d_i)
    assert len(keep) >= 3 and np.allclose(got, pts[keep], rtol=0, atol=1e-12)


def test_bad_input_changes_nothing_and_says_why():
    g = grid()
    g.update(0.0, (0.0, 0.0, 0.0), wall_ranges(1.5))
    n = g.count
    assert "301 ranges" in g.update(0.1, (0.0, 0.0, 0.0), np.ones(5))
    assert "not finite" in g.update(0.1, (math.nan, 0.0, 0.0), wall_ranges(2.0))
    assert g.count == n


def test_jit_and_reference_agree():
    robot, spec = laser("hsr")
    rs = RobotScanner(robot, Scene.from_dict({"obstacles": [
        {"type": "box", "center": [1.2, 0.3, 0.5], "size": [0.4, 2.0, 1.0], "yaw": 0.2}]}), spec=spec, seed=1)
    grids = [ObstacleGrid(robot.footprint, rs.scanner.angles, rs.offset, spec.range_min, spec.range_max)
             for _ in range(2)]
    q = robot.neutral()
    for k in range(8):
        q[:3] = (0.1 * k, 0.05 * k, 0.1 * k)
        ranges = rs.scan(q).ranges
        for g, update in zip(grids, (og.grid_update, reference(og.grid_update))):
            sx, sy, syaw = compose(q[:3], g.offset)
            n = beams_to_points(ranges, g._cos, g._sin, g.range_min, g.range_max, sx, sy, syaw, g._hits, g._beam)
            update(g._pos, g._slot, g._key, g._xy, g._seen, g._mark, g._count, g._count[1], 0.1 * k, ranges,
                   g._cos, g._sin, g._a0, g._inc, g.range_min, g.range_max, g.clear_range, True, g.margin, g.decay,
                   sx, sy, syaw, g._hits[:n], q[0], q[1], 0.5 * g.size, g.resolution)
            g._count[1] += 1
    a, b = grids
    assert a.count == b.count > 0
    assert np.array_equal(a._slot[:a.count], b._slot[:b.count]) and np.array_equal(a._pos, b._pos)
    assert np.allclose(a.points(), b.points(), rtol=0, atol=1e-12)
    before = a.count
    for g, clear in zip(grids, (og.grid_clear_footprint, reference(og.grid_clear_footprint))):  # the base on the box
        clear(g._pos, g._slot, g._key, g._xy, g._seen, g._mark, g._count, 1.05, 0.3, 0.2, g._radius, *g._footprint)
    assert 0 < a.count == b.count < before
    assert np.array_equal(a._pos, b._pos) and np.array_equal(a.points(), b.points())


@pytest.mark.parametrize("bad", [{"resolution": 0.0}, {"size": -1.0}, {"decay": math.inf}, {"margin": -0.01}])
def test_bad_parameters_are_refused(bad):
    from wbqp.errors import InputError

    with pytest.raises(InputError):
        grid(**bad)
