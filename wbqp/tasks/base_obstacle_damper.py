"""Base-obstacle velocity dampers from scanner points against the footprint (SPEC 5).

For an obstacle point p (world) at signed distance d from the footprint (negative inside), with closest footprint
point c and unit normal n pointing from the obstacle to the robot (n = (c - p) / |c - p| outside), the distance
rate is d' = n^T J_c qd, J_c the 2 x nv Jacobian of the body point c (base rotation included):
J_c qd = [xdot - yawdot r_y, ydot + yawdot r_x], r = R(yaw) c_b the world offset of c from the base origin.
The velocity damper keeps d above the safety distance d_s::

    n^T J_c qd >= -xi (d - d_s) / (d_i - d_s)      for every row with d < d_i (influence distance)

written as G qd <= h with G = -n^T J_c, h = xi (d - d_s) / (d_i - d_s). Rows are reduced to one per angular
sector of the footprint (sectors of the closest footprint point's bearing from the footprint centre; the closest
obstacle point of each sector).
"""

from __future__ import annotations

import functools
import math

import numpy as np

from wbqp.errors import InputError
from wbqp.robots.spec import Footprint
from wbqp.tasks.base import DamperInfo, Inequality, RowConstraint, ScanUse, TickContext, n_columns

_RECTANGLES: dict[tuple[float, float], tuple[np.ndarray, np.ndarray]] = {}


def _rectangle_constants(fp: Footprint) -> tuple[np.ndarray, np.ndarray]:
    """(-h, h) of a rectangle footprint, h its half sizes (computed once per size: hashing the size tuple costs
    a tenth of hashing the dataclass)."""
    got = _RECTANGLES.get(fp.size)
    if got is None:
        h = np.array([fp.size[0] / 2.0, fp.size[1] / 2.0])
        got = _RECTANGLES[tuple(fp.size)] = (-h, h)
    return got


def footprint_distance(points_b: np.ndarray, fp: Footprint) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Signed distance of points (k, 2) in ``base_link`` to the footprint, the closest footprint points (k, 2) and
    unit normals (k, 2) from the obstacle towards the robot (both in ``base_link``).

    Rectangle (half sizes h): c = clip(p - centre, -h, h) outside; inside, the projection onto the nearest edge;
    n = (c - p)/|c - p| outside, (p - c)/|p - c| inside (both equal minus the outward normal of the nearest
    edge). Circle (radius r): d = |p - centre| - r, c = centre + r u, n = -u, u = (p - centre)/|p - centre|.
    The one footprint distance of wbqp: the base dampers' rows, their reduction and the edge extrapolation's test.
    """
    rel = points_b - np.asarray(fp.center)
    if fp.kind == "circle":
        rho = np.maximum(np.hypot(rel[:, 0], rel[:, 1]), 1e-12)
        u = rel / rho[:, None]
        return rho - fp.radius, fp.radius * u + np.asarray(fp.center), -u
    lo, h = _rectangle_constants(fp)
    c = np.maximum(rel, lo)
    np.minimum(c, h, out=c)
    diff = c - rel
    dist = np.hypot(diff[:, 0], diff[:, 1])
    if dist.shape[0] and dist.min() >= 1e-12:  # every point outside (the usual case): n = (c - p) / d
        diff /= dist[:, None]
        if fp.center != (0.0, 0.0):
            c += np.asarray(fp.center)
        return dist, c, diff
    qxy = np.abs(rel) - h
    inside = (qxy[:, 0] < 0.0) & (qxy[:, 1] < 0.0)
    # inside: push the nearer axis onto its edge
    xnear = inside & (qxy[:, 0] >= qxy[:, 1])
    ynear = inside & ~xnear
    sgn = np.where(rel >= 0.0, 1.0, -1.0)
    c[xnear, 0] = sgn[xnear, 0] * h[0]
    c[ynear, 1] = sgn[ynear, 1] * h[1]
    diff = c - rel
    dist = np.hypot(diff[:, 0], diff[:, 1])
    on_edge = dist < 1e-12
    n = np.where(inside[:, None], -diff, diff) / np.maximum(dist, 1e-12)[:, None]
    if np.any(on_edge):  # on the boundary: minus the outward normal of the nearer edge
        ex = qxy[:, 0] >= qxy[:, 1]
        n_edge = np.where(ex[:, None], [[-1.0, 0.0]] * sgn[:, :1], [[0.0, -1.0]] * sgn[:, 1:])
        n[on_edge] = n_edge[on_edge]
    d = np.where(inside, -dist, dist)
    return d, c + np.asarray(fp.center), n


def sector_reduce(points_b: np.ndarray, d: np.ndarray, center: np.ndarray, sectors: int,
                  limit: float = math.inf) -> np.ndarray:
    """Indices of the closest point (smallest ``d``, only points with d < ``limit`` count) in each of ``sectors``
    equal angular sectors around ``center`` (base_link), sorted by sector; sectors without such points are skipped.
    The resolver passes the closest *footprint* points, so that a sector is a part of the footprint (a corner, the
    middle of a side): a wall along the side of a rectangle then keeps one row at the front corner and one at the
    rear corner, and turning the base cannot swing the unconstrained corner into it.

    Vectorised over the points within ``limit``: sorted by (sector, distance, index), the first of each sector (the
    first of equal distances)."""
    near = np.flatnonzero(d < limit)  # only these can be a sector's row
    if near.shape[0] == 0:
        return near
    ang = np.arctan2(points_b[near, 1] - center[1], points_b[near, 0] - center[0])
    ang += math.pi
    ang *= sectors / (2.0 * math.pi)
    sec = ang.astype(np.intp)
    np.minimum(sec, sectors - 1, out=sec)
    order = np.lexsort((d[near], sec))  # by sector, then distance, then index (stable): a sector's first is its row
    sec = sec[order]
    first = np.flatnonzero(np.diff(sec, prepend=-1))
    return near[order[first]]


def footprint_radius(fp: Footprint) -> float:
    """Radius [m] of the smallest circle about the base origin containing the footprint."""
    cx, cy = abs(fp.center[0]), abs(fp.center[1])
    if fp.kind == "circle":
        return math.hypot(cx, cy) + fp.radius
    return math.hypot(cx + fp.size[0] / 2.0, cy + fp.size[1] / 2.0)


def densify(points: np.ndarray, max_gap: float, pieces: int) -> np.ndarray:
    """``points`` (k, 2) in scan order plus ``pieces - 1`` evenly spaced points on every segment between consecutive
    points closer than ``max_gap`` [m] (the surface between two beams' hits). A scan samples a wall beside the base
    at a grazing angle only every few centimetres, so the nearest hit can be much farther than the wall; the
    interpolated points bound that error by the segment length / (2 pieces)."""
    if points.shape[0] < 2 or max_gap <= 0.0 or pieces < 2:
        return points
    a, b = points[:-1], points[1:]
    seg = b - a
    close = np.hypot(seg[:, 0], seg[:, 1]) < max_gap
    if not np.any(close):
        return points
    t = np.arange(1, pieces) / pieces
    extra = a[close][:, None, :] + t[None, :, None] * seg[close][:, None, :]
    return np.concatenate([points, extra.reshape(-1, 2)])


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


def _scan_in_base(q: np.ndarray, points_w: np.ndarray, fp: Footprint, d_i: float, max_gap: float, pieces: int):
    """The points of a scan that matter, in ``base_link``: (pb (k, 2), (d (k,), cb (k, 2), nb (k, 2)), rot, d_min)
    with the signed distances, closest footprint points and normals of :func:`footprint_distance`, rot = R(yaw), d_min
    the smallest distance seen (inf without points). A radius test drops far points of a full scan; points within
    d_i + max_gap are :func:`densify`-ed (in their order). pb is None when nothing is within reach."""
    c, s = math.cos(q[2]), math.sin(q[2])
    rot = np.array([[c, -s], [s, c]])  # R(yaw)
    if points_w.shape[0] == 0:
        return None, None, rot, math.inf
    rel = points_w - q[:2]
    if points_w.shape[0] > 64:  # a cheap radius test first on a full scan
        reach = footprint_radius(fp) + d_i + max_gap
        rel = rel[np.einsum("ij,ij->i", rel, rel) < reach * reach]
        if rel.shape[0] == 0:
            return None, None, rot, math.inf
    pb = rel @ rot  # world offsets -> base_link: R(yaw)^T (p - b), row-wise
    dist = footprint_distance(pb, fp)
    if max_gap > 0.0 and pieces > 1:
        pb = densify(pb[dist[0] < d_i + max_gap], max_gap, pieces)
        if pb.shape[0] == 0:
            return None, None, rot, float(dist[0].min())
        dist = footprint_distance(pb, fp)
    return pb, dist, rot, float(dist[0].min())


def sector_points(q: np.ndarray, points_w: np.ndarray, fp: Footprint, d_i: float, sectors: int,
                  max_gap: float = 0.0, pieces: int = 1) -> np.ndarray:
    """The reduction of a scan alone: the world points (k <= ``sectors``, 2) that :func:`damper_rows` keeps (the
    closest point of each footprint sector within d_i), in sector order. :func:`damper_rows` with
    ``reduce=False`` on them gives the same rows as :func:`damper_rows` on the whole scan."""
    pb, dist, rot, d_min = _scan_in_base(q, points_w, fp, d_i, max_gap, pieces)
    if pb is None or d_min >= d_i:
        return points_w[:0]
    d, cb, _ = dist
    return q[:2] + pb[sector_reduce(cb, d, fp.center, sectors, d_i)] @ rot.T


def damper_rows(q: np.ndarray, points_w: np.ndarray, fp: Footprint, d_s: float, d_i: float, xi: float,
                sectors: int, G: np.ndarray, h: np.ndarray, base_col: int = 0, max_gap: float = 0.0,
                pieces: int = 1, reduce: bool = True, dt: float | None = None) -> tuple[Inequality, float]:
    """Velocity-damper rows (module docstring) for the world points ``points_w`` (k, 2) at the base pose q[:3].

    Points within d_i + max_gap are first :func:`densify`-ed (in their order). Writes up to ``sectors`` rows into
    ``G`` (columns base_col..base_col + 2 are xdot, ydot, yawdot; the other columns are never written and must be
    zero) and ``h``; returns (the rows as views, the smallest signed distance seen [m], inf without points).
    With ``reduce`` False the points are taken as already reduced (:func:`sector_points`): one row per point within
    d_i, the first ``sectors`` of them.
    """
    pb, dist, rot, d_min = _scan_in_base(q, points_w, fp, d_i, max_gap, pieces)
    if pb is None or d_min >= d_i:
        return Inequality(G[:0], h[:0]), d_min
    d, cb, nb = dist
    if reduce:
        keep = sector_reduce(cb, d, fp.center, sectors, d_i)
    elif d.shape[0] <= sectors and d.max() < d_i:  # already reduced, every point in range: all of them
        keep = None
    else:
        keep = np.flatnonzero(d < d_i)[:sectors]
    if keep is not None:
        d, cb, nb = d[keep], cb[keep], nb[keep]
    k = d.shape[0]
    # G = -n_w^T J_c = [-n_w, -(r_w x n_w)]: n_w = R n_b, and the 2-D cross product is the same in base_link axes
    Gk = G[:k]
    np.matmul(nb, -rot.T, out=Gk[:, base_col:base_col + 2])
    Gk[:, base_col + 2] = nb[:, 0] * cb[:, 1] - nb[:, 1] * cb[:, 0]
    hk = h[:k]
    np.subtract(d, d_s, out=hk)
    hk *= damper_gain(xi, d_s, d_i, dt)
    return Inequality(Gk, hk), d_min


def damper_gain(xi: float, d_s: float, d_i: float, dt: float | None = None) -> float:
    """The velocity damper's gain [1/s]: h = gain (d - d_s) with gain = xi / (d_i - d_s), at most 1 / dt (with the
    control period ``dt``), so that no xi lets one tick's approach cross d_s: d' dt >= -gain dt (d - d_s) >= -(d - d_s)
    (xi above (d_i - d_s) / dt, 25 m/s for the shipped distances at 100 Hz, would otherwise overshoot)."""
    gain = xi / (d_i - d_s)
    return gain if dt is None or dt <= 0.0 else min(gain, 1.0 / dt)


class PointMemory:
    """The last ``size`` scans (one kept every ``stride`` ticks) of obstacle points in the odom frame, so that the
    dampers also hold for obstacles the scanner no longer sees (a front laser is blind behind and beside the rear
    of the base). ``size`` 0 keeps nothing. At most ``width`` points per stored scan.

    A stored scan keeps only its points within ``radius`` [m] of the base (``centre`` at the time of storing): the
    caller sets it so that no farther point can come within reach of a row before it is forgotten (the reach of
    the rows plus the distance the base can travel in the memory's lifetime), so pruning changes no row, and the
    per-tick work (the free-space test of every remembered point) scales with the points near the robot, not
    with the room."""

    def __init__(self, size: int, stride: int, width: int):
        self.size, self.stride, self.width = int(size), max(int(stride), 1), int(width)
        self._buf = np.full((self.size, self.width, 2), np.nan)
        self._virtual = np.zeros((self.size, self.width), dtype=bool)
        self._count = np.zeros(self.size, dtype=np.intp)
        self._tick = 0

    def reset(self) -> None:
        self._buf[:] = np.nan
        self._virtual[:] = False
        self._count[:] = 0
        self._tick = 0

    @property
    def lifetime(self) -> int:
        """Ticks a stored point is remembered at most."""
        return self.size * self.stride

    def points(self, current: np.ndarray, store: bool = True, seen_free=None, centre=None,
               radius: float = math.inf, virtual: int = 0) -> np.ndarray:
        """``current`` (k, 2) together with the remembered points; stores ``current`` every ``stride`` ticks (when
        ``store``; only its first ``width`` points, and of those the ones within ``radius`` of ``centre`` (x, y)).
        The last ``virtual`` rows of ``current`` are virtual (extrapolated, :func:`extrapolate_edges`), the others
        hits. ``seen_free(points, virtual) -> mask``: the remembered points that the current scan saw to be empty
        are forgotten (an obstacle that moved, a point placed by odometry drift or by the edge extrapolation),
        ``virtual`` (bool) telling which kind the points are (the two kinds are cleared by different evidence:
        :class:`BaseObstacleDamper`)."""
        if self.size == 0:
            return current
        if store and self._tick % self.stride == 0:
            i = (self._tick // self.stride) % self.size
            kept = current[:self.width]
            flags = np.arange(kept.shape[0]) >= current.shape[0] - virtual
            if centre is not None and math.isfinite(radius) and kept.shape[0]:
                rel = kept - centre
                near = np.einsum("ij,ij->i", rel, rel) < radius * radius
                kept, flags = kept[near], flags[near]
            k = kept.shape[0]
            self._buf[i, :k] = kept
            self._virtual[i, :k] = flags
            self._buf[i, k:self._count[i]] = np.nan
            self._count[i] = k
        self._tick += 1
        slots = [(i, c) for i, c in enumerate(self._count.tolist()) if c]
        if not slots:
            return current
        old = np.concatenate([self._buf[i, :c] for i, c in slots])
        keep = ~np.isnan(old[:, 0])
        if seen_free is not None:
            virt = np.concatenate([self._virtual[i, :c] for i, c in slots])
            for kind in (False, True):
                idx = np.flatnonzero(keep & (virt == kind))
                if idx.shape[0]:
                    keep[idx[seen_free(old[idx], kind)]] = False
        if not keep.all():  # forgotten for good: NaN in their slots
            self._forget(~keep)
            old = old[keep]
        return np.concatenate([current, old])

    def _forget(self, mask: np.ndarray) -> None:
        """NaN over the remembered points flagged in ``mask`` (in the order of :meth:`points`)."""
        start = 0
        for i, c in enumerate(self._count.tolist()):
            if c:
                self._buf[i, :c][mask[start:start + c]] = np.nan
                start += c


class BaseObstacleDamper(DamperInfo, RowConstraint):
    """The base-obstacle constraint of SPEC 5 over the scanner points of the tick (:func:`damper_rows`).

    Parameters: ``d_s`` safety distance [m], ``d_i`` influence distance [m] (> d_s), ``xi`` damper gain [m/s]
    (approach speed allowed at d_i), ``sectors`` rows at most, ``memory`` scans remembered (one every
    ``memory_stride`` ticks, :class:`PointMemory`; 0 = only the current scan), ``max_gap`` [m] and ``pieces`` of
    :func:`densify` (``max_gap`` 0: the hits alone), ``extrapolate`` [m] of :func:`extrapolate_edges` (0: off;
    the obstacle points must then be in beam order), ``reduce`` False when the obstacle points arrive already
    reduced to one per sector (:func:`sector_points` upstream: one row per point). ``d_min`` holds the smallest
    distance of the tick. Its rows are ``relaxable``: when they cannot all be met (the base starts inside d_s, rows
    pushing from both sides) the resolver's fallback relaxes them by the smallest slack (never past d = 0 in one
    tick while x = 0 meets the bounds); limit rows never are.

    With the scan in the resolver input (ranges and angles, REP 117), remembered and extrapolated points that the
    current scan saw to be empty (:func:`seen_free`) are dropped, by evidence of their kind (issue 27):

    - a hit farther along the point's beam (by 2 cm) proves the beam passed through it: it clears both kinds;
    - a +inf beam (no return within range_max) over it clears an extrapolated (virtual) point only: an extrapolated
      wall must not close an open doorway, whose beams return nothing, while a remembered real obstacle must not be
      forgotten by a laser that returns nothing (a black or glossy surface, a fault: nav2's ``inf_is_valid: false``);
      a remembered hit goes when a hit beyond it proves it gone, or when it ages out of the memory;
    - NaN (invalid) and -inf (blocked at the window) clear nothing.

    An extrapolated line also ends where it would enter the footprint. The current hits inside the footprint are the
    robot itself (a cable, a bumper: issue 26 item 9) and are left out before anything else (``own_count``, the
    info ``own_points``); a -inf beam is an obstacle at its :attr:`BeamGeometry.t_block` place. Scan health
    (:class:`~wbqp.scan.monitor.ScanMonitor`, run by the resolver): a scan older than ``max_scan_age`` [s],
    with more than ``max_invalid`` of its beams NaN or -inf, implausible (a near surface gone from many beams at
    once) or frozen (its ranges unchanged while the base moved) is a fault; the resolver then sets the context's ``scan_ok`` False for the tick and the rows are none
    (``on_scan_fault`` "stop": the resolver holds the base) or those of the remembered points alone ("memory", the
    scan not stored); the damper declares this to the resolver by :meth:`scan_use`. ``points``: the points of the
    last tick's rows (current, extrapolated and remembered), also given to the terms after it as the context's
    ``scan_points`` (the arm's scan rows); the memory keeps them as far as the context's ``scan_reach``.

    YAML section ``base_obstacles``: the parameters above and ``relaxable`` (default true).
    """

    kind = "base_obstacles"
    keys = ("d_s", "d_i", "xi", "sectors", "memory", "memory_stride", "max_gap", "pieces", "extrapolate", "reduce",
            "max_scan_age", "max_invalid", "on_scan_fault", "relaxable")
    precedence = 40
    relaxable = True
    info_key = "d_obs"

    @classmethod
    def from_node(cls, node, robot, cols: slice, built: list) -> BaseObstacleDamper:
        node.check_keys(cls.keys)
        if (cols.start or 0) != 0:
            raise node.error(None, "no base-obstacle constraint with the base locked")
        d_s = node.number("d_s", 0.05, min=0, quantity="length")
        d_i = node.number("d_i", 0.3, min=0, quantity="length")
        if d_i <= d_s:
            raise node.error("d_i", f"a distance > d_s = {d_s}")
        xi = node.number("xi", 0.2, min=0, strict_min=True, quantity="speed")
        return cls(robot, cols, d_s=d_s, d_i=d_i, xi=xi,
                   sectors=node.integer("sectors", 8, min=1, max=MAX_SECTORS),
                   memory=node.integer("memory", 0, min=0, max=MAX_MEMORY),
                   memory_stride=node.integer("memory_stride", 5, min=1, max=MAX_MEMORY),
                   max_gap=node.number("max_gap", 0.1, min=0, quantity="length"),
                   pieces=node.integer("pieces", 4, min=1, max=MAX_PIECES),
                   extrapolate=node.number("extrapolate", 0.0, min=0, quantity="length"),
                   reduce=node.boolean("reduce", True),
                   max_scan_age=node.number("max_scan_age", 0.2, min=0, strict_min=True, quantity="duration"),
                   max_invalid=node.number("max_invalid", 0.95, min=0, max=1),
                   on_scan_fault=node.string("on_scan_fault", "stop", choices=SCAN_FAULT_MODES),
                   relaxable=node.boolean("relaxable", True))

    def __init__(self, robot, cols: slice, *, d_s: float = 0.05, d_i: float = 0.3, xi: float = 0.2,
                 sectors: int = 8, memory: int = 0, memory_stride: int = 5, max_gap: float = 0.1, pieces: int = 4,
                 extrapolate: float = 0.0, reduce: bool = True, max_scan_age: float = 0.2,
                 max_invalid: float = 0.95, on_scan_fault: str = "stop", relaxable: bool = True,
                 name: str = "base_obstacles"):
        if (cols.start or 0) != 0:
            raise InputError(f"constraint {name}: the base is locked, base-obstacle rows have no variable")
        if not 0.0 <= d_s < d_i:
            raise InputError(f"constraint {name}: need 0 <= d_s < d_i, got d_s={d_s}, d_i={d_i}")
        if xi <= 0 or sectors < 1:
            raise InputError(f"constraint {name}: need xi > 0 and sectors >= 1, got xi={xi}, sectors={sectors}")
        self.name, self.footprint = name, robot.footprint
        self.d_s, self.d_i, self.xi, self.max_rows = float(d_s), float(d_i), float(xi), int(sectors)
        self.relaxable = bool(relaxable)
        self._gain = damper_gain(self.xi, self.d_s, self.d_i)
        n = n_columns(robot, cols)
        self._G = np.zeros((self.max_rows, n))
        self._h = np.zeros(self.max_rows)
        self.d_min = math.inf
        width = robot.scanner.beams if robot.scanner is not None else 1
        self.memory = PointMemory(memory, memory_stride, width)
        self.max_gap, self.pieces, self.extrapolate = float(max_gap), int(pieces), float(extrapolate)
        self.reduce = bool(reduce)
        if on_scan_fault not in SCAN_FAULT_MODES:
            raise InputError(f"constraint {name}: on_scan_fault must be one of {SCAN_FAULT_MODES}, got {on_scan_fault!r}")
        self.max_scan_age, self.max_invalid, self.on_scan_fault = float(max_scan_age), float(max_invalid), on_scan_fault
        self.offset = scanner_offset(robot)
        self.beams = BeamGeometry(robot) if self.offset is not None else None
        self.range_max = float(robot.scanner.range_max) if robot.scanner is not None else math.inf
        self.own_count = 0
        self.points = np.zeros((0, 2))
        self._v_base = math.hypot(float(robot.v_max[0]), float(robot.v_max[1]))

    def reset(self) -> None:
        """Forget remembered points."""
        self.memory.reset()
        self.points = np.zeros((0, 2))

    def inequality(self, ctx: TickContext) -> Inequality:
        inp, q = ctx, ctx.q
        self.own_count = 0
        if not ctx.scan_ok:
            self.d_min = math.inf
            pts = self.memory.points(inp.obstacle_points[:0], store=False)
            if self.on_scan_fault == "stop":  # the base is held; the remembered points stay for the arm's rows
                self.points = ctx.scan_points = pts
                return Inequality(self._G[:0], self._h[:0])
        else:
            free = None
            ranges = inp.scan_ranges
            if self.offset is not None and ranges.shape[0] == inp.scan_angles.shape[0] > 1:
                dx, dy, dyaw = self.offset
                c, s = math.cos(q[2]), math.sin(q[2])
                pose = (q[0] + c * dx - s * dy, q[1] + s * dx + c * dy, q[2] + dyaw)
                free = functools.partial(self._seen_free, pose, inp.scan_angles, ranges)
            pts = inp.obstacle_points
            own = own_points(q, pts, self.footprint) if pts.shape[0] else None
            self.own_count = int(np.count_nonzero(own)) if own is not None else 0
            if self.own_count:
                pts = pts[~own]
            virtual = pts[:0]
            if self.extrapolate > 0.0:
                keep = None if free is None else functools.partial(self._possible, q, free)
                virtual = extrapolate_edges(pts, self.extrapolate, 0.02, self.max_gap, keep)
            if self.beams is not None and ranges.shape[0] == self.beams.beams:
                blocked = self.beams.blocked_points(ranges, q)
                if blocked.shape[0]:
                    pts = np.concatenate([pts, blocked])
            if virtual.shape[0]:
                pts = np.concatenate([pts, virtual])
            pts = self.memory.points(pts, seen_free=free, centre=q[:2], radius=self._keep_radius(ctx),
                                     virtual=virtual.shape[0])
        self.points = ctx.scan_points = pts
        self._gain = damper_gain(self.xi, self.d_s, self.d_i, ctx.dt)
        ineq, self.d_min = damper_rows(q, pts, self.footprint, self.d_s, self.d_i, self.xi,
                                       self.max_rows, self._G, self._h, max_gap=self.max_gap, pieces=self.pieces,
                                       reduce=self.reduce, dt=ctx.dt)
        return ineq

    def _keep_radius(self, ctx: TickContext) -> float:
        """How far from the base [m] a stored point can matter before the memory forgets it (:class:`PointMemory`):
        the reach of the base rows (or the context's ``scan_reach``, when a user of the points such as the arm's
        scan rows reaches farther) plus the distance the base can travel at its velocity limit in the memory's
        lifetime, with a quarter more for odometry noise."""
        travel = self._v_base * self.memory.lifetime * ctx.dt
        return max(footprint_radius(self.footprint) + self.d_i + self.max_gap, ctx.scan_reach) + 1.25 * travel

    def scan_use(self) -> ScanUse:
        """The scan monitor of :attr:`max_scan_age` and :attr:`max_invalid`; on a fault the base columns (0..2:
        the damper exists only with the base among the variables) held with ``on_scan_fault`` "stop"."""
        if self.on_scan_fault == "stop":
            return ScanUse(self.max_scan_age, self.max_invalid, slice(0, 3), "base stopped")
        return ScanUse(self.max_scan_age, self.max_invalid, None, "base on the remembered obstacles")

    def _possible(self, q: np.ndarray, free, points_w: np.ndarray) -> np.ndarray:
        """Mask of the virtual points that can be an obstacle: not seen empty (``free``) and not in the footprint."""
        c, s = math.cos(q[2]), math.sin(q[2])
        pb = (points_w - q[:2]) @ np.array([[c, -s], [s, c]])
        d, _, _ = footprint_distance(pb, self.footprint)
        return (d >= 0.0) & ~free(points_w, True)

    def _seen_free(self, pose: tuple[float, float, float], angles: np.ndarray, ranges: np.ndarray,
                   points_w: np.ndarray, virtual: bool) -> np.ndarray:
        """The points the scan saw empty (:func:`seen_free`) by the rule of their kind (class docstring): a virtual
        point by a hit beyond it or a +inf beam over it, a real one by a hit beyond it only."""
        return seen_free(points_w, pose, angles, ranges, free_range=self.range_max if virtual else None)

    def info(self) -> dict[str, float]:
        """The smallest distance of the tick (``d_obs``) and ``own_points``, the current hits inside the footprint
        that were left out (the robot seeing itself)."""
        out = super().info()
        out["own_points"] = float(self.own_count)
        return out


#: what the base-obstacle rows do while the scan is unusable (:class:`BaseObstacleDamper`)
SCAN_FAULT_MODES = ("stop", "memory")
#: YAML limits of the damper's counts: rows (one per sector; the QP's size grows with them), scans remembered
#: or the stride between them (ticks), points per joined segment
MAX_SECTORS, MAX_MEMORY, MAX_PIECES = 64, 1000, 64


class BeamGeometry:
    """The base laser's beams against the footprint, in ``base_link``, computed once per robot: what a beam's range
    says about the robot itself (issue 26 item 9, REP 117's -inf).

    Beam k leaves the scanner at o = (dx, dy) (:func:`scanner_offset`) along u_k = (cos(a_k + dyaw),
    sin(a_k + dyaw)); its hit is p_k = o + r_k u_k.

    - :meth:`own`: the beams whose hit lies inside the footprint (signed distance < 0, :func:`footprint_distance`):
      the robot seeing itself (a cable, a bumper, a mast). They are not obstacles: nav2 clears the footprint, and a
      damper row on them would push the base away from its own body for ever.
    - ``t_block`` (B,): for a -inf beam (something nearer than range_min), the range along the beam of the place of
      its first range_min nearest to the footprint but outside it (sampled every ``step`` [m]; an obstacle there is
      the worst case), NaN when that whole stretch lies inside the footprint (then it is the robot itself, or a
      collision already made). The youBot's laser stands 15 mm ahead of its footprint: t_block = 0 on every beam,
      the laser window itself. The HSR's and TIAGo's lasers sit more than range_min inside: NaN on every beam.
    - :meth:`effective`: the ranges as an obstacle distance reads them: own beams NaN, -inf beams t_block.
    """

    def __init__(self, robot, step: float = 0.001):
        spec, offset = robot.scanner, scanner_offset(robot)
        if spec is None or offset is None:
            raise InputError(f"robot {robot.name}: no horizontal base scanner")
        dx, dy, dyaw = offset
        self.footprint, self.origin = robot.footprint, np.array([dx, dy])
        ang = spec.angles() + dyaw
        self.u = np.column_stack((np.cos(ang), np.sin(ang)))
        self.beams = self.u.shape[0]
        self.radius = footprint_radius(self.footprint)
        t = np.arange(int(spec.range_min / step) + 1) * step
        pts = self.origin + t[:, None, None] * self.u[None, :, :]  # (S, B, 2)
        d = footprint_distance(pts.reshape(-1, 2), self.footprint)[0].reshape(t.shape[0], self.beams)
        d = np.where(d >= 0.0, d, np.inf)
        first = np.argmin(d, axis=0)
        self.t_block = np.where(np.isfinite(d.min(axis=0)), t[first], np.nan)
        self._pb = np.empty((self.beams, 2))

    def own(self, ranges: np.ndarray) -> np.ndarray:
        """Mask (B,) of the beams whose hit lies inside the footprint (class docstring)."""
        pb = self._pb
        with np.errstate(invalid="ignore"):
            np.multiply(ranges[:, None], self.u, out=pb)
        pb += self.origin
        hit = np.isfinite(ranges)
        near = hit & (np.einsum("ij,ij->i", pb, pb) < self.radius * self.radius)  # only these can be inside
        own = np.zeros(self.beams, bool)
        if near.any():
            own[near] = footprint_distance(pb[near], self.footprint)[0] < 0.0
        return own

    def effective(self, ranges: np.ndarray, own: np.ndarray | None = None) -> np.ndarray:
        """The ranges with the own beams (:meth:`own`, or the mask given) NaN and each -inf beam at its
        ``t_block`` (a new array)."""
        out = np.where(ranges == -np.inf, self.t_block, ranges)
        out[self.own(ranges) if own is None else own] = np.nan
        return out

    def blocked_points(self, ranges: np.ndarray, q: np.ndarray) -> np.ndarray:
        """World points (k, 2) of the -inf beams that can be an obstacle (their ``t_block`` place), for the base
        pose q[:3]."""
        k = (ranges == -np.inf) & np.isfinite(self.t_block)
        if not k.any():
            return np.zeros((0, 2))
        pb = self.origin + self.t_block[k, None] * self.u[k]
        c, s = math.cos(q[2]), math.sin(q[2])
        return q[:2] + pb @ np.array([[c, s], [-s, c]])


def own_points(q: np.ndarray, points_w: np.ndarray, fp: Footprint) -> np.ndarray:
    """Mask (k,) of the world points (k, 2) inside the footprint at the base pose q[:3] (the robot seeing itself,
    :class:`BeamGeometry`); a radius test first, the footprint distance only for the points within reach."""
    rel = points_w - q[:2]
    r = footprint_radius(fp)
    near = np.einsum("ij,ij->i", rel, rel) < r * r
    own = np.zeros(points_w.shape[0], bool)
    if near.any():
        c, s = math.cos(q[2]), math.sin(q[2])
        own[near] = footprint_distance(rel[near] @ np.array([[c, -s], [s, c]]), fp)[0] < 0.0
    return own


def scanner_offset(robot) -> tuple[float, float, float] | None:
    """(dx, dy, dyaw) of the robot's base scanner in ``base_link``, or None without a (horizontal) scanner."""
    if robot.scanner is None:
        return None
    from wbqp.robots.frames import pose_from_transform

    q0 = robot.neutral()
    q0[:3] = 0.0
    p, R = robot.frame_pose(q0, robot.scanner.frame)
    try:
        dx, dy, _, dyaw = pose_from_transform(p, R)
    except ValueError:
        return None
    return dx, dy, dyaw
