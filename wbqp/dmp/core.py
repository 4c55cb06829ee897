"""Numerical cores of the discrete DMP (SPEC 2.1 and 2.2): pure functions over arrays.

Notation (SPEC 2.1): phase ``x``, basis centres ``c_i`` and widths ``h_i``, weights ``w`` (d x n_bfs),
start ``y0``, goal ``g``, gains ``alpha_y``, ``beta_y``, ``alpha_x``, speed factor ``tau`` (> 1 faster),
error coupling ``c = 1 / (1 + e)``. Positions in the demo's units (m or rad), time in seconds.

The basis activations are evaluated in a band: for each phase value only the basis functions whose exponent is
within :data:`EXPONENT_CUT` of the smallest one are computed (the others are below ``exp(-60)`` relative to the
largest, far under double precision once normalised). The band makes ``n_bfs = 10000`` cheap while giving the
dense result to rounding.
"""

from __future__ import annotations

import math

import numpy as np
from scipy import sparse

from wbqp.config import sample_count
from wbqp.errors import InputError

#: Basis functions whose exponent exceeds the smallest one by more than this are neglected (exp(-60) ~ 1e-26).
EXPONENT_CUT = 60.0
#: ``exp(-e)`` is exactly 0.0 in double precision beyond this exponent: all activations have underflowed.
UNDERFLOW_EXPONENT = 745.2


def basis_centres(n_bfs: int, alpha_x: float) -> np.ndarray:
    """Basis centres ``c_i = exp(-alpha_x s_i)``, ``s_i`` evenly spaced in [0, 1] (i = 1..n_bfs), decreasing."""
    return np.exp(-alpha_x * np.linspace(0.0, 1.0, n_bfs))


def basis_widths(centres: np.ndarray, alpha_x: float) -> np.ndarray:
    """Basis widths ``h_i = n_bfs^1.5 / c_i / alpha_x`` (SPEC 2.1, pydmps' heuristic)."""
    n_bfs = centres.size
    return np.ones(n_bfs) * n_bfs**1.5 / centres / alpha_x


def canonical_phase(n_steps: int, alpha_x: float, tau: float, dt: float, x0: float = 1.0,
                    coupling: float = 1.0, record_before: bool = False) -> np.ndarray:
    """Canonical system by explicit Euler: ``x <- x + (-alpha_x x c) tau dt``, ``x(0) = x0`` (SPEC 2.1).

    Returns the ``n_steps`` phase values after each step, or before each step with ``record_before`` (the
    learning rollout of pydmps). The recursion is evaluated in the same order as pydmps, to the last bit.
    """
    out = np.empty(n_steps)
    x = float(x0)
    for i in range(n_steps):
        if record_before:
            out[i] = x
            x += (-alpha_x * x * coupling) * tau * dt
        else:
            x += (-alpha_x * x * coupling) * tau * dt
            out[i] = x
    return out


def _ranges_to_indices(lo: np.ndarray, hi: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """For contiguous ranges ``[lo_k, hi_k)``: (outer index k, inner index) of every member, in order."""
    lengths = np.maximum(hi - lo, 0)
    outer = np.repeat(np.arange(lo.size), lengths)
    starts = np.cumsum(lengths) - lengths
    inner = np.arange(lengths.sum()) - np.repeat(starts - lo, lengths)
    return outer, inner


def basis_band(x: np.ndarray, centres: np.ndarray, widths: np.ndarray) -> tuple[sparse.csr_matrix, np.ndarray]:
    """Row-normalised basis activations ``psi_i(x) = exp(-h_i (x - c_i)^2)`` for each phase value.

    Returns ``(P, e_min)``: ``P[t, i] = exp(-(h_i (x_t - c_i)^2 - e_min_t))`` (sparse, only the band of basis
    functions within :data:`EXPONENT_CUT` of the row's smallest exponent ``e_min_t``), so that
    ``psi_i(x_t) = exp(-e_min_t) P[t, i]``. Requires ``h_i c_i`` constant (the discrete basis): the exponent
    ``(h_i c_i) (x - c)^2 / c`` is then convex in ``c``, its minimum over the centres lies at one of the two
    centres around ``|x|`` and the band is an interval of centres, found in closed form.
    """
    x = np.asarray(x, dtype=float).ravel()
    n_bfs = centres.size
    ascending = centres[::-1]
    k = np.searchsorted(ascending, np.abs(x))
    near = n_bfs - 1 - np.clip(np.stack([k - 1, k]), 0, n_bfs - 1)
    e_min = (widths[near] * (x - centres[near]) ** 2).min(axis=0)
    a = (e_min + EXPONENT_CUT) / (widths[0] * centres[0])
    root = np.sqrt(np.maximum(a * x + 0.25 * a * a, 0.0))
    c_low = x + 0.5 * a - root
    c_high = x + 0.5 * a + root
    asc_lo = np.maximum(np.searchsorted(ascending, c_low, side="left") - 1, 0)
    asc_hi = np.minimum(np.searchsorted(ascending, c_high, side="right") + 1, n_bfs)
    lo, hi = n_bfs - asc_hi, n_bfs - asc_lo
    rows, cols = _ranges_to_indices(lo, hi)
    xr = x[rows]
    data = np.exp(-(widths[cols] * (xr - centres[cols]) ** 2 - e_min[rows]))
    indptr = np.concatenate(([0], np.cumsum(hi - lo)))
    return sparse.csr_matrix((data, cols, indptr), shape=(x.size, n_bfs)), e_min


def normalised_forcing(x: np.ndarray, weights: np.ndarray, centres: np.ndarray,
                       widths: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """``phi_d(x) = sum_i psi_i(x) w_di / sum_i psi_i(x)`` for each phase value: (T, d), and a (T,) mask of the
    phase values where every ``psi_i`` underflows to 0 in double precision (the 0/0 of SPEC 2.1)."""
    band, e_min = basis_band(x, centres, widths)
    total = np.asarray(band.sum(axis=1)).ravel()
    phi = (band @ weights.T) / total[:, None]
    return phi, e_min > UNDERFLOW_EXPONENT


def band_limits(x: float, centres: np.ndarray, widths: np.ndarray) -> tuple[int, int, float]:
    """For one phase value: the band ``[lo, hi)`` of :func:`basis_band` and the smallest exponent ``e_min``.

    Scalar arithmetic only (the per-tick path): with ``c_j = exp(-alpha_x j / (n - 1))`` the index of a centre
    value ``c`` is ``-(n - 1) ln(c) / alpha_x``, so no search is needed. The exponent ``(h c)(x - c)^2 / c`` is
    smallest at ``c = |x|`` (a negative phase only occurs when ``alpha_x tau dt > 1``).
    """
    n_bfs = centres.size
    if n_bfs == 1:
        return 0, 1, float(widths[0] * (x - centres[0]) ** 2)
    scale = (n_bfs - 1) / -math.log(centres[-1])

    def index(c: float) -> float:
        return -math.log(c) * scale if c > 0 else math.inf

    k = min(max(int(index(abs(x))) if x != 0 else n_bfs - 1, 0), n_bfs - 1)
    near = (k, k + 1) if k + 1 < n_bfs else (k - 1, k)
    e_min = min(float(widths[j] * (x - centres[j]) ** 2) for j in near)
    a = (e_min + EXPONENT_CUT) / float(widths[0] * centres[0])
    root = math.sqrt(max(a * x + 0.25 * a * a, 0.0))
    c_low, c_high = x + 0.5 * a - root, x + 0.5 * a + root
    lo_f, hi_f = index(c_high), index(c_low)
    lo = max(math.floor(lo_f) - 1, 0) if math.isfinite(lo_f) else min(near)
    hi = min(math.ceil(hi_f) + 2, n_bfs) if math.isfinite(hi_f) else n_bfs
    return min(lo, min(near)), max(hi, max(near) + 1), e_min


def forcing_at(x: float, weights: np.ndarray, centres: np.ndarray, widths: np.ndarray, y0: np.ndarray,
               goal: np.ndarray, formulation: str, stiffness: float) -> np.ndarray:
    """:func:`forcing_term` at one phase value (d,), without building a sparse matrix (the per-tick path)."""
    lo, hi, e_min = band_limits(x, centres, widths)
    psi = np.exp(-(widths[lo:hi] * (x - centres[lo:hi]) ** 2 - e_min))
    phi = (weights[:, lo:hi] * psi).sum(axis=1) / psi.sum()
    span = goal - y0
    if formulation == "classic":
        if e_min > UNDERFLOW_EXPONENT:
            return np.zeros_like(span)
        return (x * span) * phi
    return stiffness * (x * phi - x * span)


def forcing_term(x: np.ndarray, weights: np.ndarray, centres: np.ndarray, widths: np.ndarray,
                 y0: np.ndarray, goal: np.ndarray, formulation: str, stiffness: float) -> np.ndarray:
    """Forcing acceleration ``F`` added inside the transformation system, (T, d) for T phase values.

    - classic (SPEC 2.1): ``F = x (g - y0) sum(psi w) / sum(psi)``, and ``F = 0`` where all psi underflow.
    - robust (SPEC 2.2, Pastor/Hoffmann 2009): ``F = K (x f(x) - (g - y0) x)`` with ``f = sum(psi w)/sum(psi)``,
      ``K = alpha_y beta_y``: the ``-K (g - y0) x`` term of ``tau v' = K (g - y) - D v - K (g - y0) x + K f``.
    """
    x = np.asarray(x, dtype=float).ravel()
    phi, underflow = normalised_forcing(x, weights, centres, widths)
    span = goal - y0
    if formulation == "classic":
        f = (x[:, None] * span) * phi
        f[underflow] = 0.0
        return f
    return stiffness * (x[:, None] * phi - x[:, None] * span)


def resample_demo(positions: np.ndarray, progress: np.ndarray, n_steps: int, dt: float) -> np.ndarray:
    """Linear interpolation of the demo (samples at ``progress`` in [0, 1]) at ``t_k = k dt``, k < n_steps."""
    t = np.arange(n_steps) * dt
    idx = np.clip(np.searchsorted(progress, t, side="left"), 1, progress.size - 1)
    lo, hi = idx - 1, idx
    slope = (positions[hi] - positions[lo]) / (progress[hi] - progress[lo])[:, None]
    return slope * (t - progress[lo])[:, None] + positions[lo]


def forward_difference(y: np.ndarray, dt: float) -> np.ndarray:
    """``yd_k = (y_k - y_{k-1}) / dt`` with a leading 0 (SPEC 2.1), along axis 0."""
    out = np.zeros_like(y)
    out[1:] = np.diff(y, axis=0) / dt
    return out


def fit_weights(x_track: np.ndarray, target: np.ndarray, centres: np.ndarray, widths: np.ndarray) -> np.ndarray:
    """Per-basis locally weighted regression ``w_i = sum_t(x_t psi_i(x_t) T_t) / sum_t(x_t^2 psi_i(x_t))``.

    ``x_track`` (T,) strictly decreasing phase values, ``target`` (T, d) the regression target (classic:
    ``f_target / (g - y0)``; robust: ``f_target / K + (g - y0) x``). Returns (d, n_bfs); a basis whose
    activations all underflow (the 0/0 of SPEC 2.1) gets weight 0. Each column of psi is normalised by its own
    largest activation (which cancels in the ratio) and evaluated only where it is within ``exp(-60)`` of it.
    """
    x = np.asarray(x_track, dtype=float)
    if x.size < 2 or np.any(np.diff(x) >= 0):
        raise InputError("the learning phase must be strictly decreasing: alpha_x * dt must be < 1")
    n_bfs = centres.size
    ascending = x[::-1]
    k = np.searchsorted(ascending, centres)
    near = x.size - 1 - np.clip(np.stack([k - 1, k]), 0, x.size - 1)
    e_min = (widths * (x[near] - centres) ** 2).min(axis=0)
    reach = np.sqrt((e_min + EXPONENT_CUT) / widths)
    asc_lo = np.maximum(np.searchsorted(ascending, centres - reach, side="left") - 1, 0)
    asc_hi = np.minimum(np.searchsorted(ascending, centres + reach, side="right") + 1, x.size)
    cols, rows_asc = _ranges_to_indices(asc_lo, asc_hi)
    rows = x.size - 1 - rows_asc
    psi = np.exp(-(widths[cols] * (x[rows] - centres[cols]) ** 2 - e_min[cols]))
    band = sparse.csc_matrix((psi, (rows, cols)), shape=(x.size, n_bfs))
    numer = (band.T @ (x[:, None] * target)).T
    denom = band.T @ (x * x)
    with np.errstate(divide="ignore", invalid="ignore"):
        w = numer / denom
    w[:, (e_min > UNDERFLOW_EXPONENT) | ~np.isfinite(denom) | (denom == 0)] = 0.0
    return np.ascontiguousarray(np.nan_to_num(w, nan=0.0))


def euler_step(y: np.ndarray, yd: np.ndarray, goal: np.ndarray, forcing: np.ndarray, alpha_y: float,
               beta_y: float, tau: float, dt: float, coupling: float,
               external: np.ndarray | None = None) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """One Euler step of the transformation system (SPEC 2.1), in place on ``y`` and ``yd``:

    ``ydd = tau (alpha_y (beta_y (g - y) - yd / tau) + F) [+ coupling term]``,
    ``yd <- yd + ydd tau dt c``, ``y <- y + yd dt c``. Returns ``(y, yd, ydd)``.
    """
    ydd = (alpha_y * (beta_y * (goal - y) - yd / tau) + forcing) * tau
    if external is not None:
        ydd += external
    yd += ydd * tau * dt * coupling
    y += yd * dt * coupling
    return y, yd, ydd


def euler_stability_limit(alpha_y: float, beta_y: float) -> float:
    """Largest ``tau dt`` for which :func:`euler_step` is stable (without forcing and coupling).

    Per step, with ``a = alpha_y tau dt`` and ``b = alpha_y beta_y (tau dt)^2``, the error and the scaled velocity
    evolve with the characteristic polynomial ``z^2 - (2 - a - b) z + (1 - a)``; by the Jury criterion it is
    stable iff ``a < 2`` and ``2 a + b < 4``, i.e. ``tau dt < min(2 / D, (sqrt(D^2 + 4 K) - D) / K)`` with
    ``D = alpha_y``, ``K = alpha_y beta_y``. At critical damping this is ``4 (sqrt 2 - 1) / alpha_y`` (0.066 for
    alpha_y = 25: the thesis's tau 10 at dt 0.01, tau dt = 0.1, diverges).
    """
    d, k = alpha_y, alpha_y * beta_y
    return min(2.0 / d, (math.sqrt(d * d + 4.0 * k) - d) / k)


def transformation_rhs(y: np.ndarray, yd: np.ndarray, goal: np.ndarray, forcing: np.ndarray, alpha_y: float,
                       beta_y: float, tau: float, coupling: float,
                       external: np.ndarray | None = None) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Continuous-time transformation system whose Euler discretisation is :func:`euler_step`:

    ``dy/dt = c yd``, ``dyd/dt = c tau ydd`` with ``ydd`` as in :func:`euler_step`. Returns (y', yd', ydd).
    """
    ydd = (alpha_y * (beta_y * (goal - y) - yd / tau) + forcing) * tau
    if external is not None:
        ydd = ydd + external
    return coupling * yd, coupling * tau * ydd, ydd


def phase_time_width(centres: np.ndarray, widths: np.ndarray, alpha_x: float, tau: float) -> float:
    """Shortest time scale of the forcing term (s): one basis standard deviation crossed at the phase speed."""
    sigma_x = 1.0 / np.sqrt(2.0 * widths)
    return float(np.min(sigma_x / (alpha_x * centres * tau)))


def timesteps(duration: float, dt: float, tau: float) -> int:
    """Number of integration steps of a rollout: ``int(int(duration / dt) / tau)`` (pydmps semantics)."""
    too_long = sample_count(duration / tau, dt, "rollout steps duration / tau / dt")
    if too_long:
        raise InputError(f"a rollout that fits in memory: {too_long}")
    n = int(int(duration / dt) / tau)
    if n < 1:
        raise InputError(f"a rollout of duration {duration} s with dt {dt} and tau {tau} has no step")
    return n


def check_positive(name: str, value: float) -> float:
    """``value`` as a float, or InputError when it is not a finite number > 0."""
    v = float(value)
    if not math.isfinite(v) or v <= 0:
        raise InputError(f"{name} must be a finite number > 0, got {value!r}")
    return v
