"""Turning per-frame board poses into a demonstration: outlier rejection, gaps, filtering (SPEC section 3).

Pure functions over arrays indexed by frame (n frames, ``valid`` marks frames with a pose):

- :func:`reject_outliers`: reprojection error above a bound, then jumps (a Hampel test against the neighbours);
- :func:`fill_gaps`: gaps of at most ``max_gap`` seconds are interpolated (positions linearly, orientations by
  slerp) and flagged; longer gaps split the demo into segments;
- :func:`smooth_poses`: Savitzky-Golay or zero-phase Butterworth low-pass filtering of one segment.
"""

from __future__ import annotations

import itertools
from dataclasses import dataclass

import numpy as np

from wbqp.errors import InputError
from wbqp.record.poses import continuous_quaternions, interpolate_poses, rotation_angle_between

#: Filters understood by :func:`smooth_poses`.
FILTERS = ("none", "savgol", "lowpass")


@dataclass(frozen=True)
class CleaningOptions:
    """Bounds of the cleaning steps.

    ``max_reprojection_error`` [px]: RMS corner reprojection error above which a frame's pose is rejected.
    ``max_jump`` [m] and ``max_jump_angle`` [deg]: a pose farther than this from the per-component median of the
    ``jump_window`` valid poses on each side (see :func:`hampel_reference`) is rejected.
    ``max_gap`` [s]: longest run of missing frames that is interpolated; longer runs split the demo.
    ``jump_window`` 0 turns the jump test off.
    """

    max_reprojection_error: float = 2.0
    max_jump: float = 0.03
    max_jump_angle: float = 10.0
    jump_window: int = 3
    max_gap: float = 0.25

    def __post_init__(self) -> None:
        if not (self.max_reprojection_error > 0 and self.max_jump > 0 and self.max_jump_angle > 0):
            raise InputError("cleaning: expected max_reprojection_error, max_jump and max_jump_angle > 0, got "
                             f"{self.max_reprojection_error}, {self.max_jump}, {self.max_jump_angle}")
        if self.jump_window < 0 or self.max_gap < 0:
            raise InputError(f"cleaning: expected jump_window >= 0 and max_gap >= 0 s, got {self.jump_window}, "
                             f"{self.max_gap}")


@dataclass(frozen=True)
class FilterOptions:
    """``method``: one of :data:`FILTERS`. Savitzky-Golay: ``savgol_window`` [s] (rounded to an odd number of
    samples) and polynomial ``savgol_order``. Low-pass: Butterworth of ``lowpass_order`` with cutoff
    ``lowpass_cutoff`` [Hz], run forward and backward (zero phase)."""

    method: str = "none"
    savgol_window: float = 0.3
    savgol_order: int = 2
    lowpass_cutoff: float = 3.0
    lowpass_order: int = 2

    def __post_init__(self) -> None:
        if self.method not in FILTERS:
            raise InputError(f"filter: expected one of {list(FILTERS)}, got {self.method!r}")
        if self.savgol_window <= 0 or self.savgol_order < 0 or self.lowpass_cutoff <= 0 or self.lowpass_order < 1:
            raise InputError("filter: expected savgol_window > 0, savgol_order >= 0, lowpass_cutoff > 0 and "
                             f"lowpass_order >= 1, got {self}")

    def savgol_samples(self, fps: float) -> int:
        """The Savitzky-Golay window in samples at ``fps``: N = 2 floor(savgol_window fps / 2) + 1 (odd)."""
        return 2 * int(self.savgol_window * fps / 2) + 1

    def check_rate(self, fps: float) -> None:
        """InputError when the Savitzky-Golay order does not fit the window at ``fps`` (order + 2 samples at least)."""
        window = self.savgol_samples(fps)
        if self.method == "savgol" and window <= self.savgol_order + 1:
            raise InputError(f"--savgol-order {self.savgol_order}: expected an order below the window of {window} "
                             f"samples - 1 (--savgol-window {self.savgol_window:g} s at {fps:g} fps); lower the "
                             "order or widen the window")


def reject_outliers(times: np.ndarray, positions: np.ndarray, quaternions: np.ndarray, valid: np.ndarray,
                    reprojection_error: np.ndarray, options: CleaningOptions) -> dict[int, str]:
    """Frames whose pose is rejected, with the reason (``"reprojection"``, ``"jump"``).

    Reprojection: e_k > e_max. Jump (a Hampel-type test over the remaining valid frames, in frame order, within each
    run of valid frames not interrupted by a gap longer than ``max_gap``; runs of fewer than 4 frames are not
    tested): each pose is compared with a robust reference from its neighbours (:func:`hampel_reference`),
    |p_k - p_ref|_inf > max_jump or angle(q_k, q_ref) > max_jump_angle.
    """
    rejected: dict[int, str] = {}
    err = np.asarray(reprojection_error, dtype=float)
    for k in np.flatnonzero(valid & (err > options.max_reprojection_error)):
        rejected[int(k)] = "reprojection"
    idx = np.array([k for k in np.flatnonzero(valid) if int(k) not in rejected], dtype=int)
    if len(idx) < 4 or options.jump_window < 1:
        return rejected
    breaks = np.flatnonzero(np.diff(np.asarray(times, dtype=float)[idx]) > options.max_gap + 1e-9) + 1
    max_angle = np.deg2rad(options.max_jump_angle)
    for run in np.split(idx, breaks):
        if len(run) < 4:
            continue
        pos = positions[run]
        quat = quaternions[run]
        for i in range(len(run)):
            signs = np.where(quat @ quat[i] < 0, -1.0, 1.0)[:, None]
            ref = hampel_reference(np.hstack([pos, quat * signs]), i, options.jump_window)
            q_ref = ref[3:] / np.linalg.norm(ref[3:])
            if (np.max(np.abs(pos[i] - ref[:3])) > options.max_jump
                    or rotation_angle_between(quat[i], q_ref)[0] > max_angle):
                rejected[int(run[i])] = "jump"
    return dict(sorted(rejected.items()))


def hampel_reference(samples: np.ndarray, i: int, window: int) -> np.ndarray:
    """Robust reference value of row ``i`` of ``samples`` (n x m, n >= 4) from its neighbours.

    Inside: the per-column median over the symmetric window i - w .. i + w, w = min(window, i, n - 1 - i) (exact for
    locally monotone motion, robust to fewer than w + 1 outliers). At an end (i = 0, and likewise i = n - 1):
    median(y_0, 2 y_1 - y_2, 3 y_2 - 2 y_3), the sample and two linear extrapolations to it.
    """
    n = len(samples)
    w = min(window, i, n - 1 - i)
    if w >= 1:
        return np.median(samples[i - w:i + w + 1], axis=0)
    y = samples if i == 0 else samples[::-1]
    return np.median(np.stack([y[0], 2 * y[1] - y[2], 3 * y[2] - 2 * y[3]]), axis=0)


@dataclass(frozen=True)
class GapReport:
    """Result of :func:`fill_gaps`: ``segments`` as inclusive frame ranges (first, last), the frames filled by
    interpolation, and the long gaps (first missing frame, last missing frame) that split the demo."""

    segments: list[tuple[int, int]]
    interpolated: list[int]
    long_gaps: list[tuple[int, int]]


def fill_gaps(times: np.ndarray, positions: np.ndarray, quaternions: np.ndarray, valid: np.ndarray,
              max_gap: float) -> tuple[np.ndarray, np.ndarray, GapReport]:
    """Interpolate runs of missing frames between two valid frames i < j when t_j - t_i <= ``max_gap`` [s].

    Positions: linear in time; orientations: slerp (see :func:`wbqp.record.poses.interpolate_poses`). A longer run
    ends a segment. Frames before the first and after the last valid frame are not extrapolated.
    Returns the filled positions and quaternions (n frames; rows outside every segment are unchanged) and the
    :class:`GapReport`.
    """
    pos = np.array(positions, dtype=float)
    quat = np.array(quaternions, dtype=float)
    good = np.flatnonzero(valid)
    if len(good) == 0:
        return pos, quat, GapReport([], [], [])
    segments: list[tuple[int, int]] = []
    interpolated: list[int] = []
    long_gaps: list[tuple[int, int]] = []
    start = int(good[0])
    for i, j in itertools.pairwise(good.tolist()):
        if j == i + 1:
            continue
        if times[j] - times[i] <= max_gap + 1e-9:
            missing = np.arange(i + 1, j)
            p, q = interpolate_poses(times[[i, j]], pos[[i, j]], continuous_quaternions(quat[[i, j]]),
                                     times[missing])
            pos[missing] = p
            quat[missing] = q
            interpolated.extend(missing.tolist())
        else:
            segments.append((start, i))
            long_gaps.append((i + 1, j - 1))
            start = j
    segments.append((start, int(good[-1])))
    return pos, quat, GapReport(segments, interpolated, long_gaps)


def smooth_poses(positions: np.ndarray, quaternions: np.ndarray, fps: float, options: FilterOptions
                 ) -> tuple[np.ndarray, np.ndarray]:
    """Filter one contiguous segment sampled at ``fps`` [Hz] (positions n x 3 [m], quaternions n x 4).

    Savitzky-Golay: each sample replaced by the value at its time of the least-squares polynomial of order
    ``savgol_order`` over a window of N = 2 floor(savgol_window fps / 2) + 1 samples (``scipy.signal.savgol_filter``,
    polynomial fits at the ends). Low-pass: y = filtfilt(butter(order, f_c / (fps / 2))) (zero phase, squared
    magnitude response). Orientations: the same filter on hemisphere-continuous quaternion components, then
    renormalised (accurate while the motion within a window is small, as at 30 fps). Segments too short for the
    filter are returned unchanged.
    """
    from scipy import signal

    pos = np.asarray(positions, dtype=float)
    quat = continuous_quaternions(quaternions)
    n = len(pos)
    if options.method == "none" or n < 3:
        return pos.copy(), quat
    data = np.hstack([pos, quat])
    if options.method == "savgol":
        options.check_rate(fps)
        window = min(options.savgol_samples(fps), n if n % 2 == 1 else n - 1)
        if window <= options.savgol_order + 1:  # a segment shorter than the window is left as measured
            return pos.copy(), quat
        out = signal.savgol_filter(data, window, options.savgol_order, axis=0, mode="interp")
    else:
        nyquist = fps / 2.0
        if options.lowpass_cutoff >= nyquist:
            raise InputError(f"lowpass_cutoff: expected a cutoff below the Nyquist frequency {nyquist} Hz, "
                             f"got {options.lowpass_cutoff}")
        sos = signal.butter(options.lowpass_order, options.lowpass_cutoff, fs=fps, output="sos")
        padlen = min(3 * (2 * len(sos) + 1), n - 1)
        out = signal.sosfiltfilt(sos, data, axis=0, padlen=padlen)
    q = out[:, 3:]
    return out[:, :3], q / np.linalg.norm(q, axis=1, keepdims=True)
