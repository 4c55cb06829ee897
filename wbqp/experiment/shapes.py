"""Synthetic demonstrations of the SPEC 7 shapes (the thesis's demonstrations are not public).

Every shape is a path from a start point ``p0`` to an end point ``p1`` (metres, ``base_link``), sampled at ``dt``
over ``duration`` seconds with a minimum-jerk progress ``s(t) = 10 u^3 - 15 u^4 + 6 u^5``, ``u = t / duration``,
so the demonstration starts and ends at rest like a human one. With ``c = p0 + s (p1 - p0)`` the chord point:

- ``parabola``:          p(s) = c + 4 s (1 - s) b                  (``b`` the bulge vector: the offset at s = 1/2)
- ``inverted_parabola``: p(s) = c - 4 s (1 - s) b
- ``straight``:          p(s) = c                                  (a straight reach)
- ``step``:              p(s) = p0 + s a + sigma(s) (p1 - p0 - a),  a = the part of p1 - p0 along ``axis``,
                         sigma(s) = 1 / (1 + exp(-(s - 1/2) / w)) rescaled to sigma(0) = 0, sigma(1) = 1
                         (travel along ``axis``, a smooth step in the other directions in the middle)
- ``square_wave``:       p(s) = c + A q(s) n,  q(s) = tanh(sin(2 pi k s) / w) / tanh(1 / w)
                         (``k`` periods of a smoothed square wave of amplitude A along the unit vector n; q(0) = q(1) = 0)

Hand-shake noise (optional, seeded): white noise low-pass filtered by a zero-phase second-order Butterworth filter
(cut-off ``shake_hz``) and scaled to the standard deviation ``shake`` [m] per axis; the end points keep the noise
(a human does not hit the same point twice).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from wbqp.errors import InputError

SHAPES = ("parabola", "inverted_parabola", "straight", "step", "square_wave")


@dataclass(frozen=True)
class ShapeSpec:
    """Parameters of a synthetic demonstration (see the module doc for the equations).

    Attributes:
        shape: one of :data:`SHAPES`.
        start, end: p0, p1 [m] (3,).
        bulge: b [m] (3,), the parabola's offset at mid-path.
        axis: index (0 x, 1 y, 2 z) of the travel direction of the step.
        step_width: w of the step's sigmoid (fraction of the path).
        amplitude: A [m] of the square wave; periods: k; normal: n (3,), normalised here; sharpness: w.
        duration: demonstration length [s]; dt: sample period [s].
        shake: hand-shake standard deviation [m] (0 = none); shake_hz: its cut-off [Hz]; seed: its seed.
    """

    shape: str
    start: tuple[float, float, float]
    end: tuple[float, float, float]
    bulge: tuple[float, float, float] = (0.0, 0.0, 0.05)
    axis: int = 1
    step_width: float = 0.04
    amplitude: float = 0.05
    periods: float = 2.0
    normal: tuple[float, float, float] = (1.0, 0.0, 0.0)
    sharpness: float = 0.15
    duration: float = 4.0
    dt: float = 0.01
    shake: float = 0.0
    shake_hz: float = 3.0
    seed: int = 0


def min_jerk_progress(n: int) -> np.ndarray:
    """s(u) = 10 u^3 - 15 u^4 + 6 u^5 at n evenly spaced u in [0, 1]."""
    u = np.linspace(0.0, 1.0, n)
    return u**3 * (10.0 - 15.0 * u + 6.0 * u**2)


def _step_sigmoid(s: np.ndarray, width: float) -> np.ndarray:
    raw = 1.0 / (1.0 + np.exp(-(s - 0.5) / width))
    lo = 1.0 / (1.0 + np.exp(0.5 / width))
    hi = 1.0 / (1.0 + np.exp(-0.5 / width))
    return (raw - lo) / (hi - lo)


def square_wave_profile(s: np.ndarray, periods: float, sharpness: float) -> np.ndarray:
    """q(s) = tanh(sin(2 pi k s) / w) / tanh(1 / w): a square wave with smooth edges, q(0) = 0."""
    return np.tanh(np.sin(2.0 * np.pi * periods * s) / sharpness) / np.tanh(1.0 / sharpness)


def shape_path(spec: ShapeSpec, s: np.ndarray) -> np.ndarray:
    """The noise-free shape at progress values s in [0, 1] (N, 3) [m]."""
    p0 = np.asarray(spec.start, dtype=float)
    p1 = np.asarray(spec.end, dtype=float)
    d = p1 - p0
    col = s[:, None]
    chord = p0 + col * d
    if spec.shape == "straight":
        return chord
    if spec.shape in ("parabola", "inverted_parabola"):
        sign = 1.0 if spec.shape == "parabola" else -1.0
        return chord + sign * 4.0 * col * (1.0 - col) * np.asarray(spec.bulge, dtype=float)
    if spec.shape == "step":
        if spec.axis not in (0, 1, 2):
            raise InputError(f"step axis must be 0, 1 or 2, got {spec.axis}")
        a = np.zeros(3)
        a[spec.axis] = d[spec.axis]
        return p0 + col * a + _step_sigmoid(s, spec.step_width)[:, None] * (d - a)
    if spec.shape == "square_wave":
        n = np.asarray(spec.normal, dtype=float)
        norm = float(np.linalg.norm(n))
        if norm == 0.0:
            raise InputError("square_wave normal must be a non-zero vector")
        wave = square_wave_profile(s, spec.periods, spec.sharpness)
        return chord + spec.amplitude * wave[:, None] * (n / norm)
    raise InputError(f"unknown shape {spec.shape!r}; expected one of {', '.join(SHAPES)}")


def hand_shake(n: int, dt: float, sigma: float, cutoff_hz: float, rng: np.random.Generator) -> np.ndarray:
    """Low-pass filtered white noise (n, 3) with standard deviation ``sigma`` [m] per axis (zero-phase Butterworth)."""
    from scipy.signal import butter, filtfilt

    if sigma <= 0.0:
        return np.zeros((n, 3))
    white = rng.standard_normal((n, 3))
    nyquist = 0.5 / dt
    b, a = butter(2, min(cutoff_hz / nyquist, 0.99))
    pad = min(3 * max(len(a), len(b)), n - 1)
    smooth = filtfilt(b, a, white, axis=0, padlen=pad)
    std = smooth.std(axis=0)
    return sigma * smooth / np.where(std > 0, std, 1.0)


def synthesize(spec: ShapeSpec) -> tuple[np.ndarray, np.ndarray]:
    """(timestamps (n,) [s], positions (n, 3) [m]) of a demonstration, n = round(duration / dt) + 1."""
    if spec.dt <= 0 or spec.duration <= 0:
        raise InputError(f"demonstration dt and duration must be > 0, got {spec.dt}, {spec.duration}")
    n = round(spec.duration / spec.dt) + 1
    if n < 4:
        raise InputError(f"a demonstration needs at least 4 samples, got {n}")
    s = min_jerk_progress(n)
    path = shape_path(spec, s)
    path = path + hand_shake(n, spec.dt, spec.shake, spec.shake_hz, np.random.default_rng(spec.seed))
    return np.arange(n) * spec.dt, path
