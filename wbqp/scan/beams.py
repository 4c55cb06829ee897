"""The base laser's beams against the robot's own footprint (issue 26 item 9, REP 117's -inf): which hits are the
robot itself, and where a too-close beam's obstacle can be (:class:`BeamGeometry`)."""

from __future__ import annotations

import math

import numpy as np

from wbqp.errors import InputError
from wbqp.jit import kernel
from wbqp.robots.scanner import scanner_offset
from wbqp.world.footprint import footprint_distance, footprint_radius


class BeamGeometry:
    """The base laser's beams against the footprint, in ``base_link``, computed once per robot: what a beam's range
    says about the robot itself (issue 26 item 9, REP 117's -inf).

    Beam k leaves the scanner at o = (dx, dy) (:func:`~wbqp.robots.scanner.scanner_offset`) along u_k = (cos(a_k + dyaw),
    sin(a_k + dyaw)); its hit is p_k = o + r_k u_k.

    - :meth:`own`: the beams whose hit lies inside the footprint (signed distance < 0, :func:`footprint_distance`):
      the robot seeing itself (a cable, a bumper, a mast). They are not obstacles: nav2 clears the footprint, and a
      damper row on them would push the base away from its own body for ever.
    - ``t_block`` (B,): for a -inf beam (something nearer than range_min), the range along the beam of the place of
      its first range_min nearest to the footprint but outside it (sampled every ``step`` [m]; an obstacle there is
      the worst case), NaN when that whole stretch lies inside the footprint (then it is the robot itself, or a
      collision already made). The youBot's laser stands 15 mm ahead of its footprint: t_block = 0 on every beam,
      the laser window itself. The HSR's and TIAGo's lasers sit more than range_min inside: NaN on every beam.
    - :meth:`effective`: the ranges as an obstacle distance reads them: own beams NaN, -inf beams t_block.
    """

    def __init__(self, robot, step: float = 0.001):
        spec, offset = robot.scanner, scanner_offset(robot)
        if spec is None or offset is None:
            raise InputError(f"robot {robot.name}: no horizontal base scanner")
        dx, dy, dyaw = offset
        self.footprint, self.origin = robot.footprint, np.array([dx, dy])
        ang = spec.angles() + dyaw
        self.u = np.column_stack((np.cos(ang), np.sin(ang)))
        self.beams = self.u.shape[0]
        self.radius = footprint_radius(self.footprint)
        t = np.arange(int(spec.range_min / step) + 1) * step
        pts = self.origin + t[:, None, None] * self.u[None, :, :]  # (S, B, 2)
        d = footprint_distance(pts.reshape(-1, 2), self.footprint)[0].reshape(t.shape[0], self.beams)
        d = np.where(d >= 0.0, d, np.inf)
        first = np.argmin(d, axis=0)
        self.t_block = np.where(np.isfinite(d.min(axis=0)), t[first], np.nan)
        self._blocks = bool(np.isfinite(self.t_block).any())  # False: a -inf beam is never an obstacle place
        #: (B, 2) [m] the place o + t_block u_k of each beam's too-close obstacle in ``base_link`` (NaN: none)
        self.place = self.origin + self.t_block[:, None] * self.u
        self.t_in, self.t_out = footprint_interval(self.origin, self.u, self.footprint)

    def own(self, ranges: np.ndarray) -> np.ndarray:
        """Mask (B,) of the beams whose hit lies inside the footprint (class docstring): the footprint is convex, so
        a beam is inside it over one open interval (t_in, t_out) of its range (:func:`footprint_interval`,
        computed once), and the test is two comparisons per beam."""
        with np.errstate(invalid="ignore"):
            return (ranges > self.t_in) & (ranges < self.t_out)

    def effective(self, ranges: np.ndarray, own: np.ndarray | None = None) -> np.ndarray:
        """The ranges with the own beams (:meth:`own`, or the mask given) NaN and each -inf beam at its
        ``t_block`` (a new array)."""
        out = np.where(ranges == -np.inf, self.t_block, ranges)
        out[self.own(ranges) if own is None else own] = np.nan
        return out

    def blocked_points(self, ranges: np.ndarray, q: np.ndarray) -> np.ndarray:
        """World points (k, 2) of the -inf beams that can be an obstacle (their ``t_block`` place), for the base
        pose q[:3]."""
        if not self._blocks:
            return np.zeros((0, 2))
        out = np.zeros((self.beams, 2))
        return out[:blocked_places(ranges, self.place, float(q[0]), float(q[1]), float(q[2]), out)]


@kernel
def blocked_places(ranges: np.ndarray, place: np.ndarray, x: float, y: float, yaw: float, out: np.ndarray) -> int:
    """The world points of the -inf beams of ``ranges`` (B,) that have a place (``place`` (B, 2):
    :attr:`BeamGeometry.place`, NaN where none) for the base pose (x, y, yaw), (x, y) + R(yaw) place, in beam order
    into ``out``; returns how many."""
    c = math.cos(yaw)
    s = math.sin(yaw)
    m = 0
    for k in range(ranges.shape[0]):
        if ranges[k] == -math.inf and math.isfinite(place[k, 0]):
            out[m, 0] = x + (place[k, 0] * c - place[k, 1] * s)
            out[m, 1] = y + (place[k, 0] * s + place[k, 1] * c)
            m += 1
    return m


def own_intervals(robot) -> tuple[np.ndarray, np.ndarray] | None:
    """(t_in, t_out) of the robot's laser beams against its footprint (:attr:`BeamGeometry.t_in`, ``t_out``: a hit
    between them is the robot itself), or None without a horizontal base scanner."""
    try:
        geom = BeamGeometry(robot)
    except InputError:
        return None
    return geom.t_in, geom.t_out


def footprint_interval(origin: np.ndarray, u: np.ndarray, fp) -> tuple[np.ndarray, np.ndarray]:
    """(t_in (B,), t_out (B,)) [m]: the ray o + t u_k (t >= 0; ``origin`` (2,), ``u`` (B, 2) unit directions, in
    ``base_link``) lies strictly inside the footprint for t_in < t < t_out (t_in >= t_out: never). A rectangle
    (centre c, half sizes h) by slabs: on each axis i with u_i != 0 the ray is inside for t between
    (c_i -+ h_i - o_i) / u_i; an axis with u_i = 0 holds for every t when |o_i - c_i| < h_i, for none otherwise. A
    circle (centre c, radius r): |o - c + t u|^2 < r^2, t between -b -+ sqrt(b^2 - |o - c|^2 + r^2), b = u . (o - c)."""
    rel = np.asarray(origin, float) - np.asarray(fp.center, float)
    n = u.shape[0]
    if fp.kind == "circle":
        b = u @ rel
        disc = b * b - (rel @ rel - fp.radius ** 2)
        root = np.sqrt(np.maximum(disc, 0.0))
        lo, hi = -b - root, -b + root
        hi = np.where(disc > 0.0, hi, -np.inf)
    else:
        half = np.array([fp.size[0] / 2.0, fp.size[1] / 2.0])
        lo, hi = np.full(n, -np.inf), np.full(n, np.inf)
        for i in range(2):
            ui = u[:, i]
            moving = ui != 0.0
            with np.errstate(divide="ignore", invalid="ignore"):
                t1 = (-half[i] - rel[i]) / ui
                t2 = (half[i] - rel[i]) / ui
            lo = np.where(moving, np.maximum(lo, np.minimum(t1, t2)), lo)
            hi = np.where(moving, np.minimum(hi, np.maximum(t1, t2)), hi if abs(rel[i]) < half[i] else -np.inf)
    return np.maximum(lo, 0.0), hi
