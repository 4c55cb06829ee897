"""A surface seen at an edge of a front laser's view, continued beyond it (issue 19; issue 27's straight stretch), and
what a scan saw to be empty (REP 117 evidence).

A front laser (the youBot's +-90 degrees, the HSR's) never sees the part of a wall beside and behind the base that
it did not pass: at the start of a run beside a wall, or driving backwards along one, the base's rear can turn or
slide into it. :func:`extrapolate_edges` continues the straight stretch seen at each end of the scan; the base
dampers add those virtual points for the tick (``extrapolate``), ending each line before the first point the scan
saw empty (:func:`seen_free`) or inside the footprint. The obstacle grid (``wbqp.scan.obstacle_grid``) remembers what
the laser did see; only this guards what it never saw (``tests/qp/test_qp_obstacles.py``: the youBot in a corridor
with targets beside and behind it).
"""

from __future__ import annotations

import math

import numpy as np

#: how many times the straight stretch of surface a scan shows at its end :func:`extrapolate_edges` continues it,
#: and [m] how far the hits of that stretch may stray from its chord at least (a corner ends the stretch; a noisy
#: scanner's three standard deviations when larger)
EDGE_RATIO, EDGE_STRAIGHT = 16.0, 0.001


def edge_stretch(points: np.ndarray, max_gap: float, longest: float,
                 straight: float = EDGE_STRAIGHT) -> tuple[np.ndarray, float] | None:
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


def extrapolate_edges(points: np.ndarray, length: float, step: float, max_gap: float,
                      keep=None) -> np.ndarray:
    """Virtual points continuing the surface seen at both ends of a scan (``points`` (k, 2) in beam order).

    A scanner with a limited field of view (the youBot's front laser: +-90 deg) sees a wall beside the base only
    up to the edge of its view; the base's rear can still turn or slide into the part it does not see. The surface
    seen at an end of the scan (:func:`edge_stretch`: its straight stretch of connected hits, of length L) is
    assumed to go on in its direction: points every ``step`` [m] beyond the end hit, up to min(``length``,
    ``EDGE_RATIO`` L) [m] (a surface is continued at most sixteen times as far as it was seen straight: the shipped
    0.8 m from a straight stretch of 5 cm). ``keep(points) -> mask`` (optional) tells which virtual points are
    possible: each line ends before its first impossible point (a surface does not go on through space the laser
    saw free, nor through the robot: two hits on either side of a door jamb's corner point diagonally across the
    doorway). Returns the virtual points (m, 2) (empty when neither end qualifies)."""
    if points.shape[0] < 2 or length <= 0.0:
        return points[:0]
    t = np.arange(1, int(length / step) + 1) * step
    lines = []
    for chain in (points, points[::-1]):
        edge = edge_stretch(chain, max_gap, length / EDGE_RATIO)
        if edge is not None:
            u, stretch = edge
            lines.append(chain[-1] + t[t <= EDGE_RATIO * stretch, None] * u)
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


def seen_free(points_w: np.ndarray, pose: tuple[float, float, float], angles: np.ndarray, ranges: np.ndarray,
              margin: float = 0.02, free_range: float | None = None) -> np.ndarray:
    """Mask (k,) of the world points (k, 2) that the scan saw to be empty: the beam nearest to the point's bearing
    from the scanner (within half a beam spacing; pose (x, y, yaw) in the same frame, ``angles`` evenly spaced in
    the scanner frame) passed through the point, by more than ``margin`` [m] beyond its projection on the beam.

    A beam passed through the point when it returned a hit farther along it. With ``free_range`` [m] (range_max),
    a +inf beam (REP 117: no return within range_max) passed through every point nearer than ``free_range`` too;
    without it +inf proves nothing. A NaN beam (invalid) and a -inf beam (blocked at the window) never clear
    anything, and points beyond the field of view are never free."""
    b = angles.shape[0]
    if b < 2 or points_w.shape[0] == 0:
        return np.zeros(points_w.shape[0], bool)
    x, y, yaw = pose
    rel = points_w - (x, y)
    inc = (angles[-1] - angles[0]) / (b - 1)
    a = np.arctan2(rel[:, 1], rel[:, 0]) - (yaw + angles[0])
    a = np.mod(a + 0.5 * inc, 2.0 * math.pi) - 0.5 * inc  # bearing from the first beam, in [-inc/2, 2 pi - inc/2)
    idx = np.rint(a / inc)
    inside = idx <= b - 1
    along = np.hypot(rel[:, 0], rel[:, 1]) * np.cos(a - idx * inc)
    r = ranges[np.minimum(idx, b - 1).astype(np.intp)]
    if free_range is None:  # only hits count
        r = np.where(np.isfinite(r), r, np.nan)
    else:  # +inf: free up to range_max
        r = np.where(r == np.inf, free_range, r)
    with np.errstate(invalid="ignore"):
        return inside & (r > along + margin)
