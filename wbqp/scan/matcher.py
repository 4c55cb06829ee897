"""Scan-to-map matching: the base pose at which one laser scan best fits the map's distance field.

**Model.** The scan's points b_k in ``base_link`` (:func:`~wbqp.scan.polar.beams_to_points` of the beams that are
points, with the scanner offset) land at p_k(x) = (x, y) + Rz(yaw) b_k for the base pose x = (x, y, yaw) in the
map; their residuals are the map's signed distance r_k = D(p_k) (:class:`~wbqp.world.distance.DistanceField`). The
pose minimises sum_k rho(r_k) with the robust loss

    rho(r) = r^2 / 2             |r| <= k            (Huber threshold k = ``huber``)
    rho(r) = k |r| - k^2 / 2     k < |r| <= t        (truncation t)
    rho(r) = constant            |r| > t             (an outlier: no pull)

so that points of unmapped obstacles and people, farther than t from every mapped surface, do not move it. A point
counts only where the field's gradient faces the scanner, g . (o - p_k) > 0 with o the scanner's origin at the pose:
a return lies on a surface that faces the laser, so a point is never fitted to the far side of a thin wall (which
is a zero level of D too).

**Gauss-Newton with iteratively reweighted least squares**, in the scaled coordinates z = (x, y, L yaw)
(L = ``length``, so that a step and a standard deviation have one unit, m): J_k = dr_k/dz = (g_x, g_y,
g . (-(Rb)_y, (Rb)_x) / L) with g = grad D(p_k); weight w_k = rho'(r_k) / r_k (1 inside k, k / |r| beyond, 0
beyond t); H = sum w J^T J, gradient b = sum w J^T r; step dz = -H^+ b, where H^+ inverts H only on its
**well-determined** eigen-directions u_i (lambda_i >= (sigma / degenerate_std)^2, i.e. a standard deviation below
``degenerate_std``): along a degenerate direction (a long featureless corridor's axis) the pose keeps the
prediction. A first stage with the wide truncation ``coarse_truncation`` pulls in from up to a few decimetres off
until a step is below ``coarse_tolerance``; the second uses t until a step is below ``tolerance`` (both [m] in z).
A translation step is clipped to ``max_step``. The iteration runs in one kernel (:func:`refine_pose`).

**Correlative search** (when the refined pose explains too few points, or on request): every pose of a grid of
``search_step`` [m] within ``search_radius`` and ``search_yaw_step`` [rad] within ``search_yaw`` of the
prediction is scored with sum_k max(0, 1 - (D(p_k) / t)^2) over at most ``search_points`` of the points; the best
one is refined, and kept when its cost (below) is lower than the first refinement's.

**Quality.** Inliers: |r| <= t (and facing); ``inlier_share`` = inliers / points; ``residual`` = the inliers' RMS
r [m]; ``cost`` = sum_k min(r_k^2, t^2) [m^2] with t^2 for every point that is no inlier (the truncated quadratic
loss: how well the pose explains the whole scan).
With s = max(sigma, residual): ``covariance`` = s^2 S^-1 H^+ S^-1 (S = diag(1, 1, L): back to x, y, yaw) and
``information`` = S (sum_well lambda_i u_i u_i^T) S / s^2 (zero along the degenerate directions), both over
x [m], y [m], yaw [rad]; ``degenerate`` the unit directions (rows, in z) the scan cannot fix. The covariance
holds on the measured subspace only: along a degenerate direction the match says nothing.

A match never raises: bad or too little data give a result with ``ok`` False and the reason.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import NamedTuple

import numpy as np

from wbqp.errors import InputError
from wbqp.jit import kernel
from wbqp.robots.frames import wrap_angle
from wbqp.scan.polar import beams_to_points
from wbqp.world.distance import DistanceField, sample


@dataclass(frozen=True)
class MatcherSettings:
    """Parameters of :class:`ScanMatcher` (module docstring). Lengths [m], angles [rad]."""

    huber: float = 0.01
    truncation: float = 0.05
    coarse_truncation: float = 0.3
    sigma: float = 0.01
    max_iterations: int = 30
    tolerance: float = 1e-5
    coarse_tolerance: float = 1e-3
    max_step: float = 0.05
    min_points: int = 20
    min_inlier_share: float = 0.5
    degenerate_std: float = 0.02
    length: float = 1.0
    search_radius: float = 0.3
    search_step: float = 0.025
    search_yaw: float = 0.15
    search_yaw_step: float = 0.02
    search_points: int = 90

    def __post_init__(self) -> None:
        positive = ("huber", "truncation", "coarse_truncation", "sigma", "tolerance", "coarse_tolerance", "max_step",
                    "degenerate_std", "length", "search_step", "search_yaw_step")
        for name in positive:
            value = getattr(self, name)
            if not (math.isfinite(value) and value > 0.0):
                raise InputError(f"matcher: expected {name} > 0, got {value}")
        for name in ("search_radius", "search_yaw"):
            value = getattr(self, name)
            if not (math.isfinite(value) and value >= 0.0):
                raise InputError(f"matcher: expected {name} >= 0, got {value}")
        if not self.huber <= self.truncation <= self.coarse_truncation:
            raise InputError(f"matcher: expected huber <= truncation <= coarse_truncation, got {self.huber}, "
                             f"{self.truncation}, {self.coarse_truncation}")
        if self.max_iterations < 1 or self.min_points < 3 or self.search_points < 3:
            raise InputError("matcher: expected max_iterations >= 1, min_points >= 3 and search_points >= 3")
        if not 0.0 <= self.min_inlier_share <= 1.0:
            raise InputError(f"matcher: expected min_inlier_share in [0, 1], got {self.min_inlier_share}")


class MatchResult(NamedTuple):
    """One scan's match (module docstring). ``pose`` (3,) the base pose [m, m, rad] (the prediction when no match);
    ``covariance``, ``information`` (3, 3); ``degenerate`` (k, 3); ``measured`` (m, 3) and ``measured_var`` (m,):
    the match measures the m = 3 - k independent quantities y_i = measured[i] . (x, y, yaw) (the well-determined
    eigen-directions u_i of H, measured[i] = u_i^T S) with variances s^2 / lambda_i; ``points`` the scan's points,
    ``inliers`` those within the truncation; ``iterations`` Gauss-Newton steps taken; ``searched`` whether the
    correlative search ran."""

    ok: bool
    reason: str
    pose: np.ndarray
    covariance: np.ndarray
    information: np.ndarray
    degenerate: np.ndarray
    measured: np.ndarray
    measured_var: np.ndarray
    points: int
    inliers: int
    inlier_share: float
    residual: float
    cost: float
    iterations: int
    searched: bool


class ScanMatcher:
    """Matches scans against one map's distance field (module docstring).

    ``range_min``, ``range_max`` [m]: the laser's range window (REP 117: only finite ranges inside it are points).
    Work arrays are kept between calls; a scan with more beams than seen before grows them once.
    """

    def __init__(self, field: DistanceField, range_min: float, range_max: float,
                 settings: MatcherSettings | None = None):
        if not (math.isfinite(range_min) and math.isfinite(range_max) and 0.0 <= range_min < range_max):
            raise InputError(f"matcher: expected 0 <= range_min < range_max, got {range_min}, {range_max}")
        self.field = field
        self.range_min, self.range_max = float(range_min), float(range_max)
        self.settings = settings if settings is not None else MatcherSettings()
        st = self.settings
        self._lam_min = (st.sigma / st.degenerate_std) ** 2
        self._scale = np.array([1.0, 1.0, st.length])  # S: z = S x
        self._H = np.zeros((3, 3))
        self._g = np.zeros(3)
        self._w = np.zeros(3)  # eigenvalues of H (ascending) and eigenvectors (columns) at the last pose
        self._V = np.eye(3)
        self._angles = np.zeros(0)
        self._offset = (math.nan, math.nan, math.nan)
        self._cos = self._sin = np.zeros(0)
        self._pts = np.zeros((0, 2))
        self._beam = np.zeros(0, dtype=np.int64)
        n = 2 * round(st.search_radius / st.search_step) + 1
        m = 2 * round(st.search_yaw / st.search_yaw_step) + 1
        self._scores = np.zeros((m, n, n))

    # -- points ------------------------------------------------------------------------------------------
    def points(self, ranges: np.ndarray, angles: np.ndarray, offset: tuple[float, float, float]) -> np.ndarray:
        """The scan's points (n, 2) in ``base_link`` (a view of a work array, valid until the next call)."""
        r = np.ascontiguousarray(ranges, dtype=float)
        a = np.asarray(angles, dtype=float)
        if a.shape != r.shape or r.ndim != 1:
            raise InputError(f"matcher: expected ranges and angles of one shape (n,), got {r.shape} and {a.shape}")
        if a.shape != self._angles.shape or not np.array_equal(a, self._angles) or tuple(offset) != self._offset:
            self._angles = a.copy()
            self._offset = tuple(float(v) for v in offset)  # type: ignore[assignment]
            self._cos, self._sin = np.cos(a), np.sin(a)
            if self._pts.shape[0] < a.shape[0]:
                self._pts = np.zeros((a.shape[0], 2))
                self._beam = np.zeros(a.shape[0], dtype=np.int64)
        dx, dy, dyaw = self._offset
        n = beams_to_points(r, self._cos, self._sin, self.range_min, self.range_max, dx, dy, dyaw,
                            self._pts, self._beam)
        return self._pts[:n]

    # -- matching ----------------------------------------------------------------------------------------
    def match(self, ranges: np.ndarray, angles: np.ndarray, offset: tuple[float, float, float],
              predicted: tuple[float, float, float] | np.ndarray, search: bool | None = None) -> MatchResult:
        """Match one scan (ranges (n,) [m] and beam angles (n,) [rad] in the scanner frame; the scanner's
        ``offset`` (dx, dy, dyaw) in ``base_link``) starting from the ``predicted`` base pose. ``search``: True
        always runs the correlative search, False never, None when the refinement explains too few points."""
        st = self.settings
        pred = np.asarray(predicted, dtype=float).reshape(-1)
        if pred.shape != (3,) or not np.all(np.isfinite(pred)):
            return self._failed(np.full(3, math.nan), 0, f"predicted pose is not 3 finite numbers: {predicted}")
        try:
            pts = self.points(ranges, angles, offset)
        except InputError as exc:
            return self._failed(pred, 0, str(exc))
        n = pts.shape[0]
        if n < st.min_points:
            return self._failed(pred, n, f"too few points: {n} < {st.min_points}")
        best = self._refine(pts, pred)
        searched = False
        if search or (search is None and best[1] < st.min_inlier_share * n):
            searched = True
            first = (best, self._H.copy(), self._w.copy(), self._V.copy())
            seed = self._search(pts, pred)
            best = self._refine(pts, seed)
            if self._cost(first[0], n) <= self._cost(best, n):  # the first refinement explains it at least as well
                best = first[0]
                self._H[:], self._w[:], self._V[:] = first[1:]
        pose, inliers, r2, iterations = best
        return self._result(pts, pose, inliers, r2, iterations, searched)

    def _cost(self, refined: tuple[np.ndarray, int, float, int], n: int) -> float:
        """The truncated quadratic cost (module docstring) of a refinement's result."""
        return refined[2] + (n - refined[1]) * self.settings.truncation ** 2

    def evaluate(self, ranges: np.ndarray, angles: np.ndarray, offset: tuple[float, float, float],
                 pose: tuple[float, float, float] | np.ndarray) -> tuple[int, int, float, float]:
        """(points, inliers, inliers' RMS residual [m], cost [m^2]) of the scan at ``pose`` (module docstring; no
        optimisation)."""
        pts = self.points(ranges, angles, offset)
        if pts.shape[0] == 0:
            return 0, 0, math.nan, 0.0
        H, g = np.zeros((3, 3)), np.zeros(3)  # not the work arrays: a match's result keeps its own
        inliers, r2 = gauss_newton_terms(*self.field.arrays, pts, self._offset[0], self._offset[1], float(pose[0]),
                                         float(pose[1]), float(pose[2]), self.settings.huber, self.settings.truncation,
                                         self.settings.length, H, g)
        n = pts.shape[0]
        return n, inliers, math.sqrt(r2 / inliers) if inliers else math.nan, \
            r2 + (n - inliers) * self.settings.truncation ** 2

    def _refine(self, pts: np.ndarray, start: np.ndarray) -> tuple[np.ndarray, int, float, int]:
        """Gauss-Newton from ``start`` (:func:`refine_pose`): (pose, inliers, sum of their r^2, iterations);
        leaves H, b and H's eigen-decomposition at the final pose in the work arrays."""
        st = self.settings
        pose = start.astype(float).copy()
        iterations, inliers, r2 = refine_pose(
            *self.field.arrays, pts, self._offset[0], self._offset[1], pose, st.huber, st.truncation,
            st.coarse_truncation, st.tolerance, st.coarse_tolerance, st.max_step, st.length, self._lam_min,
            st.max_iterations, self._H, self._g, self._w, self._V)
        pose[2] = wrap_angle(pose[2])
        return pose, inliers, r2, iterations

    def _search(self, pts: np.ndarray, centre: np.ndarray) -> np.ndarray:
        """The best pose of the correlative grid around ``centre`` (module docstring)."""
        st = self.settings
        stride = max(1, pts.shape[0] // st.search_points)
        sub = pts[::stride]
        correlative_scores(*self.field.arrays, sub, self._offset[0], self._offset[1], float(centre[0]),
                           float(centre[1]), float(centre[2]),
                           st.search_step, st.search_yaw_step, st.truncation, self._scores)
        m, n, _ = self._scores.shape
        k, i, j = np.unravel_index(int(np.argmax(self._scores)), self._scores.shape)
        return np.array([centre[0] + (j - n // 2) * st.search_step, centre[1] + (i - n // 2) * st.search_step,
                         centre[2] + (k - m // 2) * st.search_yaw_step])

    def _result(self, pts: np.ndarray, pose: np.ndarray, inliers: int, r2: float, iterations: int,
                searched: bool) -> MatchResult:
        st = self.settings
        n = pts.shape[0]
        share = inliers / n
        residual = math.sqrt(r2 / inliers) if inliers else math.nan
        lam, U = self._w, self._V
        well = lam >= self._lam_min
        s2 = max(st.sigma, residual if inliers else 0.0) ** 2
        Sinv = 1.0 / self._scale
        Uw = U[:, well]
        cov = s2 * (Sinv[:, None] * (Uw / lam[well]) @ Uw.T * Sinv[None, :])
        info = (self._scale[:, None] * (Uw * lam[well]) @ Uw.T * self._scale[None, :]) / s2
        degenerate = U[:, ~well].T.copy()
        measured = Uw.T * self._scale[None, :]
        cost = self._cost((pose, inliers, r2, iterations), n)
        reason = ""
        if share < st.min_inlier_share:
            reason = f"scan not explained: {inliers} of {n} points ({100 * share:.0f} %) within " \
                     f"{1000 * st.truncation:.0f} mm of the map"
        return MatchResult(not reason, reason, pose, cov, info, degenerate, measured, s2 / lam[well], n, inliers,
                           share, residual, cost, iterations, searched)

    def _failed(self, pose: np.ndarray, points: int, reason: str) -> MatchResult:
        return MatchResult(False, reason, pose, np.zeros((3, 3)), np.zeros((3, 3)), np.eye(3), np.zeros((0, 3)),
                           np.zeros(0), points, 0, 0.0, math.nan, math.nan, 0, False)


@kernel
def gauss_newton_terms(values: np.ndarray, ox: float, oy: float, c: float, s: float, inv_res: float,
                       pts: np.ndarray, sx: float, sy: float, x: float, y: float, yaw: float, huber: float,
                       trunc: float, length: float, H: np.ndarray, g: np.ndarray) -> tuple[int, float]:
    """H (3, 3) = sum w J^T J and g (3,) = sum w J^T r over the points ``pts`` (n, 2) (base_link; the scanner's
    origin at (sx, sy) there) at the pose (x, y, yaw), in z = (x, y, L yaw) (module docstring); returns (inliers:
    |r| <= trunc and facing the scanner, their sum of r^2)."""
    ct = math.cos(yaw)
    st = math.sin(yaw)
    lx = ct * sx - st * sy  # the scanner's origin relative to the base origin, world axes
    ly = st * sx + ct * sy
    inv_length = 1.0 / length
    for a in range(3):
        g[a] = 0.0
        for b in range(3):
            H[a, b] = 0.0
    inliers = 0
    r2 = 0.0
    for k in range(pts.shape[0]):
        rx = ct * pts[k, 0] - st * pts[k, 1]
        ry = st * pts[k, 0] + ct * pts[k, 1]
        d, gx, gy = sample(values, ox, oy, c, s, inv_res, x + rx, y + ry)
        ad = abs(d)
        if not ad <= trunc or gx * (lx - rx) + gy * (ly - ry) <= 0.0:
            continue
        w = 1.0 if ad <= huber else huber / ad
        j2 = (gy * rx - gx * ry) * inv_length
        H[0, 0] += w * gx * gx
        H[0, 1] += w * gx * gy
        H[0, 2] += w * gx * j2
        H[1, 1] += w * gy * gy
        H[1, 2] += w * gy * j2
        H[2, 2] += w * j2 * j2
        g[0] += w * gx * d
        g[1] += w * gy * d
        g[2] += w * j2 * d
        inliers += 1
        r2 += d * d
    H[1, 0] = H[0, 1]
    H[2, 0] = H[0, 2]
    H[2, 1] = H[1, 2]
    return inliers, r2


@kernel
def refine_pose(values: np.ndarray, ox: float, oy: float, c: float, s: float, inv_res: float, pts: np.ndarray,
                sx: float, sy: float, pose: np.ndarray, huber: float, trunc: float, coarse_trunc: float, tol: float,
                coarse_tol: float, max_step: float, length: float, lam_min: float, max_iterations: int,
                H: np.ndarray, g: np.ndarray, w: np.ndarray, V: np.ndarray) -> tuple[int, int, float]:
    """The Gauss-Newton iteration of the module docstring from ``pose`` (3,) (updated in place): steps
    dz = -sum over eigenvalues w_i >= ``lam_min`` of V_i (V_i . g) / w_i, the translation clipped to ``max_step``
    (and L yaw likewise), first with ``coarse_trunc`` until |dz| < ``coarse_tol``, then with ``trunc`` until
    |dz| < ``tol``, at most ``max_iterations`` steps. Returns (steps, inliers, their sum of r^2) at the final pose,
    where ``H``, ``g`` and their eigen-decomposition ``w`` (3,), ``V`` (3, 3) are left."""
    t = coarse_trunc
    steps = 0
    dz = np.zeros(3)
    for _ in range(max_iterations):
        gauss_newton_terms(values, ox, oy, c, s, inv_res, pts, sx, sy, pose[0], pose[1], pose[2], huber, t, length,
                           H, g)
        symmetric_eigen(H, w, V)
        moved = False
        for a in range(3):
            dz[a] = 0.0
        for i in range(3):
            if w[i] >= lam_min:
                proj = (V[0, i] * g[0] + V[1, i] * g[1] + V[2, i] * g[2]) / w[i]
                for a in range(3):
                    dz[a] -= V[a, i] * proj
                moved = True
        if not moved:
            break
        norm_xy = math.sqrt(dz[0] * dz[0] + dz[1] * dz[1])
        if norm_xy > max_step:
            dz[0] *= max_step / norm_xy
            dz[1] *= max_step / norm_xy
        if abs(dz[2]) > max_step:
            dz[2] = max_step if dz[2] > 0.0 else -max_step
        pose[0] += dz[0]
        pose[1] += dz[1]
        pose[2] += dz[2] / length
        steps += 1
        size = math.sqrt(dz[0] * dz[0] + dz[1] * dz[1] + dz[2] * dz[2])
        if t == trunc:
            if size < tol:
                break
        elif size < coarse_tol:
            t = trunc
    inliers, r2 = gauss_newton_terms(values, ox, oy, c, s, inv_res, pts, sx, sy, pose[0], pose[1], pose[2], huber,
                                     trunc, length, H, g)
    symmetric_eigen(H, w, V)
    return steps, inliers, r2


@kernel
def symmetric_eigen(A: np.ndarray, w: np.ndarray, V: np.ndarray) -> None:
    """Eigenvalues ``w`` (3,) ascending and unit eigenvectors (columns of ``V`` (3, 3)) of the symmetric 3 x 3
    ``A``: cyclic Jacobi rotations, each zeroing one off-diagonal entry a_pq with tan(phi) = t,
    t = sign(theta) / (|theta| + sqrt(theta^2 + 1)), theta = (a_qq - a_pp) / (2 a_pq), until the off-diagonal
    entries are below 1e-15 of the diagonal's size."""
    a = np.empty((3, 3))
    for i in range(3):
        for j in range(3):
            a[i, j] = A[i, j]
            V[i, j] = 1.0 if i == j else 0.0
    for _ in range(50):
        off = a[0, 1] * a[0, 1] + a[0, 2] * a[0, 2] + a[1, 2] * a[1, 2]
        scale = a[0, 0] * a[0, 0] + a[1, 1] * a[1, 1] + a[2, 2] * a[2, 2]
        if off <= 1e-30 * scale or off == 0.0:
            break
        for p in range(2):
            for q in range(p + 1, 3):
                if a[p, q] == 0.0:
                    continue
                theta = (a[q, q] - a[p, p]) / (2.0 * a[p, q])
                tt = 1.0 / (abs(theta) + math.sqrt(theta * theta + 1.0))
                if theta < 0.0:
                    tt = -tt
                cs = 1.0 / math.sqrt(tt * tt + 1.0)
                sn = tt * cs
                for k in range(3):  # A <- A G (columns p, q)
                    akp, akq = a[k, p], a[k, q]
                    a[k, p] = cs * akp - sn * akq
                    a[k, q] = sn * akp + cs * akq
                for k in range(3):  # A <- G^T A (rows p, q)
                    apk, aqk = a[p, k], a[q, k]
                    a[p, k] = cs * apk - sn * aqk
                    a[q, k] = sn * apk + cs * aqk
                for k in range(3):
                    vkp, vkq = V[k, p], V[k, q]
                    V[k, p] = cs * vkp - sn * vkq
                    V[k, q] = sn * vkp + cs * vkq
    for i in range(3):
        w[i] = a[i, i]
    for i in range(2):  # sort ascending (selection), columns of V with them
        m = i
        for j in range(i + 1, 3):
            if w[j] < w[m]:
                m = j
        if m != i:
            w[i], w[m] = w[m], w[i]
            for k in range(3):
                V[k, i], V[k, m] = V[k, m], V[k, i]


@kernel
def correlative_scores(values: np.ndarray, ox: float, oy: float, c: float, s: float, inv_res: float,
                       pts: np.ndarray, sx: float, sy: float, x0: float, y0: float, yaw0: float, step: float,
                       yaw_step: float, trunc: float, out: np.ndarray) -> None:
    """``out[k, i, j]`` = sum over the points ``pts`` (n, 2) (base_link; scanner origin (sx, sy)) that face the
    scanner (module docstring) of max(0, 1 - (D / trunc)^2) at the pose (x0 + (j - J) step, y0 + (i - I) step,
    yaw0 + (k - K) yaw_step), with (K, I, J) the centre of ``out``."""
    m, ni, nj = out.shape
    for k in range(m):
        yaw = yaw0 + (k - m // 2) * yaw_step
        ct = math.cos(yaw)
        st = math.sin(yaw)
        lx = ct * sx - st * sy
        ly = st * sx + ct * sy
        for i in range(ni):
            y = y0 + (i - ni // 2) * step
            for j in range(nj):
                x = x0 + (j - nj // 2) * step
                total = 0.0
                for q in range(pts.shape[0]):
                    rx = ct * pts[q, 0] - st * pts[q, 1]
                    ry = st * pts[q, 0] + ct * pts[q, 1]
                    d, gx, gy = sample(values, ox, oy, c, s, inv_res, x + rx, y + ry)
                    e = d / trunc
                    if e * e < 1.0 and gx * (lx - rx) + gy * (ly - ry) > 0.0:
                        total += 1.0 - e * e
                out[k, i, j] = total
