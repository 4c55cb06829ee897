"""The one interface both resolvers implement (the thesis's split + WDLS baseline and the task-priority QP).

A resolver turns the desired end-effector twist into joint velocities for every joint, base included::

    out = resolver.solve(inp)        # ResolverInput -> ResolverOutput, never raises (see safe_solve)

``inp.q`` is the configuration as the controller believes it (odometry for the base), in the public layout
q = [x, y, yaw, arm...]; ``out.qd`` is in the same layout with the base velocity in world (odom) axes. A base
driver wants it in ``base_link`` axes: :func:`base_twist_in_base_axes`.
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field
from enum import IntEnum
from typing import Protocol, runtime_checkable

import numpy as np


class Status(IntEnum):
    """Outcome of one resolver call; stored per tick in run files as the integer code."""

    OK = 0  #: the command realises the desired twist (within the resolver's own damping)
    DEGRADED = 1  #: a safe command that does not fully realise the twist (limits, slack, split scaling)
    STOPPED = 2  #: zero (or braking) command: motion declared impossible, infeasible problem or internal error


STATUS_LEGEND = {int(s): s.name.lower() for s in Status}


@dataclass
class ResolverInput:
    """What a resolver sees at one tick (all arrays are owned by the caller and reused between ticks).

    Attributes:
        t: time [s].
        dt: control period [s].
        q: believed configuration (nq,), public layout.
        qd_prev: previous command (nv,) [m/s, rad/s].
        twist: desired tool-frame twist (6,) = [v (m/s); w (rad/s)], world-aligned, at the tool frame origin.
        x_ref: reference tool position (3,) [m], world (odom) frame.
        R_ref: reference tool orientation (3, 3), world (odom) frame.
        obstacle_points: (n, 2) scanner hit points in the world (odom) frame [m], as the controller believes
            them (hits in the scanner frame mapped through the believed base pose). Empty (0, 2) without a scan.
        scan_angles: (B,) beam angles in the scanner frame [rad] (empty without a scanner).
        scan_ranges: (B,) ranges [m], NaN = no return.
    """

    t: float
    dt: float
    q: np.ndarray
    qd_prev: np.ndarray
    twist: np.ndarray
    x_ref: np.ndarray
    R_ref: np.ndarray
    obstacle_points: np.ndarray = field(default_factory=lambda: np.zeros((0, 2)))
    scan_angles: np.ndarray = field(default_factory=lambda: np.zeros(0))
    scan_ranges: np.ndarray = field(default_factory=lambda: np.zeros(0))


@dataclass
class ResolverOutput:
    """A command and how it was obtained.

    Attributes:
        qd: joint velocities (nv,), public layout, base in world axes.
        status: :class:`Status`.
        reason: empty when OK; else a short human-readable cause ("m_cap + b_cap < 0.05", "qp infeasible"...).
        info: scalar diagnostics for the run file (e.g. ``s_min``, ``m_cap``, ``b_cap``, ``d_obs``, ``slack``).
    """

    qd: np.ndarray
    status: Status = Status.OK
    reason: str = ""
    info: dict[str, float] = field(default_factory=dict)


@runtime_checkable
class Resolver(Protocol):
    """Differential inverse kinematics of the whole body: desired twist -> joint velocities."""

    name: str

    def reset(self, q0: np.ndarray) -> None:
        """Prepare for a new run starting at ``q0`` (clear warm starts, filters, latched states)."""

    def solve(self, inp: ResolverInput) -> ResolverOutput:
        """One tick. Must return a safe command and a status; exceptions are a bug (see :func:`safe_solve`)."""


def safe_solve(resolver: Resolver, inp: ResolverInput) -> tuple[ResolverOutput, float]:
    """Call ``resolver.solve`` so that nothing escapes the control loop; returns (output, wall time [us]).

    An exception, a wrong shape or a non-finite command becomes a zero command with ``Status.STOPPED``.
    """
    t0 = time.perf_counter()
    try:
        out = resolver.solve(inp)
        if out.qd.shape != inp.q.shape or not np.all(np.isfinite(out.qd)):
            out = ResolverOutput(np.zeros_like(inp.q), Status.STOPPED, "resolver returned a non-finite command")
    except Exception as exc:  # noqa: BLE001 - the loop never raises: reported as a status
        out = ResolverOutput(np.zeros_like(inp.q), Status.STOPPED, f"resolver error: {type(exc).__name__}: {exc}")
    return out, (time.perf_counter() - t0) * 1e6


def base_twist_in_base_axes(q: np.ndarray, qd: np.ndarray) -> np.ndarray:
    """The base part of ``qd`` (world axes) in ``base_link`` axes: [vx_b, vy_b, wz] = [R(yaw)^T (xdot, ydot), yawdot]."""
    c, s = np.cos(q[2]), np.sin(q[2])
    return np.array([c * qd[0] + s * qd[1], -s * qd[0] + c * qd[1], qd[2]])


def base_twist_in_world_axes(q: np.ndarray, v_base: np.ndarray) -> np.ndarray:
    """Inverse of :func:`base_twist_in_base_axes`: [xdot, ydot, yawdot] = [R(yaw) (vx_b, vy_b), wz]."""
    c, s = np.cos(q[2]), np.sin(q[2])
    return np.array([c * v_base[0] - s * v_base[1], s * v_base[0] + c * v_base[1], v_base[2]])
