"""The edge extrapolation's kernels (issue 23: one pass, wbqp.jit) against the numpy code they replaced (kept
here as the oracle): the same virtual points on scans of a doorway and a corridor from many poses, the straight
stretch's rule, and what a REP 117 value proves empty."""

from __future__ import annotations

import math

import numpy as np
import pytest
from drive import seen_free

from wbqp.jit import reference
from wbqp.robots import load_robot
from wbqp.robots.scanner import scanner_offset
from wbqp.scan import edges
from wbqp.scan.polar import compose
from wbqp.sim import RobotScanner
from wbqp.world import Scene
from wbqp.world.footprint import footprint_distance, footprint_params

SCENES = {
    "doorway": {"obstacles": [
        {"type": "box", "center": [1.05, 1.45, 0.5], "size": [0.1, 2.0, 1.0]},
        {"type": "box", "center": [1.05, -1.45, 0.5], "size": [0.1, 2.0, 1.0]},
        {"type": "box", "center": [3.0, 0.0, 0.5], "size": [0.1, 6.0, 1.0]}]},
    "corridor": {"obstacles": [
        {"type": "box", "center": [0.0, 0.45, 0.3], "size": [8.0, 0.1, 0.6]},
        {"type": "box", "center": [0.0, -0.45, 0.3], "size": [8.0, 0.1, 0.6]}]},
}


def old_edge_stretch(points: np.ndarray, max_gap: float, longest: float,
                 straight: float = 0.001) -> tuple[np.ndarray, float] | None:
    """The straight stretch of surface at the end of ``points`` (k, 2; the last point is the end hit p_0, the
    others in order away from it): (unit direction (2,) in which it goes on, its length L [m]), or None.

    From p_0 back over hits closer than ``max_gap`` to their neighbour, the stretch ends at the farthest hit p_j
    (at most ``longest`` [m] from p_0) such that every hit between lies within ``straight`` [m] of the chord
    p_j p_0; the direction is (p_0 - p_j) / L, L = |p_0 - p_j|. So a corner inside the tail (a door jamb's face
    turning into the wall's) ends the stretch at the corner, and L, hence the extrapolated length, changes
    continuously as the robot moves. (The old rule took the direction from the last two hits, a few millimetres
    apart: at a door jamb it swung by tens of degrees from one tick to the next, and a 0.8 m line with it: the
    TIAGo of issue 27 wedged at a jamb, its nearest point jumping between 1 and 17 mm while the base moved 2 mm.)"""
    k = points.shape[0]
    end_x, end_y = float(points[-1, 0]), float(points[-1, 1])
    m = 1  # the connected tail within ``longest``: points[k - m:], walked in Python (a few hits, not the scan)
    while m < k:
        px, py = float(points[k - 1 - m, 0]), float(points[k - 1 - m, 1])
        qx, qy = float(points[k - m, 0]), float(points[k - m, 1])
        if math.hypot(qx - px, qy - py) >= max_gap:
            break
        m += 1
        if math.hypot(end_x - px, end_y - py) > longest:
            break
    if m < 2:
        return None
    P = points[k - m:][::-1]  # P[0] = p_0, then away from it
    chord = P[0] - P[1:]  # (m - 1, 2): chord j (to P[j + 1])
    L = np.hypot(chord[:, 0], chord[:, 1])
    u = chord / np.maximum(L, 1e-300)[:, None]
    rel = P[None, :, :] - P[1:, None, :]  # rel[j, i] = P[i] - P[j + 1]
    dev = np.abs(rel[:, :, 0] * u[:, None, 1] - rel[:, :, 1] * u[:, None, 0])
    dev[np.arange(m)[None, :] >= np.arange(1, m)[:, None]] = 0.0  # only the hits between p_0 and p_j count
    bent = np.flatnonzero(dev.max(axis=1) > straight)
    j = (int(bent[0]) if bent.shape[0] else m - 1) - 1  # the last chord before the first bent one
    if j < 0 or L[j] <= 1e-9:
        return None
    return u[j], float(L[j])


def old_extrapolate_edges(points: np.ndarray, length: float, step: float, max_gap: float,
                      keep=None) -> np.ndarray:
    """Virtual points continuing the surface seen at both ends of a scan (``points`` (k, 2) in beam order).

    A scanner with a limited field of view (the youBot's front laser: +-90 deg) sees a wall beside the base only
    up to the edge of its view; the base's rear can still turn or slide into the part it does not see. The surface
    seen at an end of the scan (:func:`edge_stretch`: its straight stretch of connected hits, of length L) is
    assumed to go on in its direction: points every ``step`` [m] beyond the end hit, up to min(``length``,
    ``16.0`` L) [m] (a surface is continued at most sixteen times as far as it was seen straight: the shipped
    0.8 m from a straight stretch of 5 cm). ``keep(points) -> mask`` (optional) tells which virtual points are
    possible: each line ends before its first impossible point (a surface does not go on through space the laser
    saw free, nor through the robot: two hits on either side of a door jamb's corner point diagonally across the
    doorway). Returns the virtual points (m, 2) (empty when neither end qualifies)."""
    if points.shape[0] < 2 or length <= 0.0:
        return points[:0]
    t = np.arange(1, int(length / step) + 1) * step
    lines = []
    for chain in (points, points[::-1]):
        edge = old_edge_stretch(chain, max_gap, length / 16.0)
        if edge is not None:
            u, stretch = edge
            lines.append(chain[-1] + t[t <= 16.0 * stretch, None] * u)
    lines = [line for line in lines if line.shape[0]]
    if not lines:
        return points[:0]
    both = np.concatenate(lines)
    if keep is None:
        return both
    ok = keep(both)  # one test for both lines; each ends before its first impossible point
    out, start = [], 0
    for line in lines:
        bad = np.flatnonzero(~ok[start:start + line.shape[0]])
        out.append(line[:bad[0]] if bad.shape[0] else line)
        start += line.shape[0]
    return np.concatenate(out)


def _kernel_points(fn, hits, q, robot, scan, length=0.8):
    kind, cx, cy, a, b = footprint_params(robot.footprint)
    sx, sy, syaw = compose(q, scanner_offset(robot))
    ang = scan.angles
    inc = (ang[-1] - ang[0]) / (ang.shape[0] - 1)
    out = np.zeros((200, 2))
    m = fn(hits, length, 0.02, 0.1, q[0], q[1], q[2], kind, cx, cy, a, b, sx, sy, syaw, ang[0], inc, scan.ranges,
           robot.scanner.range_max, 0.02, out)
    return out[:m]


def _oracle_points(hits, q, robot, scan, length=0.8):
    pose = compose(q, scanner_offset(robot))

    def possible(points_w):
        c, s = math.cos(q[2]), math.sin(q[2])
        pb = (points_w - q[:2]) @ np.array([[c, -s], [s, c]])
        d = footprint_distance(pb, robot.footprint)[0]
        return (d >= 0.0) & ~seen_free(points_w, pose, scan.angles, scan.ranges, free_range=robot.scanner.range_max)

    return old_extrapolate_edges(hits, length, 0.02, 0.1, possible)


@pytest.mark.parametrize("name", ["youbot", "hsr"])
@pytest.mark.parametrize("scene", sorted(SCENES))
def test_the_kernel_gives_the_points_of_the_numpy_code(name, scene):
    robot = load_robot(name)
    scanner = RobotScanner(robot, Scene.from_dict(SCENES[scene]), seed=1)
    rng = np.random.default_rng(7)
    lines = 0
    for _ in range(60):
        q = robot.neutral()
        q[:3] = [rng.uniform(0.3, 1.0), rng.uniform(-0.2, 0.2), rng.uniform(-0.6, 0.6)]
        scan = scanner.scan(q)
        hits = scan.points_world[np.isfinite(scan.ranges), :2]
        got = _kernel_points(edges.edge_points, hits, q, robot, scan)
        want = _oracle_points(hits, q, robot, scan)
        assert got.shape == want.shape
        np.testing.assert_allclose(got, want, rtol=0, atol=1e-12)
        lines += got.shape[0] > 0
    assert lines >= 20  # the comparison saw lines


def test_the_kernels_equal_their_python_reference():
    robot = load_robot("youbot")
    scanner = RobotScanner(robot, Scene.from_dict(SCENES["doorway"]), seed=2)
    q = robot.neutral()
    q[:3] = [0.8, 0.05, 0.3]
    scan = scanner.scan(q)
    hits = scan.points_world[np.isfinite(scan.ranges), :2]
    a = _kernel_points(edges.edge_points, hits, q, robot, scan)
    b = _kernel_points(reference(edges.edge_points), hits, q, robot, scan)
    assert a.shape[0] > 0
    np.testing.assert_array_equal(a, b)


def test_edge_stretch_follows_the_last_straight_leg():
    """Hits 1 cm apart along a wall, then around a corner: the direction is the wall's, the stretch ends at the
    corner; a stretch a few millimetres long gives a line sixteen times as long, not the full length."""
    wall = np.column_stack((np.arange(0.0, 0.30, 0.01), np.zeros(30)))  # along +x, the end hit last
    ux, uy, length = edges.edge_stretch(wall, False, 0.1, 0.05, 0.001)
    assert (ux, uy) == pytest.approx((1.0, 0.0), abs=1e-12)
    assert 0.05 <= length <= 0.06
    corner = np.concatenate([wall, [[0.29, 0.005], [0.29, 0.01]]])  # the last two hits turn along +y
    ux, uy, length = edges.edge_stretch(corner, False, 0.1, 0.05, 0.001)
    assert (ux, uy) == pytest.approx((0.0, 1.0), abs=1e-9)
    assert length == pytest.approx(0.01, abs=1e-9)  # from the corner hit (0.29, 0) to the end
    ux, uy, length = edges.edge_stretch(wall[::-1].copy(), True, 0.1, 0.05, 0.001)  # the same chain, reversed
    assert (ux, uy) == pytest.approx((1.0, 0.0), abs=1e-12) and 0.05 <= length <= 0.06
    assert edges.edge_stretch(np.array([[0.0, 0.0], [0.2, 0.0]]), False, 0.1, 0.05, 0.001)[2] == 0.0  # a gap


def test_what_each_rep117_value_proves_empty():
    """A point 0.5 m out on each of four beams: a hit at 1 m passed through it, +inf (no return within range_max)
    did too when a free range is given, NaN (invalid) and -inf (blocked at the window) never."""
    angles = np.array([-0.3, -0.1, 0.1, 0.3])
    ranges = np.array([1.0, np.inf, np.nan, -np.inf])
    inc = 0.2
    for free_range, expect in ((math.nan, [True, False, False, False]), (5.6, [True, True, False, False])):
        got = [edges.seen_free(0.5 * math.cos(a), 0.5 * math.sin(a), 0.0, 0.0, 0.0, -0.3, inc, ranges, free_range,
                               0.02) for a in angles]
        assert got == expect
    assert not edges.seen_free(6.0 * math.cos(-0.1), 6.0 * math.sin(-0.1), 0.0, 0.0, 0.0, -0.3, inc, ranges, 5.6,
                               0.02)  # beyond range_max: not seen
