"""A planar 2D laser scanner: vectorised ray casting against the scene's cross-section at the scan plane.

The scan plane is the scanner frame's x-y plane, assumed horizontal (a base laser). A :class:`Scanner` is built once
from a :class:`~wbqp.robots.spec.ScannerSpec`, a :class:`~wbqp.world.scene.Scene` and the plane height z [m] above the
floor; it keeps the scene's cross-section at that height (every primitive whose closed z-range contains z: boxes as
rotated rectangles, cylinders as circles; a table's top only when the plane crosses the slab, its legs below it) and
all work arrays, so :meth:`Scanner.scan` allocates no arrays when given ``out`` (the casting and the steps below
are compiled kernels, :mod:`wbqp.jit`).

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
from wbqp.jit import kernel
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
    """Distance t (m, n) along each ray o + t d (unit d (n,), columns) to each rotated rectangle (rows); inf = miss
    (:func:`_ray_rectangle`)."""
    m, n = len(section.rect_names), dx.shape[0]
    out = np.empty((m, n))
    yaw = section.rect_yaw
    _ray_rectangles(float(ox), float(oy), np.asarray(dx, dtype=float), np.asarray(dy, dtype=float),
                    section.rect_center, section.rect_half, np.cos(yaw), np.sin(yaw), out)
    return out


def ray_circles(ox: float, oy: float, dx: np.ndarray, dy: np.ndarray, section: CrossSection) -> np.ndarray:
    """Distance t (k, n) along each ray o + t d (unit d (n,), columns) to each circle (rows); inf = miss
    (:func:`_ray_circle`)."""
    k, n = len(section.circ_names), dx.shape[0]
    out = np.empty((k, n))
    _ray_circles(float(ox), float(oy), np.asarray(dx, dtype=float), np.asarray(dy, dtype=float),
                 section.circ_center, section.circ_radius, out)
    return out


@kernel
def np_max(a: float, b: float) -> float:
    """numpy's ``maximum`` of two floats (NaN propagates)."""
    return a if (a >= b or math.isnan(a)) else b


@kernel
def np_min(a: float, b: float) -> float:
    """numpy's ``minimum`` of two floats (NaN propagates)."""
    return a if (a <= b or math.isnan(a)) else b


@kernel
def _np_fmax(a: float, b: float) -> float:
    """numpy's ``fmax`` of two floats (a NaN is ignored)."""
    return a if (a >= b or math.isnan(b)) else b


@kernel
def _np_fmin(a: float, b: float) -> float:
    """numpy's ``fmin`` of two floats (a NaN is ignored)."""
    return a if (a <= b or math.isnan(b)) else b


@kernel
def _reciprocal(x: float) -> float:
    """1 / x in IEEE arithmetic (numpy's ``reciprocal``): +-inf for +-0 (Python and numba raise instead)."""
    return 1.0 / x if x != 0.0 else math.copysign(math.inf, x)


@kernel
def _ray_rectangle(ox: float, oy: float, dx: float, dy: float, cx: float, cy: float, hx: float, hy: float,
                   c: float, s: float) -> float:
    """Distance t along the ray o + t d (unit d) to the rectangle (centre (cx, cy), half sizes (hx, hy), yaw with
    cos c and sin s); inf = miss.

    Slab method in the rectangle's frame: with o', d' the origin and direction rotated by -yaw about the centre,
    t_near = max_i min((+-h_i - o'_i) / d'_i), t_far = min_i max(...), t = max(t_near, 0); hit when t <= t_far
    (t = 0 when the origin is inside). min/max ignore the NaN of 0 * inf (a ray grazing a slab plane from on it).
    """
    wx = ox - cx
    wy = oy - cy
    px = c * wx + s * wy
    py = c * wy - s * wx
    rx = _reciprocal(c * dx + s * dy)
    ry = _reciprocal(c * dy - s * dx)
    a = (-hx - px) * rx
    b = (hx - px) * rx
    cc = (-hy - py) * ry
    d = (hy - py) * ry
    t_near = _np_fmax(_np_fmin(a, b), _np_fmin(cc, d))
    t_far = _np_fmin(_np_fmax(a, b), _np_fmax(cc, d))
    t = np_max(t_near, 0.0)
    return math.inf if t > t_far else t


@kernel
def _ray_circle(ox: float, oy: float, dx: float, dy: float, cx: float, cy: float, r: float) -> float:
    """Distance t along the ray o + t d (unit d) to the circle (centre (cx, cy), radius r); inf = miss.

    With w = o - c and b = d . w, cc = |w|^2 - r^2, disc = b^2 - cc: hit in front when cc >= 0, b < 0, disc >= 0, at
    t = cc / (sqrt(disc) - b) (the cancellation-free form of -b - sqrt(disc)); t = 0 when the origin is inside.
    """
    wx = ox - cx
    wy = oy - cy
    cc = wx * wx + wy * wy - r * r
    if cc < 0.0:
        return 0.0
    b = wx * dx + wy * dy
    disc = b * b - cc
    if disc < 0.0 or b >= 0.0:
        return math.inf
    return cc / (math.sqrt(disc) - b)


@kernel
def _ray_rectangles(ox: float, oy: float, dx: np.ndarray, dy: np.ndarray, center: np.ndarray, half: np.ndarray,
                    cos_yaw: np.ndarray, sin_yaw: np.ndarray, out: np.ndarray) -> None:
    """:func:`ray_rectangles` into ``out`` (m, n); ``cos_yaw``, ``sin_yaw`` (m,) of the rectangles' yaws."""
    for j in range(out.shape[0]):
        for k in range(out.shape[1]):
            out[j, k] = _ray_rectangle(ox, oy, dx[k], dy[k], center[j, 0], center[j, 1], half[j, 0], half[j, 1],
                                       cos_yaw[j], sin_yaw[j])


@kernel
def _ray_circles(ox: float, oy: float, dx: np.ndarray, dy: np.ndarray, center: np.ndarray, radius: np.ndarray,
                 out: np.ndarray) -> None:
    """:func:`ray_circles` into ``out`` (k, n)."""
    for j in range(out.shape[0]):
        for k in range(out.shape[1]):
            out[j, k] = _ray_circle(ox, oy, dx[k], dy[k], center[j, 0], center[j, 1], radius[j])


@kernel
def _cast_section(ox: float, oy: float, dx: np.ndarray, dy: np.ndarray, rect_center: np.ndarray,
                  rect_half: np.ndarray, rect_cos: np.ndarray, rect_sin: np.ndarray, circ_center: np.ndarray,
                  circ_radius: np.ndarray, ranges: np.ndarray) -> None:
    """The nearest of :func:`ray_rectangles` and :func:`ray_circles` per beam into ``ranges`` (n,): the exact
    ranges [m] of a cross-section (inf = no hit; NaN propagates as numpy's ``min`` does)."""
    for k in range(ranges.shape[0]):
        t = math.inf
        for j in range(rect_center.shape[0]):
            hit = _ray_rectangle(ox, oy, dx[k], dy[k], rect_center[j, 0], rect_center[j, 1], rect_half[j, 0],
                                 rect_half[j, 1], rect_cos[j], rect_sin[j])
            t = hit if j == 0 else np_min(t, hit)
        if circ_center.shape[0]:
            tc = math.inf
            for j in range(circ_center.shape[0]):
                hit = _ray_circle(ox, oy, dx[k], dy[k], circ_center[j, 0], circ_center[j, 1], circ_radius[j])
                tc = hit if j == 0 else np_min(tc, hit)
            t = np_min(t, tc)
        ranges[k] = t


@kernel
def _beam_directions(cos_a: np.ndarray, sin_a: np.ndarray, yaw: float, dx: np.ndarray, dy: np.ndarray) -> None:
    """World beam directions: cos(yaw + a) = cos a cos yaw - sin a sin yaw, sin(yaw + a) = sin a cos yaw +
    cos a sin yaw, into ``dx``, ``dy`` (n,)."""
    c = math.cos(yaw)
    s = math.sin(yaw)
    for k in range(dx.shape[0]):
        dx[k] = cos_a[k] * c - sin_a[k] * s
        dy[k] = sin_a[k] * c + cos_a[k] * s


@kernel
def _finish_scan(ranges: np.ndarray, noise: np.ndarray, sigma: float, range_min: float, range_max: float,
                 uniform: np.ndarray, dropout: float, x: float, y: float, height: float, dx: np.ndarray,
                 dy: np.ndarray, points: np.ndarray) -> None:
    """Steps 1 to 3 of the module docstring on the exact ``ranges`` in place (``noise``: standard normal draws,
    used when ``sigma`` > 0; ``uniform``: draws in [0, 1), used when ``dropout`` > 0), then the world points (n, 3)
    r d + (x, y) at z = ``height``, NaN rows for the beams without a finite range."""
    for k in range(ranges.shape[0]):
        r = ranges[k]
        if sigma > 0.0:
            r += noise[k] * sigma
        if r < range_min:
            r = -math.inf
        if r > range_max:
            r = math.inf
        if dropout > 0.0 and uniform[k] < dropout:
            r = math.nan
        ranges[k] = r
        if math.isfinite(r):
            points[k, 0] = r * dx[k] + x
            points[k, 1] = r * dy[k] + y
            points[k, 2] = height
        else:
            points[k, 0] = math.nan
            points[k, 1] = math.nan
            points[k, 2] = math.nan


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
        n = spec.beams
        self._cos_a, self._sin_a = np.cos(self.angles), np.sin(self.angles)
        self._rect_cos = np.cos(self.section.rect_yaw)
        self._rect_sin = np.sin(self.section.rect_yaw)
        self._dx, self._dy, self._noise, self._uniform = np.empty(n), np.empty(n), np.empty(n), np.empty(n)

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
        _beam_directions(self._cos_a, self._sin_a, float(yaw), self._dx, self._dy)
        self._cast(x, y, scan.ranges)
        spec = self.spec
        gen = rng if rng is not None else self.rng
        if spec.noise > 0.0:  # the draws in this order: the noise, then the dropout
            gen.standard_normal(out=self._noise)
        if spec.dropout > 0.0:
            gen.random(out=self._uniform)
        _finish_scan(scan.ranges, self._noise, spec.noise, spec.range_min, spec.range_max, self._uniform,
                     spec.dropout, float(x), float(y), self.height, self._dx, self._dy, scan.points_world)
        return scan

    def _cast(self, x: float, y: float, ranges: np.ndarray) -> None:
        """Exact ranges [m] (inf = no hit) of the beams ``self._dx``, ``self._dy`` from (x, y) into ``ranges``,
        against the cross-section (:func:`ray_rectangles`, :func:`ray_circles`)."""
        sec = self.section
        _cast_section(float(x), float(y), self._dx, self._dy, sec.rect_center, sec.rect_half, self._rect_cos,
                      self._rect_sin, sec.circ_center, sec.circ_radius, ranges)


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
