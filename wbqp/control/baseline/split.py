"""The thesis's linear split of the end-effector velocity between arm and base (SPEC 4.2, thesis eqs. 3.25-3.31).

Manipulability cap (s_min: smallest singular value of the weighted arm Jacobian, see ``wdls``)::

    m_cap = clip((s_min - s_l) / (s_h - s_l), 0, 1)   if s_min <= s_h,   else 1

Without obstacles::   v_ee = m_cap v,   v_b = (1 - m_cap) v

With obstacles (d: obstacle distance from the base laser, :func:`front_distance`)::

    b_cap = clip((d - d_l) / (d_h - d_l), 0, 1)
    v_ee = m_cap / (m_cap + b_cap) v,   v_b = b_cap / (m_cap + b_cap) v
    m_cap + b_cap < threshold  ->  motion impossible: aborted (v_ee = v_b = 0)

Only the linear velocity v (3,) is split; the caller gives rotation to the arm. In every non-aborted case
v_ee + v_b = v.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True)
class SplitParams:
    """Parameters of the split policy.

    Attributes:
        s_low, s_high: s_l, s_h of the manipulability cap (units of the weighted Jacobian: m/rad for position rows).
        obstacles: use the obstacle-aware variant.
        d_low, d_high: d_l, d_h of the obstacle cap [m].
        abort_threshold: abort when m_cap + b_cap is below it.
        front_half_angle: beams with |angle| <= it are the "front beams" of :func:`front_distance` [rad].
        corridor_half_width: when > 0, only front beams whose hit lies within |r sin(angle)| <= it count [m]
            (the base's forward corridor); 0 = every front beam counts.
    """

    s_low: float
    s_high: float
    obstacles: bool = False
    d_low: float = 0.05
    d_high: float = 0.15
    abort_threshold: float = 0.05
    front_half_angle: float = np.pi / 2
    corridor_half_width: float = 0.0


@dataclass(frozen=True)
class Split:
    """Result of :func:`split_velocity`: shares of v (arm_share + base_share = 1 unless aborted)."""

    arm_share: float
    base_share: float
    m_cap: float
    b_cap: float  #: NaN in the variant without obstacles
    aborted: bool


def manipulability_cap(s_min: float, s_low: float, s_high: float) -> float:
    """m_cap = clip((s_min - s_l) / (s_h - s_l), 0, 1) when s_min <= s_h, else 1 (thesis eq. 3.25)."""
    if s_min > s_high:
        return 1.0
    return min(1.0, max(0.0, (s_min - s_low) / (s_high - s_low)))


def obstacle_cap(d: float, d_low: float, d_high: float) -> float:
    """b_cap = clip((d - d_l) / (d_h - d_l), 0, 1); d = inf (nothing seen) gives 1, NaN gives 0 (unsafe)."""
    if not d >= d_low:
        return 0.0
    return min(1.0, (d - d_low) / (d_high - d_low))


def front_distance(angles: np.ndarray, ranges: np.ndarray, front_half_angle: float,
                   corridor_half_width: float = 0.0) -> float:
    """d = min over the front beams of range * cos(angle) [m] (inf when no front beam has a finite range).

    Front beams: |angle| <= ``front_half_angle`` and, when ``corridor_half_width`` > 0, |range sin(angle)| <= it.
    Only finite ranges count: +inf (no return within range_max, REP 117) puts no obstacle on the beam, NaN
    (invalid) proves nothing; a -inf beam (nearer than range_min) must come in as the range of the place its
    obstacle can be (``BeamGeometry.effective``). Angles in the scanner frame [rad].
    """
    if ranges.shape[0] == 0:
        return float("inf")
    with np.errstate(invalid="ignore"):
        ahead = ranges * np.cos(angles)
        mask = np.abs(angles) <= front_half_angle
        if corridor_half_width > 0.0:
            mask &= np.abs(ranges * np.sin(angles)) <= corridor_half_width
        mask &= np.isfinite(ranges)
    return float(np.min(ahead[mask])) if np.any(mask) else float("inf")


def split_velocity(s_min: float, params: SplitParams, d: float = float("inf")) -> Split:
    """The split of SPEC 4.2 as shares of v: v_ee = arm_share v, v_b = base_share v (see the module doc)."""
    m_cap = manipulability_cap(s_min, params.s_low, params.s_high)
    if not params.obstacles:
        return Split(m_cap, 1.0 - m_cap, m_cap, float("nan"), False)
    b_cap = obstacle_cap(d, params.d_low, params.d_high)
    total = m_cap + b_cap
    if total < params.abort_threshold or total <= 0.0:
        return Split(0.0, 0.0, m_cap, b_cap, True)
    return Split(m_cap / total, b_cap / total, m_cap, b_cap, False)
