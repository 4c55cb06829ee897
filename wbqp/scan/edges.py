"""A surface seen at an edge of a front laser's view, continued beyond it (issue 19; issue 27's straight stretch), and
what a scan saw to be empty (REP 117 evidence).

A front laser (the youBot's +-90 degrees, the HSR's) never sees the part of a wall beside and behind the base that
it did not pass: at the start of a run beside a wall, or driving backwards along one, the base's rear can turn or
slide into it. :func:`edge_points` continues the straight stretch seen at each end of the scan; the base
dampers add those virtual points for the tick (``extrapolate``), ending each line before the first point the scan
saw empty (:func:`seen_free`) or inside the footprint. The obstacle grid (``wbqp.scan.obstacle_grid``) remembers what
the laser did see; only this guards what it never saw (``tests/qp/test_qp_obstacles.py``: the youBot in a corridor
with targets beside and behind it). Kernels (``wbqp.jit``): one pass over the few hits at each end of the scan.
"""

from __future__ import annotations

import math

import numpy as np

from wbqp.jit import kernel
from wbqp.world.footprint import point_footprint

#: how many times the straight stretch of surface a scan shows at its end :func:`edge_points` continues it,
#: and [m] how far the hits of that stretch may stray from its chord at least (a corner ends the stretch; a noisy
#: scanner's three standard deviations when larger)
EDGE_RATIO, EDGE_STRAIGHT = 16.0, 0.001


@kernel
def edge_stretch(points: np.ndarray, reverse: bool, max_gap: float, longest: float,
                 straight: float) -> tuple[float, float, float]:
    """The straight stretch of surface at the end of the chain ``points`` (k, 2) (``reverse``: the chain is the
    points in reverse order): (unit direction x, y in which it goes on, its length L [m]); L = 0: none.

    The chain's last point is the end hit p_0, the others in order away from it. From p_0 back over hits closer
    than ``max_gap`` to their neighbour, the stretch ends at the farthest hit p_j (at most ``longest`` [m] from p_0,
    the first beyond it included) such that every hit between lies within ``straight`` [m] of the chord p_j p_0;
    the direction is (p_0 - p_j) / L, L = |p_0 - p_j|. So a corner inside the tail (a door jamb's face turning into
    the wall's) ends the stretch at the corner, and L, hence the extrapolated length, changes continuously as the
    robot moves. (The rule before issue 27 took the direction from the last two hits, a few millimetres apart: at
    a door jamb it swung by tens of degrees from one tick to the next, and a 0.8 m line with it: the TIAGo of
    issue 27 wedged at a jamb, its nearest point jumping between 1 and 17 mm while the base moved 2 mm.)"""
    k = points.shape[0]
    if k < 2:
        return 0.0, 0.0, 0.0
    last = 0 if reverse else k - 1  # chain[i] = points[k - 1 - i] reversed, points[i] otherwise
    step = 1 if reverse else -1  # P[i] = chain[k - 1 - i] = points[last + step * i]
    end_x = points[last, 0]
    end_y = points[last, 1]
    m = 1  # the connected tail within ``longest``: P[0..m-1]
    while m < k:
        p = last + step * m
        q = last + step * (m - 1)
        if math.hypot(points[q, 0] - points[p, 0], points[q, 1] - points[p, 1]) >= max_gap:
            break
        m += 1
        if math.hypot(end_x - points[p, 0], end_y - points[p, 1]) > longest:
            break
    if m < 2:
        return 0.0, 0.0, 0.0
    bent = m - 1
    for j in range(m - 1):  # chord j: from P[j + 1] to P[0]
        pj = last + step * (j + 1)
        cx = end_x - points[pj, 0]
        cy = end_y - points[pj, 1]
        length = math.hypot(cx, cy)
        ux = cx / max(length, 1e-300)
        uy = cy / max(length, 1e-300)
        worst = 0.0
        for i in range(j + 1):  # the hits between p_0 and p_j
            pi = last + step * i
            dev = abs((points[pi, 0] - points[pj, 0]) * uy - (points[pi, 1] - points[pj, 1]) * ux)
            worst = max(worst, dev)
        if worst > straight:
            bent = j
            break
    j = bent - 1  # the last chord before the first bent one
    if j < 0:
        return 0.0, 0.0, 0.0
    pj = last + step * (j + 1)
    cx = end_x - points[pj, 0]
    cy = end_y - points[pj, 1]
    length = math.hypot(cx, cy)
    if length <= 1e-9:
        return 0.0, 0.0, 0.0
    return cx / length, cy / length, length


@kernel
def seen_free(px: float, py: float, sx: float, sy: float, syaw: float, a0: float, inc: float, ranges: np.ndarray,
              free_range: float, margin: float) -> bool:
    """Whether the scan saw the world point (px, py) empty: the beam nearest to its bearing from the scanner at
    (sx, sy, syaw) (within half a beam spacing; beams evenly spaced from ``a0`` by ``inc`` in the scanner frame)
    passed through it, by more than ``margin`` [m] beyond its projection on the beam. A beam passed through the
    point when it returned a hit farther along it, or, with ``free_range`` [m] finite (range_max), when it read +inf
    (REP 117: no return within range_max) and the point is nearer than ``free_range``. A NaN beam (invalid) and a
    -inf beam (blocked at the window) never clear anything, and points beyond the field of view are never free."""
    b = ranges.shape[0]
    rx = px - sx
    ry = py - sy
    a = math.atan2(ry, rx) - (syaw + a0)
    a = (a + 0.5 * inc) % (2.0 * math.pi) - 0.5 * inc  # bearing from the first beam, in [-inc/2, 2 pi - inc/2)
    idx = np.rint(a / inc)
    if idx > b - 1:
        return False
    along = math.hypot(rx, ry) * math.cos(a - idx * inc)
    r = ranges[int(idx)]
    if r == math.inf:
        r = free_range
    return r > along + margin


@kernel
def edge_points(points: np.ndarray, length: float, step: float, max_gap: float, x: float, y: float, yaw: float,
                kind: int, cx: float, cy: float, fa: float, fb: float, sx: float, sy: float, syaw: float, a0: float,
                inc: float, ranges: np.ndarray, free_range: float, margin: float, out: np.ndarray) -> int:
    """Virtual points continuing the surface seen at both ends of a scan (``points`` (k, 2), the hits in beam order)
    into ``out``; returns how many.

    A scanner with a limited field of view (the youBot's front laser: +-90 deg) sees a wall beside the base only
    up to the edge of its view; the base's rear can still turn or slide into the part it does not see. The surface
    seen at an end of the scan (:func:`edge_stretch`: its straight stretch of connected hits, of length L, looked
    for within ``length`` / ``EDGE_RATIO``) is assumed to go on in its direction: points every ``step`` [m] beyond
    the end hit, up to min(``length``, ``EDGE_RATIO`` L) [m] (the shipped 0.8 m from a straight stretch of 5 cm),
    first from the last hit, then from the first. Each line ends before its first impossible point: inside the
    footprint at the base pose (x, y, yaw) (the footprint as ``wbqp.world.footprint.footprint_params``: a surface
    does not go on through the robot), or seen empty by the scan (:func:`seen_free` from the scanner pose
    (sx, sy, syaw), +inf beams clearing up to ``free_range``: two hits on either side of a door jamb's corner point
    diagonally across the doorway, whose beams return nothing)."""
    if points.shape[0] < 2 or length <= 0.0:
        return 0
    c = math.cos(yaw)
    s = math.sin(yaw)
    n_t = int(length / step)
    m = 0
    for reverse in (False, True):
        ux, uy, stretch = edge_stretch(points, reverse, max_gap, length / EDGE_RATIO, EDGE_STRAIGHT)
        if stretch <= 0.0:
            continue
        e = 0 if reverse else points.shape[0] - 1
        for i in range(1, n_t + 1):
            t = i * step
            if t > EDGE_RATIO * stretch:
                break
            px = points[e, 0] + t * ux
            py = points[e, 1] + t * uy
            rx = px - x
            ry = py - y
            d, _, _, _, _ = point_footprint(c * rx + s * ry, -s * rx + c * ry, kind, cx, cy, fa, fb)
            if not d >= 0.0 or seen_free(px, py, sx, sy, syaw, a0, inc, ranges, free_range, margin):
                break
            out[m, 0] = px
            out[m, 1] = py
            m += 1
    return m
