"""Localisation: odometry and scan matching fused every tick into the believed base pose in the map.

**State**: the base pose mu = (x, y, yaw) in the map and its covariance P (an extended Kalman filter).

**Predict** (every tick) with the odometry increment since the last tick, d = between(odom_prev, odom) in the
previous base frame (:func:`~wbqp.scan.polar.between`) and the time step dt::

    mu <- compose(mu, d),        P <- F P F^T + G Q G^T
    F = [[1, 0, -sin(yaw) d_x - cos(yaw) d_y], [0, 1, cos(yaw) d_x - sin(yaw) d_y], [0, 0, 1]]
    G = blockdiag(Rz(yaw), 1),   Q = diag((relative_i d_i)^2 + (velocity_i dt)^2)

(:class:`OdometryNoise`: a velocity error relative to the motion plus a velocity noise per tick, in base axes: the
simulator's slip model).

**Correct** with each new scan: its match from the prediction (:class:`~wbqp.scan.matcher.ScanMatcher`) gives a
pose z and the independent quantities it measures, A z with variances R = diag(``measured_var``) (A =
``measured``: none along the directions the scan cannot fix), and the update is the Kalman update on them alone:
nu = A (z - mu) (yaw wrapped), S = A P A^T + R, K = P A^T S^-1, mu <- mu + K nu,
P <- (I - K A) P (I - K A)^T + K R K^T. Along a degenerate direction (a corridor's axis) the estimate stays on
odometry and its variance keeps growing.

**Gating and faults.** chi^2 = nu^T S^-1 nu above the 99.9 % quantile for dim(nu) rejects the match unless the
best pose of the matcher's correlative search window (the match is redone with the search when it did not
search) explains the scan clearly better than the prediction: its truncated quadratic cost
(:class:`~wbqp.scan.matcher.MatchResult` ``cost``) lower by ``relocalise_cost`` sigma^2 per point or more (sigma
the matcher's range noise; a statistical outlier of a match differs by chi^2 / points, about 0.1). Then the pose
jumps to the match along the directions it measures (a slip the odometry did not see; the status says so). A
scan the map does not explain (too few inliers at the match and at the prediction), or a rejected match, is
DEGRADED; ``fault_after`` such scans in a row are a FAULT. A scan whose ranges are identical to the last new scan
while odometry moved more than ``frozen_motion`` (a driver republishing old data with fresh stamps;
:class:`~wbqp.scan.monitor.FrozenScan`, the scan monitor's rule) is a FAULT at once and is not used. Too few
points (an open space) is DEGRADED, no fault. No new scan for ``max_scan_age`` seconds is DEGRADED (odometry
only). :meth:`Localiser.update` never raises.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from enum import IntEnum
from typing import NamedTuple

import numpy as np

from wbqp.errors import InputError
from wbqp.robots.frames import wrap_angle
from wbqp.scan.matcher import MatchResult, ScanMatcher
from wbqp.scan.monitor import FROZEN_MOTION, FrozenScan
from wbqp.scan.polar import between, compose

#: 99.9 % quantiles of chi^2 with 1, 2, 3 degrees of freedom (scipy.stats.chi2.ppf(0.999, k))
CHI2_GATE = (10.827566170662733, 13.815510557964274, 16.266236196238129)


class LocalisationStatus(IntEnum):
    """How far the estimate can be trusted."""

    OK = 0  #: matched to the map this scan (or the last one within max_scan_age)
    DEGRADED = 1  #: usable, with a stated limit (a direction on odometry only, a jump, a scan not used)
    FAULT = 2  #: the scan cannot be trusted (frozen, or the map explains it no more): act as for a stale scan


@dataclass(frozen=True)
class OdometryNoise:
    """The odometry error model of the prediction (module docstring), per base axis (x, y, yaw):
    ``relative`` (1) the std of the velocity error relative to the motion, ``velocity`` [m/s, m/s, rad/s] the std
    of a velocity noise in each tick."""

    relative: tuple[float, float, float] = (0.05, 0.05, 0.05)
    velocity: tuple[float, float, float] = (0.005, 0.005, 0.01)

    def __post_init__(self) -> None:
        for name in ("relative", "velocity"):
            v = getattr(self, name)
            if len(v) != 3 or not all(math.isfinite(x) and x >= 0.0 for x in v):
                raise InputError(f"odometry noise: expected {name} as 3 numbers >= 0, got {v}")


class Estimate(NamedTuple):
    """The localiser's output at one tick: ``pose`` (3,) [m, m, rad] of the base in the map, ``covariance``
    (3, 3), ``status`` and ``reason`` ("" when OK), ``degenerate`` (k, 3) the directions (in (x, y, L yaw)) the last
    scan could not fix, ``match`` the scan match of this tick (None without a new, usable scan)."""

    pose: np.ndarray
    covariance: np.ndarray
    status: LocalisationStatus
    reason: str
    degenerate: np.ndarray
    match: MatchResult | None


class Localiser:
    """Odometry + scan fusion (module docstring).

    ``matcher`` matches scans to the map; ``offset`` (dx [m], dy [m], dyaw [rad]) is the scanner's pose in
    ``base_link``. Call :meth:`reset` with the start pose, then :meth:`update` every tick.
    """

    def __init__(self, matcher: ScanMatcher, offset: tuple[float, float, float], *,
                 noise: OdometryNoise | None = None, relocalise_cost: float = 1.0, fault_after: int = 2,
                 frozen_motion: tuple[float, float] = FROZEN_MOTION, max_scan_age: float = 0.5,
                 inside: tuple[np.ndarray, np.ndarray] | None = None):
        if len(offset) != 3 or not all(math.isfinite(v) for v in offset):
            raise InputError(f"localiser: expected a scanner offset of 3 finite numbers, got {offset}")
        if not relocalise_cost > 0.0 or fault_after < 1 or not max_scan_age > 0.0:
            raise InputError("localiser: expected relocalise_cost > 0, fault_after >= 1 and max_scan_age > 0")
        self.matcher = matcher
        self.offset = tuple(float(v) for v in offset)
        self.noise = noise if noise is not None else OdometryNoise()
        self.relocalise_cost = float(relocalise_cost)
        self.fault_after = int(fault_after)
        self._frozen = FrozenScan(frozen_motion, inside=inside)
        self.frozen_motion = self._frozen.motion
        self.max_scan_age = float(max_scan_age)
        self._rel = np.array(self.noise.relative)
        self._vel = np.array(self.noise.velocity)
        self._mu = np.zeros(3)
        self._P = np.zeros((3, 3))
        # the prediction's buffers (_predict): F, G (their constant entries set once), q, three 3 x 3 products
        self._F, self._G = np.eye(3), np.eye(3)
        self._q = np.zeros(3)
        self._tmp = (np.zeros((3, 3)), np.zeros((3, 3)), np.zeros((3, 3)))
        self._vel2, self._vel_dt = np.zeros(3), math.nan
        self.reset((0.0, 0.0, 0.0))

    # -- state -------------------------------------------------------------------------------------------
    def reset(self, pose: tuple[float, float, float] | np.ndarray,
              covariance: np.ndarray | None = None) -> None:
        """Start at the base ``pose`` in the map with ``covariance`` (3, 3) (default: 1 cm and 0.5 deg std)."""
        self._mu[:] = np.asarray(pose, dtype=float).reshape(3)
        self._P[:] = covariance if covariance is not None else np.diag([1e-4, 1e-4, math.radians(0.5) ** 2])
        self._odom: tuple[float, float, float] | None = None
        self._t = math.nan
        self._scan_stamp = math.nan
        self._scan_time = math.nan
        self._frozen.reset()  # no scan seen, no odometry motion since the ranges last changed
        self._bad = 0
        self._scan_status = (LocalisationStatus.DEGRADED, "no scan yet: odometry only")
        self._degenerate = np.zeros((0, 3))

    @property
    def pose(self) -> np.ndarray:
        """The believed base pose (3,) in the map (a copy)."""
        return self._mu.copy()

    @property
    def covariance(self) -> np.ndarray:
        """Its covariance (3, 3) (a copy)."""
        return self._P.copy()

    def map_from_odom(self, odom: tuple[float, float, float]) -> tuple[float, float, float]:
        """The odom frame's pose in the map, T with compose(T, odom) = the believed pose, for the odometry pose
        ``odom`` of the same tick."""
        return compose(self._mu, between(odom, (0.0, 0.0, 0.0)))

    # -- one tick ----------------------------------------------------------------------------------------
    def update(self, stamp: float, odom: tuple[float, float, float] | np.ndarray,
               ranges: np.ndarray | None = None, angles: np.ndarray | None = None,
               scan_stamp: float = math.nan) -> Estimate:
        """One tick at time ``stamp`` [s]: predict with the odometry pose ``odom`` (x, y, yaw in the odom frame),
        then correct with the scan (``ranges``, ``angles``) when it is new (``scan_stamp`` differs from the last
        one's; NaN: every scan given is new)."""
        o = np.asarray(odom, dtype=float).reshape(-1)
        odom_t = (float(o[0]), float(o[1]), float(o[2])) if o.shape == (3,) else (math.nan,) * 3
        if not (math.isfinite(odom_t[0]) and math.isfinite(odom_t[1]) and math.isfinite(odom_t[2])
                and math.isfinite(stamp)):
            return self._estimate(LocalisationStatus.FAULT, f"odometry or time not finite: t = {stamp}, odom = "
                                  f"{o.tolist()}", None)
        if self._odom is not None:
            dt = stamp - self._t
            if not dt >= 0.0:
                return self._estimate(LocalisationStatus.FAULT, f"time went backwards: {self._t} -> {stamp}", None)
            self._predict(between(self._odom, odom_t), dt)
        self._odom, self._t = odom_t, float(stamp)
        match = None
        new = ranges is not None and (math.isnan(scan_stamp) or scan_stamp != self._scan_stamp)
        if new:
            self._scan_stamp = scan_stamp
            try:
                r, a = np.asarray(ranges, dtype=float), np.asarray(angles, dtype=float)
            except (TypeError, ValueError) as exc:
                self._scan_status = (LocalisationStatus.FAULT, f"bad scan: not numbers ({exc})")
            else:
                match = self._correct(r, a, stamp)
        status, reason = self._scan_status
        if status == LocalisationStatus.OK and not (stamp - self._scan_time <= self.max_scan_age):
            status, reason = LocalisationStatus.DEGRADED, \
                f"no new scan for {stamp - self._scan_time:.2f} s: odometry only"
        return self._estimate(status, reason, match)

    def _predict(self, d: tuple[float, float, float], dt: float) -> None:
        """The prediction of the module docstring, in the localiser's own buffers (no array made per tick: the
        same products, in the same order, as F @ P @ F.T + (G * q) @ G.T)."""
        yaw = float(self._mu[2])
        c, s = math.cos(yaw), math.sin(yaw)
        F, G, q, (FP, FPF, GqG) = self._F, self._G, self._q, self._tmp
        F[0, 2], F[1, 2] = -s * d[0] - c * d[1], c * d[0] - s * d[1]
        G[0, 0], G[0, 1], G[1, 0], G[1, 1] = c, -s, s, c
        q[0], q[1], q[2] = abs(d[0]), abs(d[1]), abs(d[2])
        np.multiply(self._rel, q, out=q)
        np.square(q, out=q)
        np.add(q, self._vel_q(dt), out=q)
        np.matmul(F, self._P, out=FP)
        np.matmul(FP, F.T, out=FPF)
        np.multiply(G, q, out=GqG)
        np.matmul(GqG, G.T, out=FP)  # (G q) G^T, into FP (done with)
        np.add(FPF, FP, out=self._P)
        self._mu[0], self._mu[1], self._mu[2] = compose(self._mu, d)
        self._frozen.move(math.hypot(d[0], d[1]), abs(d[2]))

    def _vel_q(self, dt: float) -> np.ndarray:
        """(velocity dt)^2 per axis, kept for the last dt (the loop's period: computed again only when it changes)."""
        if dt != self._vel_dt:
            np.square(self._vel * dt, out=self._vel2)
            self._vel_dt = dt
        return self._vel2

    def _correct(self, ranges: np.ndarray, angles: np.ndarray, stamp: float) -> MatchResult | None:
        """Use one new scan (module docstring); sets the scan status. Returns the match (None when the scan is
        frozen or malformed)."""
        if ranges.ndim != 1 or ranges.shape != angles.shape:
            why = f"bad scan: {ranges.shape} ranges and {angles.shape} angles, expected one (n,) shape"
            self._scan_status = (LocalisationStatus.FAULT, why)
            return None
        frozen = self._frozen
        if frozen.repeated(ranges):
            if frozen.moved:
                why = (f"frozen scan: ranges unchanged while odometry moved {1000 * frozen.moved_m:.1f} mm, "
                       f"{math.degrees(frozen.moved_rad):.2f} deg")
                self._scan_status = (LocalisationStatus.FAULT, why)
            return None
        m = self.matcher.match(ranges, angles, self.offset, self._mu)
        if m.points < self.matcher.settings.min_points or not np.all(np.isfinite(m.pose)):
            self._scan_status = (LocalisationStatus.DEGRADED, f"{m.reason}: odometry only")
            return m
        chi2 = math.inf
        while True:
            if m.ok:
                A, R = m.measured, np.diag(m.measured_var)
                self._degenerate = m.degenerate
                if A.shape[0] == 0:
                    self._scan_status = (LocalisationStatus.DEGRADED, "the scan fixes no direction: odometry only")
                    return m
                nu = A @ _difference(m.pose, self._mu)
                S = A @ self._P @ A.T + R
                chi2 = float(nu @ np.linalg.solve(S, nu))
                if chi2 <= CHI2_GATE[A.shape[0] - 1]:
                    K = self._P @ A.T @ np.linalg.inv(S)
                    self._mu += K @ nu
                    self._mu[2] = wrap_angle(self._mu[2])
                    IKA = np.eye(3) - K @ A
                    self._P[:] = IKA @ self._P @ IKA.T + K @ R @ K.T
                    self._accepted(stamp, m, "")
                    return m
            if m.searched:
                break
            # a match off the prediction: the best pose of the whole search window decides
            m = self.matcher.match(ranges, angles, self.offset, self._mu, search=True)
        if not m.ok:
            return self._unexplained(m.reason, m)
        points, _, _, cost_here = self.matcher.evaluate(ranges, angles, self.offset, self._mu)
        gain = (cost_here - m.cost) / (points * self.matcher.settings.sigma ** 2)
        if gain >= self.relocalise_cost:
            d = _difference(m.pose, self._mu)
            Pi = np.linalg.pinv(A) @ A  # projector onto the measured directions
            self._mu += Pi @ d
            self._mu[2] = wrap_angle(self._mu[2])
            keep = np.eye(3) - Pi
            self._P[:] = keep @ self._P @ keep.T + m.covariance
            self._accepted(stamp, m, f"relocalised {1000 * math.hypot(d[0], d[1]):.1f} mm, "
                                     f"{math.degrees(d[2]):.2f} deg from the odometry prediction (chi2 {chi2:.0f}, "
                                     f"{gain:.1f} sigma^2 a point better: slip the odometry did not see)")
            return m
        return self._unexplained(f"scan match {1000 * math.hypot(*(m.pose[:2] - self._mu[:2])):.1f} mm from the "
                                 f"prediction (chi2 {chi2:.0f}), which explains the scan almost as well "
                                 f"({gain:.2f} sigma^2 a point)", m)

    def _accepted(self, stamp: float, m: MatchResult, note: str) -> None:
        self._bad = 0
        self._scan_time = float(stamp)
        reasons = [note] if note else []
        if m.degenerate.shape[0]:
            reasons.append("on odometry along " + ", ".join(_direction(u) for u in m.degenerate)
                           + " (the scan cannot fix it)")
        status = LocalisationStatus.DEGRADED if reasons else LocalisationStatus.OK
        self._scan_status = (status, "; ".join(reasons))

    def _unexplained(self, reason: str, m: MatchResult) -> MatchResult:
        self._bad += 1
        if self._bad >= self.fault_after:
            self._scan_status = (LocalisationStatus.FAULT,
                                 f"no pose near the prediction explains {self._bad} scans in a row: {reason}")
        else:
            self._scan_status = (LocalisationStatus.DEGRADED, f"{reason}: odometry only")
        return m

    def _estimate(self, status: LocalisationStatus, reason: str, match: MatchResult | None) -> Estimate:
        return Estimate(self._mu.copy(), self._P.copy(), status, reason, self._degenerate.copy(), match)


def _difference(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """a - b with the yaw difference wrapped to [-pi, pi)."""
    d = a - b
    d[2] = wrap_angle(float(d[2]))
    return d


def _direction(u: np.ndarray) -> str:
    """A degenerate direction in words: "x-y (ux, uy)" for a translation, "yaw" for a rotation."""
    if abs(u[2]) > 0.9:
        return "yaw"
    n = math.hypot(u[0], u[1])
    return f"x-y ({u[0] / n:+.2f}, {u[1] / n:+.2f})"
