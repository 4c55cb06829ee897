"""A laser scan's beams as points, and the planar poses they are placed with.

**Which beams are points (REP 117).** A range is a point when it is finite and within [range_min, range_max]:
+inf (no return within range), -inf (too close to measure) and NaN (invalid) are not, nor is a finite value
outside the window.

**Poses.** A planar pose a = (x [m], y [m], yaw [rad]) maps a point p of its frame to
a(p) = (x, y) + Rz(yaw) p; composing a then b (b given in a's frame)::

    a + b = (x_a + cos(yaw_a) x_b - sin(yaw_a) y_b,  y_a + sin(yaw_a) x_b + cos(yaw_a) y_b,  yaw_a + yaw_b)

(:func:`compose`); :func:`between` is its inverse in b: the pose of b in a's frame. The scanner pose in a frame is
compose(base pose, scanner offset in base_link).

**Polar -> Cartesian** (:func:`beams_to_points`): beam k at angle a_k in the scanner frame with range r_k, the
scanner at pose s in the target frame: p_k = (x_s, y_s) + r_k (cos(yaw_s + a_k), sin(yaw_s + a_k)).
"""

from __future__ import annotations

import math

import numpy as np

from wbqp.jit import kernel
from wbqp.robots.frames import wrap_angle


def compose(a: tuple[float, float, float] | np.ndarray,
            b: tuple[float, float, float] | np.ndarray) -> tuple[float, float, float]:
    """a + b (module docstring): the pose b, given in the frame of pose a, in a's parent frame; yaw wrapped to
    [-pi, pi) (:func:`compose_pose`)."""
    return compose_pose(float(a[0]), float(a[1]), float(a[2]), float(b[0]), float(b[1]), float(b[2]))


#: :func:`~wbqp.robots.frames.wrap_angle` compiled, for the kernels
_wrap_angle = kernel(wrap_angle)


@kernel
def compose_pose(xa: float, ya: float, yawa: float, xb: float, yb: float,
                 yawb: float) -> tuple[float, float, float]:
    """a + b of the module docstring for a = (xa, ya, yawa), b = (xb, yb, yawb); yaw wrapped to [-pi, pi)."""
    c = math.cos(yawa)
    s = math.sin(yawa)
    return xa + c * xb - s * yb, ya + s * xb + c * yb, _wrap_angle(yawa + yawb)


def between(a: tuple[float, float, float] | np.ndarray,
            b: tuple[float, float, float] | np.ndarray) -> tuple[float, float, float]:
    """The pose of b in the frame of a (both in one parent frame): compose(a, between(a, b)) = b. With
    d = (x_b - x_a, y_b - y_a): (Rz(yaw_a)^T d, wrap(yaw_b - yaw_a))."""
    c, s = math.cos(a[2]), math.sin(a[2])
    dx, dy = b[0] - a[0], b[1] - a[1]
    return float(c * dx + s * dy), float(-s * dx + c * dy), wrap_angle(float(b[2] - a[2]))


@kernel
def beams_to_points(ranges: np.ndarray, cos_a: np.ndarray, sin_a: np.ndarray, range_min: float, range_max: float,
                    x: float, y: float, yaw: float, out: np.ndarray, beam: np.ndarray) -> int:
    """The points of the scan ``ranges`` (n,) (beams with cos/sin of their angles ``cos_a``, ``sin_a``) seen from
    the scanner pose (x, y, yaw) (module docstring), packed in beam order into ``out`` (n, 2) with their beam
    indices in ``beam`` (n,); returns how many. cos(yaw + a) = cos a cos yaw - sin a sin yaw, sin(yaw + a) =
    sin a cos yaw + cos a sin yaw."""
    c = math.cos(yaw)
    s = math.sin(yaw)
    m = 0
    for k in range(ranges.shape[0]):
        r = ranges[k]
        if not (range_min <= r <= range_max) or not math.isfinite(r):
            continue
        out[m, 0] = x + r * (cos_a[k] * c - sin_a[k] * s)
        out[m, 1] = y + r * (sin_a[k] * c + cos_a[k] * s)
        beam[m] = k
        m += 1
    return m


#: the odd polynomial atan t = a_1 t + a_3 t^3 + ... + a_9 t^9, 0 <= t <= 1, |error| about 1e-5 rad (Abramowitz
#: and Stegun 4.4.47; 1.15e-5 measured with these 7-digit coefficients) of :func:`atan2_approx`
ATAN_COEFFS = (0.9998660, -0.3302995, 0.1801410, -0.0851330, 0.0208351)
#: [rad] the bound :func:`nearest_beam` assumes for |atan2_approx - atan2| (over eight times the polynomial's, which
#: the tests measure; the float rounding of the reduction adds a few 1e-16)
ATAN_ERROR = 1e-4
_A1, _A3, _A5, _A7, _A9 = ATAN_COEFFS


@kernel
def atan2_approx(y: float, x: float) -> float:
    """atan2(y, x) [rad] within :data:`ATAN_ERROR` (not both 0), at a fraction of libm's cost: the octant's
    ratio t = min(|x|, |y|) / max(|x|, |y|) in :data:`ATAN_COEFFS`'s polynomial, then pi/2 - atan t above the
    diagonal, pi - it for x < 0, the sign of y (signed zeros as atan2: +pi for y = +0, -pi for y = -0)."""
    ax = abs(x)
    ay = abs(y)
    swap = ay > ax
    t = ax / ay if swap else ay / ax
    z = t * t
    r = t * (_A1 + z * (_A3 + z * (_A5 + z * (_A7 + z * _A9))))
    if swap:
        r = 0.5 * math.pi - r
    if x < 0.0:
        r = math.pi - r
    return math.copysign(r, y)


@kernel
def nearest_beam(lx: float, ly: float, a0: float, inc: float, inv_inc: float, guard: float) -> int:
    """The beam nearest to the bearing of (lx, ly) (scanner frame, not the origin) among beams evenly spaced from
    ``a0`` by ``inc`` (``inv_inc`` = 1 / inc), as b = int(a inv_inc + 1/2), a = atan2(ly, lx) - a0 (+ 2 pi when
    below -inc/2): exactly that integer, the same float operations on libm's atan2 (b past the last beam for a
    bearing outside the view, never negative).

    Fast: the same formula on :func:`atan2_approx`; when a inv_inc + 1/2 (before and after the wrap) lies within
    ``guard`` = ATAN_ERROR inv_inc + 1e-9 (:func:`atan_guard`) of an integer, where the approximation's error
    could move it across one, b comes from libm's atan2 instead (2 guard of the points: under 4 % for the HSR's
    beams 5.8 mrad apart)."""
    a = atan2_approx(ly, lx) - a0
    x = a * inv_inc + 0.5
    exact = abs(x) <= guard
    if x < 0.0:
        x = (a + 2.0 * math.pi) * inv_inc + 0.5
    f = x - math.floor(x)
    if exact or f <= guard or f >= 1.0 - guard:
        a = math.atan2(ly, lx) - a0
        if a < -0.5 * inc:
            a += 2.0 * math.pi
        return int(a * inv_inc + 0.5)
    return int(x)


@kernel
def angle_bin(y: float, x: float, offset: float, scale: float, guard: float) -> int:
    """int((atan2(y, x) + offset) scale) for (atan2 + offset) >= 0 (the bin of a bearing, ``scale`` bins per
    radian): exactly that integer, fast as :func:`nearest_beam` (:func:`atan2_approx`, libm's atan2 within
    ``guard`` = :func:`atan_guard` (scale) of a bin's edge)."""
    t = (atan2_approx(y, x) + offset) * scale
    f = t - math.floor(t)
    if f <= guard or f >= 1.0 - guard:
        return int((math.atan2(y, x) + offset) * scale)
    return int(t)


@kernel
def atan_guard(scale: float) -> float:
    """How far from an integer a coordinate of ``scale`` units per radian computed with :func:`atan2_approx` can
    be from the one computed with atan2: ATAN_ERROR scale, and 1e-9 for the rounding of coordinates up to 1e4 (the
    ``guard`` of :func:`nearest_beam`, with scale = 1 / inc, and of :func:`angle_bin`)."""
    return ATAN_ERROR * scale + 1e-9
