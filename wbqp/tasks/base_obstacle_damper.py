"""Base-obstacle velocity dampers from scanner points against the footprint (SPEC 5).

For an obstacle point p (world) at signed distance d from the footprint (negative inside), with closest footprint
point c and unit normal n pointing from the obstacle to the robot (n = (c - p) / |c - p| outside), the distance
rate is d' = n^T J_c qd, J_c the 2 x nv Jacobian of the body point c (base rotation included):
J_c qd = [xdot - yawdot r_y, ydot + yawdot r_x], r = R(yaw) c_b the world offset of c from the base origin.
The velocity damper keeps d above the safety distance d_s::

    n^T J_c qd >= -xi (d - d_s) / (d_i - d_s)      for every row with d < d_i (influence distance)

written as G qd <= h with G = -n^T J_c, h = xi (d - d_s) / (d_i - d_s). Rows are reduced to one per angular
sector of the footprint (sectors of the closest footprint point's bearing from the footprint centre; the closest
obstacle point of each sector: :func:`~wbqp.world.footprint.sector_reduce`).

The points are those of the obstacle memory, an occupancy grid in the odom frame with nav2's obstacle-layer
semantics (:class:`~wbqp.scan.obstacle_grid.ObstacleGrid`), updated from each new scan at the believed base pose;
the footprint geometry is :mod:`wbqp.world.footprint`, the laser's mount :mod:`wbqp.robots.scanner`.
"""

from __future__ import annotations

import math

import numpy as np

from wbqp.errors import InputError
from wbqp.jit import kernel
from wbqp.robots.scanner import scanner_offset
from wbqp.robots.spec import Footprint
from wbqp.scan.beams import BeamGeometry, blocked_places
from wbqp.scan.edges import edge_points
from wbqp.scan.obstacle_grid import GRID_CONSTANTS, ObstacleGrid, grid_collect, grid_scan
from wbqp.scan.polar import angle_bin, atan_guard, beams_to_points, compose_pose
from wbqp.tasks.base import DamperInfo, Inequality, RowConstraint, ScanUse, TickContext, n_columns
from wbqp.world.footprint import (
    footprint_params,
    footprint_radius,
    own_mask,
    point_footprint,
)

#: YAML limit of the damper's rows (one per sector; the QP's size grows with them)
MAX_SECTORS = 64
#: per-sector scratch of :func:`sector_rows` (best distance, point index)
_SCRATCH = np.zeros((MAX_SECTORS, 2))


def damper_rows(q: np.ndarray, points_w: np.ndarray, fp: Footprint, d_s: float, d_i: float, xi: float,
                sectors: int, G: np.ndarray, h: np.ndarray, base_col: int = 0, reduce: bool = True,
                dt: float | None = None) -> tuple[Inequality, float]:
    """Velocity-damper rows (module docstring) for the world points ``points_w`` (k, 2) at the base pose q[:3].

    Writes up to ``sectors`` rows into ``G`` (columns base_col..base_col + 2 are xdot, ydot, yawdot; the other
    columns of the rows written are set to 0) and ``h``; returns (the rows as views, the smallest signed distance
    seen [m], inf without points). With ``reduce`` the rows are those of the closest point of each footprint sector
    within d_i (:func:`~wbqp.world.footprint.sector_reduce`), in sector order; without, the points are taken as
    already reduced (:func:`~wbqp.world.footprint.sector_points`): one row per point within d_i, the first
    ``sectors`` of them. More than 64 points: only those within the footprint's radius + d_i of the base origin
    count (for the smallest distance too). One pass over the points (:func:`sector_rows`).
    """
    kind, cx, cy, a, b = _footprint_params(fp)
    reach = footprint_radius(fp) + d_i if points_w.shape[0] > 64 else math.inf
    k, d_min = sector_rows(points_w, float(q[0]), float(q[1]), float(q[2]), kind, cx, cy, a, b, reach, d_s, d_i,
                           damper_gain(xi, d_s, d_i, dt), sectors, reduce, base_col, G, h, _SCRATCH)
    return Inequality(G[:k], h[:k]), d_min


_PARAMS: dict[Footprint, tuple[int, float, float, float, float]] = {}


def _footprint_params(fp: Footprint) -> tuple[int, float, float, float, float]:
    got = _PARAMS.get(fp)
    if got is None:
        got = _PARAMS[fp] = footprint_params(fp)
    return got


@kernel
def sector_rows(points_w: np.ndarray, x: float, y: float, yaw: float, kind: int, cx: float, cy: float, a: float,
                b: float, reach: float, d_s: float, d_i: float, gain: float, sectors: int, reduce: bool,
                base_col: int, G: np.ndarray, h: np.ndarray, scratch: np.ndarray) -> tuple[int, float]:
    """The rows of :func:`damper_rows` into ``G``, ``h``; returns (rows, smallest distance). Each point within
    ``reach`` of (x, y): p_b = R(yaw)^T (p - (x, y)), its footprint distance d, closest point c_b and normal n_b
    (:func:`~wbqp.world.footprint.point_footprint`), its sector from the bearing of c_b about the footprint centre
    (atan2 + pi) sectors / 2 pi (:func:`~wbqp.scan.polar.angle_bin`); the closest of each sector (the first of
    equal distances) within d_i, or with ``reduce`` False the first ``sectors`` points within d_i in order. Row:
    G = [-(R n_b)^T, n_bx c_by - n_by c_bx], h = gain (d - d_s)."""
    c = math.cos(yaw)
    s = math.sin(yaw)
    d_min = math.inf
    r2 = reach * reach
    scale = sectors / (2.0 * math.pi)
    guard = atan_guard(scale)
    for j in range(sectors):
        scratch[j, 0] = math.inf
        scratch[j, 1] = -1.0
    k = 0
    for i in range(points_w.shape[0]):
        rx = points_w[i, 0] - x
        ry = points_w[i, 1] - y
        if rx * rx + ry * ry >= r2:
            continue
        d, qx, qy, nx, ny = point_footprint(c * rx + s * ry, -s * rx + c * ry, kind, cx, cy, a, b)
        d_min = min(d_min, d)
        if not d < d_i:
            continue
        if reduce:
            sec = min(angle_bin(qy - cy, qx - cx, math.pi, scale, guard), sectors - 1)
            if d < scratch[sec, 0]:
                scratch[sec, 0] = d
                scratch[sec, 1] = i
        elif k < sectors:
            _write_row(k, d, qx, qy, nx, ny, c, s, d_s, gain, base_col, G, h)
            k += 1
    if reduce:
        for j in range(sectors):
            if scratch[j, 1] >= 0.0:
                i = int(scratch[j, 1])
                rx = points_w[i, 0] - x
                ry = points_w[i, 1] - y
                d, qx, qy, nx, ny = point_footprint(c * rx + s * ry, -s * rx + c * ry, kind, cx, cy, a, b)
                _write_row(k, d, qx, qy, nx, ny, c, s, d_s, gain, base_col, G, h)
                k += 1
    return k, d_min


#: the entries of :func:`points_tick`'s ``params`` (the damper's constants, one array: one argument to the kernel)
POINT_PARAMS = ("kind", "cx", "cy", "a", "b", "fp_radius", "d_s", "d_i", "sectors", "reduce", "leave_own")


@kernel
def points_tick(points_w: np.ndarray, q: np.ndarray, params: np.ndarray, gain: float, own: np.ndarray,
                kept: np.ndarray, G: np.ndarray, h: np.ndarray, scratch: np.ndarray) -> tuple[int, float, int]:
    """One tick of :class:`BaseObstacleDamper` on obstacle points given without ranges (world, (k, 2)) at the base
    pose q[:3], in one compiled call: (rows written into ``G``, ``h``; the smallest distance; the own points).
    ``params`` as :data:`POINT_PARAMS` (the footprint as :func:`~wbqp.world.footprint.footprint_params`).

    With ``leave_own`` the points inside the footprint are marked in ``own`` (:func:`~wbqp.world.footprint.own_mask`)
    and, when there are any, the others are copied in order into ``kept`` (both >= k long); the rows are
    :func:`sector_rows` on the points left (only those within the footprint's radius + d_i count when more than
    64), reduced when ``reduce``."""
    kind = int(params[0])
    cx, cy, a, b, fp_radius = params[1], params[2], params[3], params[4], params[5]
    d_s, d_i, sectors, reduce = params[6], params[7], int(params[8]), params[9] != 0.0
    n = points_w.shape[0]
    count = 0
    if params[10] != 0.0 and n:
        count = own_mask(q, points_w, kind, cx, cy, a, b, fp_radius, own)
    x, y, yaw = q[0], q[1], q[2]
    if count == 0:
        reach = fp_radius + d_i if n > 64 else math.inf
        rows, d_min = sector_rows(points_w, x, y, yaw, kind, cx, cy, a, b, reach, d_s, d_i, gain, sectors, reduce,
                                  0, G, h, scratch)
        return rows, d_min, 0
    m = 0
    for i in range(n):
        if not own[i]:
            kept[m, 0] = points_w[i, 0]
            kept[m, 1] = points_w[i, 1]
            m += 1
    reach = fp_radius + d_i if m > 64 else math.inf
    rows, d_min = sector_rows(kept[:m], x, y, yaw, kind, cx, cy, a, b, reach, d_s, d_i, gain, sectors, reduce, 0, G,
                              h, scratch)
    return rows, d_min, count


@kernel
def _write_row(k: int, d: float, qx: float, qy: float, nx: float, ny: float, c: float, s: float, d_s: float,
               gain: float, base_col: int, G: np.ndarray, h: np.ndarray) -> None:
    """Row k of :func:`sector_rows`: G = -n_w^T J_c = [-n_w, -(r_w x n_w)], n_w = R n_b (the 2-D cross product is
    the same in base_link axes); the row's other columns 0."""
    for j in range(G.shape[1]):
        G[k, j] = 0.0
    G[k, base_col] = -(c * nx - s * ny)
    G[k, base_col + 1] = -(s * nx + c * ny)
    G[k, base_col + 2] = nx * qy - ny * qx
    h[k] = (d - d_s) * gain


@kernel
def scan_tick(pos: np.ndarray, slot: np.ndarray, key: np.ndarray, xy: np.ndarray, seen: np.ndarray,
              mark: np.ndarray, count: np.ndarray, config: np.ndarray, stamp: float, ranges: np.ndarray,
              q: np.ndarray, reach: float, near_only: bool, gain: float, table: np.ndarray, hits: np.ndarray,
              beam: np.ndarray, out: np.ndarray, G: np.ndarray, h: np.ndarray,
              scratch: np.ndarray) -> tuple[int, float, int, int, bool]:
    """One tick of :class:`BaseObstacleDamper` on a usable scan ``ranges`` (B,) at the base pose q[:3], in one
    compiled call: (rows written into ``G``, ``h``; the smallest distance; points written into ``out``; the own
    beams; whether the grid took the scan).

    1. The own beams: t_in < r < t_out (:meth:`~wbqp.scan.beams.BeamGeometry.own`).
    2. A finite ``stamp`` [s] with a finite pose: the grid (``pos`` .. ``count``:
       :attr:`~wbqp.scan.obstacle_grid.ObstacleGrid.state`) takes the scan
       (:func:`~wbqp.scan.obstacle_grid.grid_scan`).
    3. The current hits into ``hits``, ``beam``, in beam order, the own beams left out: the grid's returns (within
       its marking range) when it took the scan, else the scan mapped here
       (:func:`~wbqp.scan.polar.beams_to_points` within the window).
    4. Into ``out``, in this order: the grid's points within ``reach`` of (x, y)
       (:func:`~wbqp.scan.obstacle_grid.grid_collect`); the current hits (with ``near_only``: those nearer than
       ``reach``); the -inf beams' places (:func:`~wbqp.scan.beams.blocked_places`); the virtual points
       (:func:`~wbqp.scan.edges.edge_points` of the current hits, ``extrapolate`` > 0).
    5. The rows on these points (:func:`sector_rows`, reduced; only the points within the footprint's radius + d_i
       count when more than 64).

    ``table`` (6, B): the beams' cos a_k, sin a_k (scanner frame), t_in, t_out
    (:attr:`~wbqp.scan.beams.BeamGeometry.t_in`, ``t_out``) and their places' x, y
    (:attr:`~wbqp.scan.beams.BeamGeometry.place`). ``config``: the grid's 20 constants
    (:attr:`~wbqp.scan.obstacle_grid.ObstacleGrid.config`: the scanner offset, the window, the beams' spacing, the
    footprint), then extrapolate [m], the footprint's radius + d_i [m], d_s, d_i [m], sectors, 1 when a -inf beam
    can have a place (else 0). ``scratch`` (sectors, 2): the rows' work array."""
    grid_config = config[:GRID_CONSTANTS]
    n_g = GRID_CONSTANTS
    extrapolate, reach_rows, d_s, d_i = config[n_g], config[n_g + 1], config[n_g + 2], config[n_g + 3]
    sectors, blocks = int(config[n_g + 4]), config[n_g + 5] != 0.0
    x = q[0]
    y = q[1]
    yaw = q[2]
    cos_a = table[0]
    sin_a = table[1]
    t_in = table[2]
    t_out = table[3]
    fresh = math.isfinite(stamp) and math.isfinite(x) and math.isfinite(y) and math.isfinite(yaw)
    sx, sy, syaw = compose_pose(x, y, yaw, grid_config[0], grid_config[1], grid_config[2])
    if fresh:
        n = grid_scan(pos, slot, key, xy, seen, mark, count, stamp, ranges, cos_a, sin_a, hits, beam, grid_config,
                      x, y, yaw)
    else:
        n = beams_to_points(ranges, cos_a, sin_a, grid_config[3], grid_config[4], sx, sy, syaw, hits, beam)
    own = 0
    kept = 0
    i = 0  # the hits are in beam order: one pass over the beams counts the own ones and drops their hits
    for k in range(ranges.shape[0]):
        inside = ranges[k] > t_in[k] and ranges[k] < t_out[k]
        if inside:
            own += 1
        if i < n and beam[i] == k:
            if not inside:
                hits[kept, 0] = hits[i, 0]
                hits[kept, 1] = hits[i, 1]
                beam[kept] = k
                kept += 1
            i += 1
    m = grid_collect(xy, count[0], x, y, reach, out)
    r2 = reach * reach
    for i in range(kept):
        rx = hits[i, 0] - x
        ry = hits[i, 1] - y
        if near_only and not rx * rx + ry * ry < r2:
            continue
        out[m, 0] = hits[i, 0]
        out[m, 1] = hits[i, 1]
        m += 1
    if blocks:
        m += blocked_places(ranges, table[4:6].T, x, y, yaw, out[m:])
    kind = int(grid_config[15])
    cx, cy, fa, fb = grid_config[16], grid_config[17], grid_config[18], grid_config[19]
    if extrapolate > 0.0:
        m += edge_points(hits[:kept], extrapolate, EDGE_STEP, EDGE_GAP, x, y, yaw, kind, cx, cy, fa, fb, sx, sy, syaw,
                         grid_config[10], grid_config[11], ranges, grid_config[4], SEEN_MARGIN, out[m:])
    rows, d_min = sector_rows(out[:m], x, y, yaw, kind, cx, cy, fa, fb, reach_rows if m > 64 else math.inf, d_s,
                              d_i, gain, sectors, True, 0, G, h, scratch)
    return rows, d_min, m, own, fresh


def damper_gain(xi: float, d_s: float, d_i: float, dt: float | None = None) -> float:
    """The velocity damper's gain [1/s]: h = gain (d - d_s) with gain = xi / (d_i - d_s), at most 1 / dt (with the
    control period ``dt``), so that no xi lets one tick's approach cross d_s: d' dt >= -gain dt (d - d_s) >= -(d - d_s)
    (xi above (d_i - d_s) / dt, 25 m/s for the shipped distances at 100 Hz, would otherwise overshoot)."""
    gain = xi / (d_i - d_s)
    return gain if dt is None or dt <= 0.0 else min(gain, 1.0 / dt)


#: what the base-obstacle rows do while the scan is unusable (:class:`BaseObstacleDamper`)
SCAN_FAULT_MODES = ("stop", "memory")
#: the YAML keys of the point memory before issue 23, and what replaced each (a user's YAML naming one is an error)
REMOVED_KEYS = {
    "memory": "removed (issue 23): the obstacle memory is an occupancy grid; set decay [s] (how long a cell not "
              "seen again is kept; 0: the current scan only), resolution [m] and window [m]",
    "memory_stride": "removed (issue 23): the obstacle grid is updated by every new scan; set decay [s]",
    "max_gap": "removed (issue 23): the obstacle grid keeps one exact hit per cell of resolution [m]; no points "
               "are put between hits (the edge extrapolation joins hits closer than 0.1 m)",
    "pieces": "removed (issue 23): the obstacle grid keeps one exact hit per cell of resolution [m]; no points are "
              "put between hits",
}
#: [m] the edge extrapolation's point spacing, and the gap between hits that ends a surface
EDGE_STEP, EDGE_GAP = 0.02, 0.1
#: [m] how far beyond a point a beam's hit must lie to prove the point empty (the obstacle grid's margin too)
SEEN_MARGIN = 0.02
#: the obstacle grid's window side in cells at most (its arrays hold about (2 window / resolution)^2 entries)
MAX_CELLS = 1024


class BaseObstacleDamper(DamperInfo, RowConstraint):
    """The base-obstacle constraint of SPEC 5 over the obstacle memory (:func:`damper_rows`).

    Parameters: ``d_s`` safety distance [m], ``d_i`` influence distance [m] (> d_s), ``xi`` damper gain [m/s]
    (approach speed allowed at d_i), ``sectors`` rows at most, ``reduce`` False when obstacle points given without
    ranges arrive already reduced to one per sector (``sector_points`` upstream: one row per point). ``d_min`` holds
    the smallest distance of the tick. Its rows are ``relaxable``: when they cannot all be met (the base starts inside
    d_s, rows pushing from both sides) the resolver's fallback relaxes them by the smallest slack (never past d = 0 in
    one tick while x = 0 meets the bounds); limit rows never are.

    **The obstacle memory** (issue 23) is an :class:`~wbqp.scan.obstacle_grid.ObstacleGrid` in the odom frame, a
    rolling ``window`` [m] square of cells of ``resolution`` [m] around the base, updated from each new scan (a
    ``scan_time`` other than the last one's; every tick for an unstamped scan) at the believed base pose q[:3]:

    - a cell not marked again for ``decay`` [s] is forgotten (``decay`` 0: the current scan only), and so is one
      that left the window;
    - a remembered point is cleared when a beam saw through it: a hit farther along its beam (by 2 cm). A +inf
      beam (REP 117: no return within range_max) clears only with ``clear_no_return`` (default false: a remembered
      obstacle is not forgotten by a laser that returns nothing, a black or glossy surface, a fault: nav2's
      ``inf_is_valid: false``); NaN (invalid) and -inf (blocked at the window) clear nothing;
    - each hit marks its cell with its exact position;
    - the footprint is cleared: the current hits inside it are the robot itself (a cable, a bumper: issue 26 item
      9), counted as ``own_count`` (the info ``own_points``), and a remembered point the base now covers goes too.

    A front laser (the youBot's +-90 degrees, the HSR's) is blind behind the base: the grid remembers what it saw
    there before, for ``decay`` seconds. The current scan's hits within reach are used too: a cell keeps one hit,
    and the nearest point of a wall to a round footprint can lie between two kept hits (up to 0.3 mm nearer than
    either at the 2.5 cm default, the HSR's base against the table of ``hsr_table_abort``); the scan samples it every
    few millimetres near the robot. What the laser never saw there (a wall beside the base at the start of a run, or
    driven past backwards) is guarded by ``extrapolate`` [m] (0: off): the straight stretch of surface seen at each
    end of the scan is continued that far, as virtual points of the tick (not remembered), each line ending before
    its first point inside the footprint or seen empty by the scan (a hit beyond it, or a +inf beam over it: an
    extrapolated wall must not close an open doorway; :mod:`wbqp.scan.edges`). The rows are written on these points
    within reach, the closest of each footprint sector. A -inf beam is an obstacle at its
    :attr:`~wbqp.scan.beams.BeamGeometry.t_block` place for the tick (not remembered). Obstacle points given without ranges (no scanner, a points-only input) are used as
    they come, without memory.

    Scan health (:class:`~wbqp.scan.monitor.ScanMonitor`, run by the resolver): a scan older than ``max_scan_age``
    [s], with more than ``max_invalid`` of its beams NaN or -inf, implausible (a near surface gone from many beams at
    once) or frozen (its ranges unchanged while the base moved) is a fault; the resolver then sets the context's
    ``scan_ok`` False for the tick, the grid is not updated and the rows are none (``on_scan_fault`` "stop": the
    resolver holds the base) or those of the remembered points alone ("memory"); the damper declares this to the resolver by :meth:`scan_use`. ``points``: the grid's points of the
    tick within the reach of the base rows or the context's ``scan_reach`` (the arm's scan rows), whichever is
    farther, also given to the terms after it as the context's ``scan_points``.

    YAML section ``base_obstacles``: the parameters above and ``relaxable`` (default true); the keys of the point
    memory before issue 23 (:data:`REMOVED_KEYS`) are errors naming what replaced them.
    """

    kind = "base_obstacles"
    keys = ("d_s", "d_i", "xi", "sectors", "resolution", "window", "decay", "clear_no_return", "extrapolate", "reduce",
            "max_scan_age", "max_invalid", "on_scan_fault", "relaxable")
    precedence = 40
    relaxable = True
    info_key = "d_obs"

    @classmethod
    def from_node(cls, node, robot, cols: slice, built: list) -> BaseObstacleDamper:
        for key, why in REMOVED_KEYS.items():
            if key in node:
                raise node.error(key, why)
        node.check_keys(cls.keys)
        if (cols.start or 0) != 0:
            raise node.error(None, "no base-obstacle constraint with the base locked")
        d_s = node.number("d_s", 0.05, min=0, quantity="length")
        d_i = node.number("d_i", 0.3, min=0, quantity="length")
        if d_i <= d_s:
            raise node.error("d_i", f"a distance > d_s = {d_s}")
        xi = node.number("xi", 0.2, min=0, strict_min=True, quantity="speed")
        resolution = node.number("resolution", 0.025, min=0, strict_min=True, max=0.5, quantity="length")
        reach = footprint_radius(robot.footprint) + d_i
        window = node.number("window", 5.0, min=2.0 * reach, strict_min=True, max=MAX_CELLS * resolution,
                             quantity="length")
        return cls(robot, cols, d_s=d_s, d_i=d_i, xi=xi,
                   sectors=node.integer("sectors", 8, min=1, max=MAX_SECTORS),
                   resolution=resolution, window=window,
                   decay=node.number("decay", 10.0, min=0, quantity="duration"),
                   clear_no_return=node.boolean("clear_no_return", False),
                   extrapolate=node.number("extrapolate", 0.0, min=0, quantity="length"),
                   reduce=node.boolean("reduce", True),
                   max_scan_age=node.number("max_scan_age", 0.2, min=0, strict_min=True, quantity="duration"),
                   max_invalid=node.number("max_invalid", 0.95, min=0, max=1),
                   on_scan_fault=node.string("on_scan_fault", "stop", choices=SCAN_FAULT_MODES),
                   relaxable=node.boolean("relaxable", True))

    def __init__(self, robot, cols: slice, *, d_s: float = 0.05, d_i: float = 0.3, xi: float = 0.2,
                 sectors: int = 8, resolution: float = 0.025, window: float = 5.0, decay: float = 10.0,
                 clear_no_return: bool = False, extrapolate: float = 0.0, reduce: bool = True, max_scan_age: float = 0.2,
                 max_invalid: float = 0.95, on_scan_fault: str = "stop", relaxable: bool = True,
                 name: str = "base_obstacles"):
        if (cols.start or 0) != 0:
            raise InputError(f"constraint {name}: the base is locked, base-obstacle rows have no variable")
        if not 0.0 <= d_s < d_i:
            raise InputError(f"constraint {name}: need 0 <= d_s < d_i, got d_s={d_s}, d_i={d_i}")
        if xi <= 0 or not 1 <= sectors <= MAX_SECTORS:
            raise InputError(f"constraint {name}: need xi > 0 and 1 <= sectors <= {MAX_SECTORS}, got xi={xi}, "
                             f"sectors={sectors}")
        if not decay >= 0.0:
            raise InputError(f"constraint {name}: need decay >= 0, got {decay}")
        self.name, self.footprint = name, robot.footprint
        self.d_s, self.d_i, self.xi, self.max_rows = float(d_s), float(d_i), float(xi), int(sectors)
        self.relaxable = bool(relaxable)
        self._gain = damper_gain(self.xi, self.d_s, self.d_i)
        n = n_columns(robot, cols)
        self._G = np.zeros((self.max_rows, n))
        self._h = np.zeros(self.max_rows)
        self.d_min = math.inf
        self.reduce = bool(reduce)
        if on_scan_fault not in SCAN_FAULT_MODES:
            raise InputError(f"constraint {name}: on_scan_fault must be one of {SCAN_FAULT_MODES}, got {on_scan_fault!r}")
        self.max_scan_age, self.max_invalid, self.on_scan_fault = float(max_scan_age), float(max_invalid), on_scan_fault
        self.offset = scanner_offset(robot)
        self.beams = BeamGeometry(robot) if self.offset is not None else None
        self.decay = float(decay)
        self.grid = None
        if self.offset is not None:
            spec = robot.scanner
            # decay 0 (the current scan only): a cell is forgotten as soon as a scan later than its own comes
            self.grid = ObstacleGrid(robot.footprint, spec.angles(), self.offset, spec.range_min, spec.range_max,
                                     resolution=resolution, size=window, clear_no_return=clear_no_return,
                                     decay=self.decay if self.decay > 0.0 else 1e-9)
        self._fp_radius = footprint_radius(self.footprint)
        self._reach = self._fp_radius + self.d_i
        # the points-only path (points_tick): its constants, the own-point mask, the points kept, its scratch
        self._params = np.array([*footprint_params(self.footprint), self._fp_radius, self.d_s, self.d_i,
                                 float(self.max_rows), float(self.reduce), float(self.offset is not None)])
        self._own = np.zeros(64, bool)
        self._kept = np.zeros((64, 2))
        self._point_scratch = np.zeros((self.max_rows, 2))
        self._gain_dt = math.nan  # the control period of self._gain
        self.extrapolate = float(extrapolate)
        # the rows as views, by count (the tick returns one of them)
        self._rows = [Inequality(self._G[:k], self._h[:k]) for k in range(self.max_rows + 1)]
        if self.grid is not None:  # the buffers of scan_tick (nothing allocated per tick)
            beams = self.beams
            n_virtual = 2 * int(self.extrapolate / EDGE_STEP) + 2
            self._table = np.ascontiguousarray(np.vstack([np.cos(robot.scanner.angles()),
                                                          np.sin(robot.scanner.angles()), beams.t_in, beams.t_out,
                                                          beams.place.T]))
            self._config = np.concatenate([self.grid.config, [
                self.extrapolate, self._reach, self.d_s, self.d_i, float(self.max_rows),
                float(np.isfinite(beams.place[:, 0]).any())]])
            self._hits, self._beam = np.zeros((beams.beams, 2)), np.zeros(beams.beams, np.int64)
            # every grid point within any reach, the current hits, the blocked places and the virtual points
            self._pts = np.zeros((self.grid.slots ** 2 + 2 * beams.beams + n_virtual, 2))
            self._scratch = np.zeros((self.max_rows, 2))
        self._stamp = math.nan
        self.own_count = 0
        self.points = np.zeros((0, 2))

    def reset(self) -> None:
        """Forget the remembered obstacles."""
        if self.grid is not None:
            self.grid.reset()
        self._stamp = math.nan
        self.points = np.zeros((0, 2))

    def inequality(self, ctx: TickContext) -> Inequality:
        return self._rows[self.rows_into(ctx, self._G, self._h)]

    def rows_into(self, ctx: TickContext, G: np.ndarray, h: np.ndarray) -> int:
        """The tick (RowConstraint.rows_into): its rows written into ``G`` (>= max_rows, n) and ``h``."""
        q = ctx.q
        self.own_count = 0
        ranges = ctx.scan_ranges
        scan = self.grid is not None and ranges.shape[0] == self.beams.beams
        if not ctx.scan_ok or scan:
            reach = max(self._reach, ctx.scan_reach)
        if not ctx.scan_ok:
            self.d_min = math.inf
            pts = self.grid.points_within(q[:2], reach).copy() if self.grid is not None else ctx.obstacle_points[:0]
            self.points = ctx.scan_points = pts
            if self.on_scan_fault == "stop":  # the base is held; the remembered points stay for the arm's rows
                return 0
            # "memory": the rows on the remembered points
            (_, hk), self.d_min = damper_rows(q, pts, self.footprint, self.d_s, self.d_i, self.xi, self.max_rows, G,
                                              h, reduce=True, dt=ctx.dt)
            self._gain_of(ctx.dt)
            return hk.shape[0]
        if scan:
            stamp = float(getattr(ctx.inp, "scan_time", math.nan))
            if not math.isfinite(stamp):
                stamp = float(ctx.inp.t)
            elif stamp == self._stamp:  # the same scan again (a laser slower than the loop): nothing new
                stamp = math.nan
            gain = self._gain_of(ctx.dt)
            k, self.d_min, m, self.own_count, fresh = scan_tick(
                *self.grid.state, self._config, stamp, ranges, q, reach, ctx.scan_reach > 0.0, gain,
                self._table, self._hits, self._beam, self._pts, G, h, self._scratch)
            if fresh:
                self._stamp = stamp
            self.points = ctx.scan_points = self._pts[:m]
            return k
        # points without ranges: as they come, without memory (with a scanner: the robot's own left out)
        pts = ctx.obstacle_points
        n = pts.shape[0]
        if self._own.shape[0] < n:  # grown to the most points seen (not per tick)
            self._own, self._kept = np.zeros(2 * n, bool), np.zeros((2 * n, 2))
        k, self.d_min, self.own_count = points_tick(pts, q, self._params, self._gain_of(ctx.dt), self._own,
                                                    self._kept, G, h, self._point_scratch)
        self.points = ctx.scan_points = self._kept[:n - self.own_count].copy() if self.own_count else pts
        return k

    def _gain_of(self, dt: float) -> float:
        """The rows' gain (:func:`damper_gain`) at the control period ``dt``, kept as ``_gain`` (computed again only
        when dt changes)."""
        if dt != self._gain_dt:
            self._gain, self._gain_dt = damper_gain(self.xi, self.d_s, self.d_i, dt), dt
        return self._gain

    def scan_use(self) -> ScanUse:
        """The scan monitor of :attr:`max_scan_age` and :attr:`max_invalid`; on a fault the base columns (0..2:
        the damper exists only with the base among the variables) held with ``on_scan_fault`` "stop"."""
        if self.on_scan_fault == "stop":
            return ScanUse(self.max_scan_age, self.max_invalid, slice(0, 3), "base stopped")
        return ScanUse(self.max_scan_age, self.max_invalid, None, "base on the remembered obstacles")

    def info(self) -> dict[str, float]:
        """The smallest distance of the tick (``d_obs``) and ``own_points``, the current hits inside the footprint
        that were left out (the robot seeing itself)."""
        if math.isfinite(self.d_min):  # DamperInfo.info's key, and own_points
            return {self.info_key: self.d_min, "own_points": float(self.own_count)}
        return {"own_points": float(self.own_count)}
