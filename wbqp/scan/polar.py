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
    [-pi, pi)."""
    c, s = math.cos(a[2]), math.sin(a[2])
    return (float(a[0] + c * b[0] - s * b[1]), float(a[1] + s * b[0] + c * b[1]), wrap_angle(float(a[2] + b[2])))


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
