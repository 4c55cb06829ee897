"""A planar 2D laser scanner: vectorised ray casting against the scene's cross-section at the scan plane.

The scan plane is the scanner frame's x-y plane, assumed horizontal (a base laser). A :class:`Scanner` is built once
from a :class:`~wbqp.robots.spec.ScannerSpec`, a :class:`~wbqp.world.scene.Scene` and the plane height z [m] above the
floor; it keeps the scene's cross-section at that height (every primitive whose closed z-range contains z: boxes as
rotated rectangles, cylinders as circles; a table's top only when the plane crosses the slab, its legs below it) and
all work arrays, so :meth:`Scanner.scan` allocates no arrays when given ``out`` (numpy's transient broadcasting
buffer aside).

Beam k leaves the scanner origin o = (x, y) in the world direction theta_k = yaw + a_k, with a_k the spec's angles.
Its range is the nearest intersection t >= 0 of o + t (cos theta_k, sin theta_k) with any shape
(:func:`ray_rectangles` and :func:`ray_circles`); a scanner origin inside a shape gives t = 0. Then, in this order:

1. Gaussian noise: r_k <- r_k + noise * N(0, 1) (only when ``spec.noise`` > 0),
2. the range window (REP 117): r_k > range_max (or no shape on the beam) is **+inf** (no return within range: the
   beam crossed free space up to range_max), r_k < range_min is **-inf** (something nearer than range_min: an
   object against the window, or the scanner inside an obstacle, where every beam reads 0),
3. dropout: each beam independently is **NaN** (an invalid reading, proves nothing) with probability
   ``spec.dropout``.

Only ``Scan.ranges`` carries +inf, -inf and NaN; ``Scan.points_world`` has a NaN row for every beam without a
finite range (there is no point to draw or to avoid). ``None``/``null`` never appears; the CLI's JSON spells the
three values as strings. An object nearer than range_min still occludes what is behind it (its beam is -inf).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np

from wbqp.errors import InputError
from wbqp.robots.scanner import scanner_mount
from wbqp.robots.spec import ScannerSpec
from wbqp.scan.polar import compose
from wbqp.world.scene import CrossSection, Scene


@dataclass
class Scan:
    """One scan. ``angles`` (n,) [rad] in the scanner frame; ``ranges`` (n,) [m] with REP 117's values (+inf: no
    return within range_max, -inf: nearer than range_min, NaN: invalid; module docstring); ``points_world`` (n, 3)
    hit points in the world frame (z = the scan plane height), NaN rows for the beams without a finite range;
    ``stamp`` the time [s] of the measurement (the closed loop sets it before each scan; a scanner that knows
    when it measured overwrites it), NaN = unknown."""

    angles: np.ndarray
    ranges: np.ndarray
    points_world: np.ndarray
    stamp: float = math.nan

    @property
    def valid(self) -> np.ndarray:
        """Boolean mask (n,) of the beams that returned a range within the window (finite: a hit point)."""
        return np.isfinite(self.ranges)

    def hit_points(self, dims: int = 3) -> np.ndarray:
        """The world points (k, dims) of the beams that returned (dims 2: x, y only; 3: x, y, z)."""
        return self.points_world[self.valid, :dims]

    def points_scanner(self) -> np.ndarray:
        """Hit points (n, 2) in the scanner frame, (r cos a, r sin a); NaN rows for the beams without a hit."""
        r = np.where(np.isfinite(self.ranges), self.ranges, np.nan)
        return np.column_stack((r * np.cos(self.angles), r * np.sin(self.angles)))


def ray_rectangles(ox: float, oy: float, dx: np.ndarray, dy: np.ndarray, section: CrossSection) -> np.ndarray:
    """Distance t (m, n) along each ray o + t d (unit d (n,), columns) to each rotated rectangle (rows); inf = miss.

    Slab method in the rectangle's frame: with o', d' the origin and direction rotated by -yaw_j about the centre,
    t_near = max_i min((+-h_i - o'_i) / d'_i), t_far = min_i max(...), t = max(t_near, 0); hit when t <= t_far
    (t = 0 when the origin is inside).
    """
    m, n = len(section.rect_names), dx.shape[0]
    out = np.empty((m, n))
    _ray_rectangles(ox, oy, dx, dy, section.rect_center, section.rect_half, np.cos(section.rect_yaw)[:, None],
                    np.sin(section.rect_yaw)[:, None], _RectBuffers(m, n), out)
    return out


def ray_circles(ox: float, oy: float, dx: np.ndarray, dy: np.ndarray, section: CrossSection) -> np.ndarray:
    """Distance t (k, n) along each ray o + t d (unit d (n,), columns) to each circle (rows); inf = miss.

    With w = o - c and b = d . w, cc = |w|^2 - r^2, disc = b^2 - cc: hit in front when cc >= 0, b < 0, disc >= 0, at
    t = cc / (sqrt(disc) - b) (the cancellation-free form of -b - sqrt(disc)); t = 0 when the origin is inside.
    """
    k, n = len(section.circ_names), dx.shape[0]
    out = np.empty((k, n))
    _ray_circles(ox, oy, dx, dy, section.circ_center, section.circ_radius[:, None], _CircBuffers(k, n), out)
    return out


class _RectBuffers:
    """Work arrays of :func:`_ray_rectangles` for m rectangles and n beams."""

    def __init__(self, m: int, n: int):
        self.dxr, self.dyr, self.a, self.b, self.c, self.d = (np.empty((m, n)) for _ in range(6))
        self.mask = np.empty((m, n), dtype=bool)
        self.wx, self.wy, self.ox, self.oy, self.lo, self.hi, self.tmp = (np.empty((m, 1)) for _ in range(7))


class _CircBuffers:
    """Work arrays of :func:`_ray_circles` for k circles and n beams."""

    def __init__(self, k: int, n: int):
        self.b, self.disc, self.tmp = (np.empty((k, n)) for _ in range(3))
        self.mask, self.behind = np.empty((k, n), dtype=bool), np.empty((k, n), dtype=bool)
        self.wx, self.wy, self.cc, self.r2 = (np.empty((k, 1)) for _ in range(4))
        self.inside = np.empty((k, 1), dtype=bool)


def _ray_rectangles(ox: float, oy: float, dx: np.ndarray, dy: np.ndarray, center: np.ndarray, half: np.ndarray,
                    cos_yaw: np.ndarray, sin_yaw: np.ndarray, w: _RectBuffers, out: np.ndarray) -> None:
    """:func:`ray_rectangles` into preallocated arrays: ``cos_yaw``/``sin_yaw`` (m, 1), ``w`` work buffers,
    ``out`` (m, n)."""
    # origin in each rectangle's frame: o' = R(-yaw) (o - c), columns (m, 1)
    np.subtract(ox, center[:, :1], out=w.wx)
    np.subtract(oy, center[:, 1:], out=w.wy)
    np.multiply(cos_yaw, w.wx, out=w.ox)
    np.multiply(sin_yaw, w.wy, out=w.tmp)
    w.ox += w.tmp
    np.multiply(cos_yaw, w.wy, out=w.oy)
    np.multiply(sin_yaw, w.wx, out=w.tmp)
    w.oy -= w.tmp
    # directions in each rectangle's frame: d'x = cos dx + sin dy, d'y = cos dy - sin dx  (m, n)
    np.multiply(cos_yaw, dx, out=w.dxr)
    np.multiply(sin_yaw, dy, out=w.a)
    w.dxr += w.a
    np.multiply(cos_yaw, dy, out=w.dyr)
    np.multiply(sin_yaw, dx, out=w.a)
    w.dyr -= w.a
    with np.errstate(all="ignore"):
        # x slab: a = (-hx - o'x) / d'x, b = (hx - o'x) / d'x; y slab: c, d likewise
        np.reciprocal(w.dxr, out=w.dxr)
        np.negative(half[:, :1], out=w.lo)
        w.lo -= w.ox
        np.subtract(half[:, :1], w.ox, out=w.hi)
        np.multiply(w.lo, w.dxr, out=w.a)
        np.multiply(w.hi, w.dxr, out=w.b)
        np.reciprocal(w.dyr, out=w.dyr)
        np.negative(half[:, 1:], out=w.lo)
        w.lo -= w.oy
        np.subtract(half[:, 1:], w.oy, out=w.hi)
        np.multiply(w.lo, w.dyr, out=w.c)
        np.multiply(w.hi, w.dyr, out=w.d)
        # fmin/fmax ignore the NaN of 0 * inf (a ray grazing a slab plane from on it)
        np.fmin(w.a, w.b, out=w.dxr)
        np.fmax(w.a, w.b, out=w.a)
        np.fmin(w.c, w.d, out=w.b)
        np.fmax(w.c, w.d, out=w.c)
        np.fmax(w.dxr, w.b, out=out)  # t_near
        np.fmin(w.a, w.c, out=w.d)  # t_far
    np.maximum(out, 0.0, out=out)
    np.greater(out, w.d, out=w.mask)
    np.putmask(out, w.mask, np.inf)


def _ray_circles(ox: float, oy: float, dx: np.ndarray, dy: np.ndarray, center: np.ndarray, radius: np.ndarray,
                 w: _CircBuffers, out: np.ndarray) -> None:
    """:func:`ray_circles` into preallocated arrays: ``radius`` (k, 1), ``w`` work buffers, ``out`` (k, n)."""
    np.subtract(ox, center[:, :1], out=w.wx)
    np.subtract(oy, center[:, 1:], out=w.wy)
    np.multiply(w.wx, w.wx, out=w.cc)
    np.multiply(w.wy, w.wy, out=w.r2)
    w.cc += w.r2
    np.multiply(radius, radius, out=w.r2)
    w.cc -= w.r2
    np.multiply(w.wx, dx, out=w.b)
    np.multiply(w.wy, dy, out=w.tmp)
    w.b += w.tmp
    np.multiply(w.b, w.b, out=w.disc)
    w.disc -= w.cc
    np.less(w.disc, 0.0, out=w.mask)
    np.greater_equal(w.b, 0.0, out=w.behind)
    w.mask |= w.behind
    np.maximum(w.disc, 0.0, out=w.disc)
    np.sqrt(w.disc, out=w.disc)
    w.disc -= w.b
    with np.errstate(all="ignore"):
        np.divide(w.cc, w.disc, out=out)
    np.putmask(out, w.mask, np.inf)
    np.less(w.cc, 0.0, out=w.inside)
    np.copyto(out, 0.0, where=w.inside)


class Scanner:
    """A scanner over one scene at one plane height. Build once, call :meth:`scan` every tick.

    ``spec``: the scanner's description (angles, range window, noise, dropout). ``height``: the scan plane's z [m] in
    the world (floor = 0). ``rng``: the default random generator for noise and dropout (``seed`` when not given).
    """

    def __init__(self, spec: ScannerSpec, scene: Scene, height: float, *, seed: int = 0,
                 rng: np.random.Generator | None = None):
        if spec.beams < 1 or not 0.0 <= spec.range_min < spec.range_max or spec.noise < 0.0 \
                or not 0.0 <= spec.dropout <= 1.0:
            raise InputError(f"scanner {spec.frame}: expected beams >= 1, 0 <= range_min < range_max, noise >= 0 and "
                             f"dropout in [0, 1], got {spec}")
        self.spec = spec
        self.height = float(height)
        self.section = scene.cross_section(self.height)
        self.rng = rng if rng is not None else np.random.default_rng(seed)
        self.angles = spec.angles()
        self.angles.setflags(write=False)
        n, m, k = spec.beams, len(self.section.rect_names), len(self.section.circ_names)
        self._cos_a, self._sin_a = np.cos(self.angles), np.sin(self.angles)
        self._rect_cos = np.cos(self.section.rect_yaw)[:, None]
        self._rect_sin = np.sin(self.section.rect_yaw)[:, None]
        self._circ_radius = self.section.circ_radius[:, None]
        self._dx, self._dy, self._noise = np.empty(n), np.empty(n), np.empty(n)
        self._bad, self._bad2 = np.empty(n, dtype=bool), np.empty(n, dtype=bool)
        self._rect_t, self._circ_t = np.empty((m, n)), np.empty((k, n))
        self._rect_buf, self._circ_buf = _RectBuffers(m, n), _CircBuffers(k, n)

    def new_scan(self) -> Scan:
        """A scan whose arrays :meth:`scan` can fill in place (pass it as ``out``)."""
        n = self.spec.beams
        return Scan(self.angles, np.empty(n), np.empty((n, 3)))

    def scan(self, x: float, y: float, yaw: float, rng: np.random.Generator | None = None,
             out: Scan | None = None) -> Scan:
        """Scan from the scanner pose (x, y [m], yaw [rad]) in the world at this scanner's plane height.

        ``rng`` overrides the scanner's generator for this call. ``out`` (from :meth:`new_scan`) is filled in place
        and returned; without it a new :class:`Scan` is allocated.
        """
        scan = out if out is not None else self.new_scan()
        ranges = scan.ranges
        cy, sy = np.cos(yaw), np.sin(yaw)
        # world beam directions: cos(yaw + a) = cos a cos yaw - sin a sin yaw, sin(yaw + a) = sin a cos yaw + ...
        np.multiply(self._cos_a, cy, out=self._dx)
        np.multiply(self._sin_a, sy, out=self._noise)
        self._dx -= self._noise
        np.multiply(self._sin_a, cy, out=self._dy)
        np.multiply(self._cos_a, sy, out=self._noise)
        self._dy += self._noise
        self._cast(x, y, ranges)
        spec = self.spec
        gen = rng if rng is not None else self.rng
        if spec.noise > 0.0:
            gen.standard_normal(out=self._noise)
            self._noise *= spec.noise
            ranges += self._noise
        np.less(ranges, spec.range_min, out=self._bad)
        np.copyto(ranges, -np.inf, where=self._bad)
        np.greater(ranges, spec.range_max, out=self._bad2)
        np.copyto(ranges, np.inf, where=self._bad2)
        if spec.dropout > 0.0:
            gen.random(out=self._noise)
            np.less(self._noise, spec.dropout, out=self._bad2)
            np.copyto(ranges, np.nan, where=self._bad2)
        hit = self._bad
        np.isfinite(ranges, out=hit)
        pts = scan.points_world
        np.multiply(ranges, self._dx, out=pts[:, 0], where=hit)
        np.add(pts[:, 0], x, out=pts[:, 0], where=hit)
        np.multiply(ranges, self._dy, out=pts[:, 1], where=hit)
        np.add(pts[:, 1], y, out=pts[:, 1], where=hit)
        pts[:, 2] = self.height
        np.logical_not(hit, out=self._bad2)
        np.copyto(pts, np.nan, where=self._bad2[:, None])
        return scan


    def _cast(self, x: float, y: float, ranges: np.ndarray) -> None:
        """Exact ranges [m] (inf = no hit) of the beams ``self._dx``, ``self._dy`` from (x, y) into ``ranges``,
        against the cross-section (:func:`ray_rectangles`, :func:`ray_circles`); ``self._noise`` is scratch."""
        ranges.fill(np.inf)  # stays inf (no return) in an empty cross-section
        if self._rect_t.shape[0]:
            _ray_rectangles(x, y, self._dx, self._dy, self.section.rect_center, self.section.rect_half,
                            self._rect_cos, self._rect_sin, self._rect_buf, self._rect_t)
            np.min(self._rect_t, axis=0, out=ranges)
        if self._circ_t.shape[0]:
            _ray_circles(x, y, self._dx, self._dy, self.section.circ_center, self._circ_radius,
                         self._circ_buf, self._circ_t)
            np.min(self._circ_t, axis=0, out=self._noise)
            np.minimum(ranges, self._noise, out=ranges)


class RobotScanner:
    """A robot's base scanner over a scene: the scanner pose follows the base pose of the public q.

    The scanner frame must be rigidly attached to the base (moved by no arm joint) and horizontal; its offset
    (dx, dy, dyaw) in ``base_link`` and its height above the floor are read once from the model, so
    :meth:`scan` needs no forward kinematics: pose = (x + dx cos yaw - dy sin yaw, y + dx sin yaw + dy cos yaw,
    yaw + dyaw).
    """

    def __init__(self, robot: Any, scene: Scene, *, seed: int = 0, rng: np.random.Generator | None = None,
                 spec: ScannerSpec | None = None):
        spec = spec if spec is not None else robot.scanner
        if spec is None:
            raise InputError(f"robot {robot.name} has no scanner")
        dx, dy, z, dyaw = scanner_mount(robot, spec.frame)
        self.robot, self.offset = robot, (dx, dy, dyaw)
        self.scanner = Scanner(spec, scene, z, seed=seed, rng=rng)
        self._beam_base = (np.cos(self.scanner.angles + dyaw), np.sin(self.scanner.angles + dyaw))  # in base_link

    def pose(self, q: np.ndarray) -> tuple[float, float, float]:
        """World pose (x, y, yaw) of the scanner for the public configuration ``q``
        (:func:`~wbqp.scan.polar.compose` of the base pose and the offset)."""
        return compose(q, self.offset)

    def scan(self, q: np.ndarray, rng: np.random.Generator | None = None, out: Scan | None = None) -> Scan:
        """Scan with the robot at ``q`` (see :meth:`Scanner.scan`)."""
        return self.scanner.scan(*self.pose(q), rng=rng, out=out)

    def points_in_base(self, scan: Scan, out: np.ndarray | None = None) -> np.ndarray:
        """The scan's points (n, 2) in ``base_link`` (what a controller can use without knowing the true pose):
        p_base = (dx, dy) + R(dyaw) (r cos a, r sin a); NaN rows for the beams without a finite range. Fills ``out``
        (n, 2) if given."""
        pts = out if out is not None else np.empty((scan.ranges.shape[0], 2))
        hit = np.isfinite(scan.ranges)
        pts[~hit] = np.nan
        np.multiply(scan.ranges, self._beam_base[0], out=pts[:, 0], where=hit)
        np.multiply(scan.ranges, self._beam_base[1], out=pts[:, 1], where=hit)
        pts[:, 0] += self.offset[0]
        pts[:, 1] += self.offset[1]
        return pts
