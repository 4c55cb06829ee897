"""The obstacle memory: a rolling occupancy grid in the odom frame with the semantics of nav2's obstacle layer.

Each scan, in this order (:meth:`ObstacleGrid.update`):

1. **forgetting**: a cell not marked for ``decay`` seconds is emptied, and so is a cell that left the window (the
   square of side ``size`` centred on the base);
2. **clearing**: a remembered point p is removed when a beam saw through it: the beam nearest its bearing from the
   scanner (within half a beam spacing; the beams evenly spaced from a0 by inc) returned farther than p's
   projection on it plus ``margin`` (r_b > |p - o| cos(theta_p - theta_b) + margin), for points within
   ``clear_range`` of the scanner. A beam with no return (+inf, REP 117) clears up to range_max only with
   ``clear_no_return`` (REP 117 leaves open whether +inf means "nothing in range" or "no echo"); NaN, -inf and
   ranges outside the window clear nothing. A point between two beams that both passed it is cleared by the nearer
   one; a point no beam passed stays;
3. **marking**: every return within ``mark_range`` marks its cell with its **exact position** (the nearest to the
   scanner when several returns of one scan fall in one cell): the grid deduplicates points, it does not quantise
   them (a cell centre would move a wall by up to res / sqrt 2);
4. **footprint clearing**: points inside the base's footprint (signed distance < 0,
   :func:`~wbqp.world.footprint.point_footprint`) are removed.

Storage: every cell of global index (floor(x / res), floor(y / res)) has the slot (index mod N) of an N x N map
(N the power of two at or above ceil(size / res) + 2, so no two cells of the window share a slot and mod N is a
bit mask) to its entry in packed arrays of the occupied
cells (slot, cell index, point, time marked, scan marked), which the per-scan passes read in order; nothing is
allocated after construction. Queries: :meth:`ObstacleGrid.points_within` (the occupied points within a
radius) and :meth:`ObstacleGrid.sector_points` (the base dampers' reduction,
:func:`~wbqp.world.footprint.sector_points`: the closest point of each footprint sector within d_i).
"""

from __future__ import annotations

import math

import numpy as np

from wbqp.errors import InputError
from wbqp.jit import kernel
from wbqp.robots.spec import Footprint
from wbqp.scan.polar import atan_guard, beams_to_points, compose_pose, nearest_beam
from wbqp.world.footprint import footprint_params, footprint_radius, point_footprint, sector_points

#: how many constants :func:`grid_scan` reads from its ``config`` (:attr:`ObstacleGrid.config`)
GRID_CONSTANTS = 20


class ObstacleGrid:
    """Rolling obstacle memory (module docstring).

    ``footprint``: the base's outline in ``base_link``. ``angles`` (n,) [rad]: the beam angles in the scanner frame
    (evenly spaced); ``offset`` (dx [m], dy [m], dyaw [rad]): the scanner's pose in ``base_link``; ``range_min``,
    ``range_max`` [m]: the laser's window. ``resolution`` [m], ``size`` [m] (window side), ``mark_range`` and
    ``clear_range`` [m] (default range_max), ``clear_no_return``, ``decay`` [s], ``margin`` [m]: module docstring.
    """

    def __init__(self, footprint: Footprint, angles: np.ndarray, offset: tuple[float, float, float],
                 range_min: float, range_max: float, *, resolution: float = 0.025, size: float = 5.0,
                 mark_range: float | None = None, clear_range: float | None = None, clear_no_return: bool = False,
                 decay: float = 10.0, margin: float = 0.02):
        a = np.asarray(angles, dtype=float)
        if a.ndim != 1 or a.shape[0] < 2 or not np.all(np.isfinite(a)):
            raise InputError(f"obstacle grid: expected at least 2 finite beam angles, got {a.shape}")
        inc = (a[-1] - a[0]) / (a.shape[0] - 1)
        if not inc > 0.0 or not np.allclose(np.diff(a), inc, rtol=1e-6, atol=1e-9):
            raise InputError("obstacle grid: expected evenly spaced, increasing beam angles")
        values = {"resolution": resolution, "size": size, "decay": decay}
        for name, v in values.items():
            if not (math.isfinite(v) and v > 0.0):
                raise InputError(f"obstacle grid: expected {name} > 0, got {v}")
        if not (math.isfinite(margin) and margin >= 0.0) or not 0.0 <= range_min < range_max:
            raise InputError("obstacle grid: expected margin >= 0 and 0 <= range_min < range_max")
        self.footprint = footprint
        self.offset = tuple(float(v) for v in offset)
        self.range_min, self.range_max = float(range_min), float(range_max)
        self.resolution, self.size = float(resolution), float(size)
        self.decay, self.margin = float(decay), float(margin)
        self.mark_range = float(mark_range) if mark_range is not None else self.range_max
        self.clear_range = float(clear_range) if clear_range is not None else self.range_max
        self.clear_no_return = bool(clear_no_return)
        self._a0, self._inc = float(a[0]), float(inc)
        self._cos, self._sin = np.cos(a), np.sin(a)
        self._beams = a.shape[0]
        n = 1 << (math.ceil(self.size / self.resolution) + 1).bit_length()
        self.slots = n
        self._pos = np.full((n, n), -1, dtype=np.int64)  # slot -> entry, -1 when empty
        self._slot = np.zeros(n * n, dtype=np.int64)  # entries: slot i * n + j
        self._key = np.zeros((n * n, 2), dtype=np.int64)  # cell index (floor(x / res), floor(y / res))
        self._xy = np.zeros((n * n, 2))  # the point [m], odom
        self._seen = np.zeros(n * n)  # when last marked [s]
        self._mark = np.zeros(n * n, dtype=np.int64)  # the update that last marked it
        self._count = np.zeros(2, dtype=np.int64)  # occupied entries, updates made
        self._out = np.zeros((n * n, 2))
        self._hits = np.zeros((a.shape[0], 2))
        self._beam = np.zeros(a.shape[0], dtype=np.int64)
        self._radius = footprint_radius(footprint)
        self._footprint = footprint_params(footprint)
        #: the :data:`GRID_CONSTANTS` constants of :func:`grid_scan`, in the order of its docstring
        self.config = np.array([*self.offset, self.range_min, self.range_max, min(self.range_max, self.mark_range),
                                self.clear_range, float(self.clear_no_return), self.margin, self.decay, self._a0,
                                self._inc, 0.5 * self.size, self.resolution, self._radius, *self._footprint])
        #: the arrays :func:`grid_scan` updates, in its order (the grid's storage: module docstring)
        self.state = (self._pos, self._slot, self._key, self._xy, self._seen, self._mark, self._count)

    def reset(self) -> None:
        """Forget every point."""
        self._pos.fill(-1)
        self._count.fill(0)

    @property
    def count(self) -> int:
        """Occupied cells."""
        return int(self._count[0])

    def update(self, stamp: float, base: tuple[float, float, float] | np.ndarray, ranges: np.ndarray) -> str:
        """One scan (module docstring) taken at time ``stamp`` [s] with the base at ``base`` (x, y, yaw) in odom.
        Returns "" or, for input it cannot use (then nothing changes), the reason."""
        r = np.asarray(ranges, dtype=float)
        if r.shape != (self._beams,):
            return f"obstacle grid: expected {self._beams} ranges, got shape {r.shape}"
        b = np.asarray(base, dtype=float).reshape(-1)
        if b.shape != (3,) or not (math.isfinite(b[0]) and math.isfinite(b[1]) and math.isfinite(b[2])
                                   and math.isfinite(stamp)):
            return f"obstacle grid: base pose or stamp not finite: {b.tolist()}, {stamp}"
        grid_scan(*self.state, float(stamp), r, self._cos, self._sin, self._hits, self._beam, self.config,
                  float(b[0]), float(b[1]), float(b[2]))
        return ""

    def points(self) -> np.ndarray:
        """Every remembered point (k, 2) in odom (a read-only view of the grid's entries, valid until the next
        update)."""
        view = self._xy[:self._count[0]]
        view.flags.writeable = False
        return view

    def points_within(self, centre: tuple[float, float] | np.ndarray, radius: float) -> np.ndarray:
        """The remembered points (k, 2) within ``radius`` [m] of ``centre`` (x, y) in odom (a view of a work
        array, valid until the next query)."""
        m = grid_collect(self._xy, self._count[0], float(centre[0]), float(centre[1]), float(radius), self._out)
        return self._out[:m]

    def sector_points(self, base: tuple[float, float, float] | np.ndarray, d_i: float, sectors: int) -> np.ndarray:
        """The base dampers' points: the closest remembered point of each of ``sectors`` footprint sectors within
        ``d_i`` [m] of the footprint, for the base at ``base`` (x, y, yaw) in odom
        (:func:`~wbqp.world.footprint.sector_points` on :meth:`points_within` the reach)."""
        q = np.asarray(base, dtype=float)
        pts = self.points_within(q[:2], self._radius + d_i)
        return sector_points(q, pts, self.footprint, d_i, sectors)


@kernel
def grid_scan(pos: np.ndarray, slot: np.ndarray, key: np.ndarray, xy: np.ndarray, seen: np.ndarray, mark: np.ndarray,
              count: np.ndarray, now: float, ranges: np.ndarray, cos_a: np.ndarray, sin_a: np.ndarray,
              hits: np.ndarray, beam: np.ndarray, config: np.ndarray, bx: float, by: float, byaw: float) -> int:
    """One scan ``ranges`` taken at ``now`` [s] with the base at (bx, by, byaw) (:meth:`ObstacleGrid.update`, its
    input checked): the scanner pose (:func:`~wbqp.scan.polar.compose_pose` of the offset), the returns within the
    marking range into ``hits``, ``beam`` (:func:`~wbqp.scan.polar.beams_to_points`; their number returned),
    steps 1-3 (:func:`grid_update`, as update count[1], which then goes up by one) and 4
    (:func:`grid_clear_footprint`) of the module docstring.
    ``config`` (:attr:`ObstacleGrid.config`): the offset dx, dy, dyaw; range_min, range_max, the marking range
    (at most range_max), clear_range, clear_no_return (1 or 0), margin, decay, a0, inc, the window's half side,
    the resolution, the footprint's radius and its kind, centre x, y, a, b
    (:func:`~wbqp.world.footprint.footprint_params`)."""
    sx, sy, syaw = compose_pose(bx, by, byaw, config[0], config[1], config[2])
    n = beams_to_points(ranges, cos_a, sin_a, config[3], config[5], sx, sy, syaw, hits, beam)
    grid_update(pos, slot, key, xy, seen, mark, count, count[1], now, ranges, cos_a, sin_a, config[10], config[11],
                config[3], config[4], config[6], config[7] != 0.0, config[8], config[9], sx, sy, syaw, hits[:n], bx,
                by, config[12], config[13])
    count[1] += 1
    grid_clear_footprint(pos, slot, key, xy, seen, mark, count, bx, by, byaw, config[14], int(config[15]),
                         config[16], config[17], config[18], config[19])
    return n


@kernel
def grid_update(pos: np.ndarray, slot: np.ndarray, key: np.ndarray, xy: np.ndarray, seen: np.ndarray,
                mark: np.ndarray, count: np.ndarray, tick: int, now: float, ranges: np.ndarray, cos_a: np.ndarray,
                sin_a: np.ndarray, a0: float, inc: float, range_min: float, range_max: float, clear_range: float,
                clear_no_return: bool, margin: float, decay: float, sx: float, sy: float, syaw: float,
                hits: np.ndarray, cx: float, cy: float, half: float, res: float) -> None:
    """Steps 1-3 of the module docstring for one scan ``ranges`` from the scanner pose (sx, sy, syaw), its returns
    within the marking range ``hits`` (k, 2) in beam order (:func:`~wbqp.scan.polar.beams_to_points`), the window
    centred on (cx, cy) with half side ``half``. A point's offset from the scanner in the scanner frame,
    l = Rz(syaw)^T (p - o), has the bearing a = atan2(l_y, l_x) - a0 from the first beam (+ 2 pi below -inc/2),
    its beam b = round(a / inc) (:func:`~wbqp.scan.polar.nearest_beam`) and its projection on that beam
    l . (cos a_b, sin a_b)."""
    mask = pos.shape[0] - 1  # a power of two minus one: i & mask = i mod N, also for i < 0
    beams = ranges.shape[0]
    c = math.cos(syaw)
    s = math.sin(syaw)
    inv_inc = 1.0 / inc
    guard = atan_guard(inv_inc)
    inv_res = 1.0 / res
    k = count[0] - 1
    while k >= 0:
        px = xy[k, 0]
        py = xy[k, 1]
        drop = now - seen[k] > decay or abs(px - cx) > half or abs(py - cy) > half
        if not drop:
            rx = px - sx
            ry = py - sy
            lx = c * rx + s * ry
            ly = c * ry - s * rx
            dist2 = lx * lx + ly * ly
            if 0.0 < dist2 <= clear_range * clear_range:
                b = nearest_beam(lx, ly, a0, inc, inv_inc, guard)
                if b < beams:
                    r = ranges[b]
                    along = lx * cos_a[b] + ly * sin_a[b]
                    if math.isfinite(r):
                        drop = range_min <= r <= range_max and r > along + margin
                    elif r > 0.0 and clear_no_return:  # +inf: nothing within range_max
                        drop = along + margin < range_max
        if drop:
            drop_entry(k, pos, slot, key, xy, seen, mark, count)
        k -= 1
    for h in range(hits.shape[0]):
        px = hits[h, 0]
        py = hits[h, 1]
        if abs(px - cx) > half or abs(py - cy) > half:
            continue
        gx = math.floor(px * inv_res)
        gy = math.floor(py * inv_res)
        i = gy & mask
        j = gx & mask
        e = pos[i, j]
        if e >= 0:
            if mark[e] == tick and key[e, 0] == gx and key[e, 1] == gy:
                ox = xy[e, 0] - sx
                oy = xy[e, 1] - sy
                if ox * ox + oy * oy <= (px - sx) ** 2 + (py - sy) ** 2:  # this scan's nearer return stays
                    continue
        else:
            e = count[0]
            count[0] += 1
            pos[i, j] = e
            slot[e] = i * (mask + 1) + j
        key[e, 0] = gx
        key[e, 1] = gy
        xy[e, 0] = px
        xy[e, 1] = py
        seen[e] = now
        mark[e] = tick


@kernel
def drop_entry(e: int, pos: np.ndarray, slot: np.ndarray, key: np.ndarray, xy: np.ndarray, seen: np.ndarray,
               mark: np.ndarray, count: np.ndarray) -> None:
    """Empty entry ``e``: the last entry moves into its place (its slot then maps to ``e``)."""
    n_slots = pos.shape[0]
    last = count[0] - 1
    pos[slot[e] // n_slots, slot[e] % n_slots] = -1
    if e != last:
        slot[e] = slot[last]
        key[e, 0] = key[last, 0]
        key[e, 1] = key[last, 1]
        xy[e, 0] = xy[last, 0]
        xy[e, 1] = xy[last, 1]
        seen[e] = seen[last]
        mark[e] = mark[last]
        pos[slot[e] // n_slots, slot[e] % n_slots] = e
    count[0] = last


@kernel
def grid_collect(xy: np.ndarray, count: int, cx: float, cy: float, radius: float, out: np.ndarray) -> int:
    """The occupied points within ``radius`` of (cx, cy) into ``out`` (k, 2), in entry order; returns k."""
    r2 = radius * radius
    m = 0
    for k in range(count):
        dx = xy[k, 0] - cx
        dy = xy[k, 1] - cy
        if dx * dx + dy * dy <= r2:
            out[m, 0] = xy[k, 0]
            out[m, 1] = xy[k, 1]
            m += 1
    return m


@kernel
def grid_clear_footprint(pos: np.ndarray, slot: np.ndarray, key: np.ndarray, xy: np.ndarray, seen: np.ndarray,
                         mark: np.ndarray, count: np.ndarray, bx: float, by: float, byaw: float, radius: float,
                         kind: int, cx: float, cy: float, a: float, b: float) -> None:
    """Step 4 of the module docstring: empty every cell whose point lies inside the footprint (signed distance < 0,
    :func:`~wbqp.world.footprint.point_footprint`; the footprint as :func:`~wbqp.world.footprint.footprint_params`)
    at the base pose (bx, by, byaw); only the points within ``radius`` of the base origin are measured."""
    c = math.cos(byaw)
    s = math.sin(byaw)
    r2 = radius * radius
    k = count[0] - 1
    while k >= 0:
        rx = xy[k, 0] - bx
        ry = xy[k, 1] - by
        if rx * rx + ry * ry <= r2:
            d, _, _, _, _ = point_footprint(c * rx + s * ry, -s * rx + c * ry, kind, cx, cy, a, b)
            if d < 0.0:
                drop_entry(k, pos, slot, key, xy, seen, mark, count)
        k -= 1
