"""Obstacle coupling terms of the transformation system (SPEC 2.2), as a protocol.

A coupling term is any object with ``acceleration(t, y, yd) -> ndarray (d,)``: ``t`` the time since the start of
the rollout (s), ``y`` and ``yd`` the DMP's position (m) and velocity (m/s). The result is added to the
transformation system's acceleration ``ydd`` (pydmps ``external_force`` semantics). An obstacle acts on the first
``len(centre)`` dofs of ``y`` (a 3D obstacle on x, y, z); the other dofs get 0.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass, field
from typing import Protocol, runtime_checkable

import numpy as np

from wbqp.errors import InputError

#: Distances to an obstacle's surface are floored at this value (m), so that a barrier stays finite.
MIN_DISTANCE = 1e-6


@runtime_checkable
class CouplingTerm(Protocol):
    """Anything that adds an acceleration to the DMP: ``acceleration(t, y, yd) -> (d,)``."""

    def acceleration(self, t: float, y: np.ndarray, yd: np.ndarray) -> np.ndarray:
        """Acceleration (units/s^2) added to ``ydd`` at time ``t`` for position ``y`` and velocity ``yd``."""


def total_coupling(terms: Sequence[CouplingTerm], t: float, y: np.ndarray, yd: np.ndarray) -> np.ndarray:
    """Sum of the accelerations of ``terms``."""
    out = np.zeros_like(y)
    for term in terms:
        out += term.acceleration(t, y, yd)
    return out


@dataclass
class Obstacle:
    """A point (``radius`` 0) or a sphere, static or moving at constant ``velocity`` (m/s) from ``centre`` (m)."""

    centre: np.ndarray
    radius: float = 0.0
    velocity: np.ndarray | None = field(default=None)

    def __post_init__(self) -> None:
        self.centre = np.asarray(self.centre, dtype=float).ravel()
        if not np.all(np.isfinite(self.centre)) or self.centre.size < 1:
            raise InputError(f"obstacle centre must be finite numbers, got {self.centre}")
        if not math.isfinite(self.radius) or self.radius < 0:
            raise InputError(f"obstacle radius must be >= 0, got {self.radius!r}")
        self.velocity = (np.zeros_like(self.centre) if self.velocity is None
                         else np.asarray(self.velocity, dtype=float).ravel())
        if self.velocity.shape != self.centre.shape or not np.all(np.isfinite(self.velocity)):
            raise InputError("obstacle velocity must be finite and have the size of its centre")

    def centre_at(self, t: float) -> np.ndarray:
        """Centre at time ``t`` (s): ``centre + velocity t``."""
        return self.centre + self.velocity * t

    def relative(self, t: float, y: np.ndarray, yd: np.ndarray) -> tuple[np.ndarray, np.ndarray, float, float]:
        """``(x, v, |x|, p)``: position relative to the centre, velocity relative to the obstacle, the distance
        to the centre and the distance to the surface ``p = |x| - radius`` (floored at :data:`MIN_DISTANCE`)."""
        n = self.centre.size
        if y.size < n:
            raise InputError(f"a {n}D obstacle needs a DMP of at least {n} dofs, got {y.size}")
        x = y[:n] - self.centre_at(t)
        v = yd[:n] - self.velocity
        dist = float(np.linalg.norm(x))
        return x, v, dist, max(dist - self.radius, MIN_DISTANCE)


def _pad(a: np.ndarray, d: int) -> np.ndarray:
    out = np.zeros(d)
    out[: a.size] = a
    return out


@dataclass
class StaticPotentialField:
    """Static potential field: ``U = eta/2 (1/p - 1/p0)^2`` for ``p <= p0`` (0 outside), term ``-grad U``.

    ``p`` is the distance to the obstacle's surface (m), ``p0`` the influence distance (m), ``eta`` the gain
    (units m^3/s^2). ``-grad U = eta (1/p - 1/p0) / p^2 * x / |x|``: a barrier, infinite at the surface.
    """

    obstacles: Sequence[Obstacle]
    eta: float = 1.0
    p0: float = 0.1

    def potential(self, t: float, y: np.ndarray, yd: np.ndarray) -> float:
        """``U`` summed over the obstacles."""
        total = 0.0
        for obs in self.obstacles:
            _, _, _, p = obs.relative(t, y, yd)
            if p <= self.p0:
                total += 0.5 * self.eta * (1.0 / p - 1.0 / self.p0) ** 2
        return total

    def acceleration(self, t: float, y: np.ndarray, yd: np.ndarray) -> np.ndarray:
        out = np.zeros(y.size)
        for obs in self.obstacles:
            x, _, dist, p = obs.relative(t, y, yd)
            if p <= self.p0 and dist > 0:
                out += _pad(self.eta * (1.0 / p - 1.0 / self.p0) / (p * p) * x / dist, y.size)
        return out


@dataclass
class DynamicPotentialField:
    """Dynamic potential field of Park et al. (2008): ``U = lam (-cos theta)^beta |v| / p`` when moving towards
    the obstacle (``pi/2 < theta <= pi``), 0 otherwise; term ``-grad_x U``.

    ``x`` is the position relative to the obstacle, ``v`` the velocity relative to it, ``theta`` the angle
    between ``v`` and ``x`` (so ``theta > pi/2`` means approaching), ``p`` the distance to the surface.
    ``grad_x U = lam |v| [beta (-cos theta)^(beta-1) (-grad cos theta) / p - (-cos theta)^beta grad p / p^2]``,
    ``grad cos theta = v / (|v| |x|) - cos theta x / |x|^2``, ``grad p = x / |x|``.
    """

    obstacles: Sequence[Obstacle]
    lam: float = 1.0
    beta: float = 2.0

    def potential(self, t: float, y: np.ndarray, yd: np.ndarray) -> float:
        """``U`` summed over the obstacles."""
        total = 0.0
        for obs in self.obstacles:
            x, v, dist, p = obs.relative(t, y, yd)
            speed = float(np.linalg.norm(v))
            if speed > 0.0 and dist > 0.0:
                cos_t = float(x @ v) / (speed * dist)
                if cos_t < 0.0:
                    total += self.lam * (-cos_t) ** self.beta * speed / p
        return total

    def acceleration(self, t: float, y: np.ndarray, yd: np.ndarray) -> np.ndarray:
        out = np.zeros(y.size)
        for obs in self.obstacles:
            x, v, dist, p = obs.relative(t, y, yd)
            speed = float(np.linalg.norm(v))
            if speed == 0.0 or dist == 0.0:
                continue
            cos_t = float(x @ v) / (speed * dist)
            if cos_t >= 0.0:
                continue
            grad_cos = v / (speed * dist) - cos_t * x / (dist * dist)
            grad_p = x / dist
            m = -cos_t
            grad_u = self.lam * speed * (-self.beta * m ** (self.beta - 1.0) * grad_cos / p
                                         - m**self.beta * grad_p / (p * p))
            out += _pad(-grad_u, y.size)
        return out


@dataclass
class SteeringAngle:
    """Steering-angle coupling of Hoffmann et al. (2009): ``gamma R v phi exp(-beta phi)``.

    ``phi`` is the angle between the velocity ``v`` (relative to the obstacle) and the vector ``o - y`` to the
    obstacle, ``R`` the rotation by +90 degrees about ``r = (o - y) x v``, so ``R v = r/|r| x v`` turns the
    velocity away from the obstacle. ``gamma`` (1/s), ``beta`` (1/rad). With ``k_dist > 0`` (1/m) the term is
    further multiplied by ``exp(-k_dist p)``, ``p`` the distance to the surface, so that it fades far from the
    obstacle (the original term depends on the angle only). 2D motions are embedded in the plane z = 0.
    """

    obstacles: Sequence[Obstacle]
    gamma: float = 1000.0
    beta: float = 20.0 / math.pi
    k_dist: float = 0.0

    def acceleration(self, t: float, y: np.ndarray, yd: np.ndarray) -> np.ndarray:
        out = np.zeros(y.size)
        for obs in self.obstacles:
            x, v, _, p = obs.relative(t, y, yd)
            n = x.size
            if n > 3:
                raise InputError("the steering-angle term supports 2D and 3D obstacles")
            to_obs, vel = _pad(-x, 3), _pad(v, 3)
            speed, dist = float(np.linalg.norm(vel)), float(np.linalg.norm(to_obs))
            if speed == 0.0 or dist == 0.0:
                continue
            phi = math.acos(max(-1.0, min(1.0, float(to_obs @ vel) / (speed * dist))))
            r = np.cross(to_obs, vel)
            r_norm = float(np.linalg.norm(r))
            if r_norm < 1e-12 * speed * dist:
                continue
            turned = np.cross(r / r_norm, vel)
            gain = self.gamma * phi * math.exp(-self.beta * phi) * math.exp(-self.k_dist * p)
            out += _pad((gain * turned)[:n], y.size)
        return out
