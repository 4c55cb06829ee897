"""The demonstration recorder: a video, image folder or camera -> board poses in ``base_link`` -> DEMO.yaml.

Per frame k (time t_k = k / fps, fps from CAM.yaml): :class:`~wbqp.record.tracking.BoardTracker` gives
``T_camera_board``; with an extrinsic the pose is expressed in ``base_link`` as
T_base_board = T_base_camera T_camera_board (p_b = R_bc p_c + t_bc, R_b = R_bc R_c). Then outliers are rejected,
short gaps interpolated, long gaps split the demo, and each segment is optionally filtered
(:mod:`wbqp.record.cleaning`).
"""

from __future__ import annotations

import sys
import time
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from wbqp.errors import InputError
from wbqp.record.cleaning import (
    CleaningOptions,
    FilterOptions,
    GapReport,
    fill_gaps,
    reject_outliers,
    smooth_poses,
)
from wbqp.record.models import BoardModel, CameraModel
from wbqp.record.poses import Pose, compose, continuous_quaternions, rvec_to_quaternion
from wbqp.record.sources import open_source
from wbqp.record.tracking import BoardTracker

#: What :func:`record` does with gaps longer than ``max_gap``: one demo per segment, or one demo with the gap left
#: out (reported in ``long_gaps``).
LONG_GAP_MODES = ("split", "report")

ProgressCallback = Callable[[int, "int | None", float], None]


#: Fewest samples of a demonstration segment (:class:`wbqp.dmp.Demo` needs 3); shorter runs are discarded.
MIN_SEGMENT_SAMPLES = 3

#: Names of the position dofs written to DEMO.yaml.
DOF_NAMES = ["x", "y", "z"]


@dataclass
class DemoSegment:
    """One demonstration, written as the demo YAML of :mod:`wbqp.dmp` (see :meth:`to_demo`).

    ``frame_indices`` (n,) are source frame numbers; ``timestamps`` = frame_indices / fps [s]; ``positions`` n x 3
    [m]; ``orientations`` n x 4 (x, y, z, w); ``dropped_frames``: frames in the processed range without a board;
    ``rejected_frames``: frames whose pose was rejected (reason in ``rejection_reasons``); ``interpolated``:
    frames filled across short gaps; ``long_gaps``: (first, last) missing frames of gaps not interpolated.
    """

    frame: str
    frame_indices: np.ndarray
    timestamps: np.ndarray
    positions: np.ndarray
    orientations: np.ndarray
    dropped_frames: list[int]
    interpolated: list[int]
    rejected_frames: list[int] = field(default_factory=list)
    rejection_reasons: list[str] = field(default_factory=list)
    long_gaps: list[tuple[int, int]] = field(default_factory=list)
    filter: str = "none"
    source: str = ""

    def meta(self) -> dict:
        """The recorder's further bookkeeping, stored under ``meta`` of the demo YAML (``dropped_frames`` and
        ``interpolated`` are top-level keys of the demo format)."""
        return {
            "rejected_frames": [int(k) for k in self.rejected_frames],
            "rejection_reasons": list(self.rejection_reasons),
            "long_gaps": [[int(a), int(b)] for a, b in self.long_gaps],
            "frame_indices": [int(k) for k in self.frame_indices],
            "filter": self.filter,
            "source": self.source,
        }

    def to_demo(self):
        """This segment as a :class:`wbqp.dmp.Demo` (positions, orientations, dropped and interpolated frames;
        ``meta`` = :meth:`meta`)."""
        from wbqp.dmp import Demo

        return Demo(self.timestamps, self.positions, self.orientations, frame=self.frame,
                    dof_names=list(DOF_NAMES), meta=self.meta(),
                    dropped_frames=[int(k) for k in self.dropped_frames],
                    interpolated=[int(k) for k in self.interpolated])


@dataclass
class Recording:
    """Everything :func:`record` measured: per processed frame (``frame_indices``) the raw pose (NaN where none),
    reprojection error [px] and marker count; ``dropped_frames``, ``rejected`` (source frame -> reason) and the gap
    report (source frame numbers); the cleaned demo segment(s); ``processing_fps`` and ``warnings``."""

    frame: str
    fps: float
    frame_indices: np.ndarray
    raw_positions: np.ndarray
    raw_orientations: np.ndarray
    reprojection_error: np.ndarray
    n_markers: np.ndarray
    dropped_frames: list[int]
    rejected: dict[int, str]
    gaps: GapReport
    segments: list[DemoSegment]
    processing_fps: float
    warnings: list[str]
    discarded_segments: list[tuple[int, int]] = field(default_factory=list)

    @property
    def n_frames(self) -> int:
        return len(self.frame_indices)

    def merged(self) -> DemoSegment:
        """All segments in one demo (long gaps left out and listed in ``long_gaps``)."""
        return merge_segments(self.segments)

    def summary(self) -> dict:
        """Counts for the CLI and the logs."""
        return {
            "frames": self.n_frames,
            "samples": int(sum(len(s.frame_indices) for s in self.segments)),
            "dropped": len(self.dropped_frames),
            "rejected": len(self.rejected),
            "interpolated": len(self.gaps.interpolated),
            "segments": [[int(a), int(b)] for a, b in self.gaps.segments],
            "long_gaps": [[int(a), int(b)] for a, b in self.gaps.long_gaps],
            "discarded_segments": [[int(a), int(b)] for a, b in self.discarded_segments],
            "median_reprojection_error_px": float(np.nanmedian(self.reprojection_error))
            if np.any(np.isfinite(self.reprojection_error)) else None,
            "processing_fps": round(self.processing_fps, 1),
        }


def merge_segments(segments: list[DemoSegment]) -> DemoSegment:
    """Concatenate segments of one recording into one demo (the samples of long gaps stay missing)."""
    first = segments[0]
    return DemoSegment(
        first.frame,
        np.concatenate([s.frame_indices for s in segments]),
        np.concatenate([s.timestamps for s in segments]),
        np.vstack([s.positions for s in segments]),
        continuous_quaternions(np.vstack([s.orientations for s in segments])),
        first.dropped_frames, first.interpolated, first.rejected_frames, first.rejection_reasons,
        first.long_gaps, first.filter, first.source)


def stderr_progress(every: int = 100) -> ProgressCallback:
    """A progress callback printing ``record: frame k/N (p %), f fps`` to stderr every ``every`` frames (and at the
    last frame of a source longer than ``every``; shorter sources stay silent)."""

    def report(done: int, total: int | None, fps: float) -> None:
        if done % every == 0 or (total is not None and done == total and total >= every):
            share = f" ({100.0 * done / total:.0f} %)" if total else ""
            of = f"/{total}" if total else ""
            print(f"record: frame {done}{of}{share}, {fps:.1f} fps", file=sys.stderr, flush=True)

    return report


def record(source: str | int | Path, camera: CameraModel, board: BoardModel, *, extrinsic: Pose | None = None,
           start: float = 0.0, end: float | None = None, cleaning: CleaningOptions | None = None,
           filtering: FilterOptions | None = None, long_gap: str = "split", min_markers: int = 2,
           corner_refinement: str = "subpix", progress: ProgressCallback | None = None) -> Recording:
    """Record a demonstration from ``source`` (video file, image folder or camera index).

    ``start``/``end`` [s] select frames k with start <= k / fps <= end. Raises :class:`InputError` when the source
    cannot be read, its image size differs from CAM.yaml, or no frame shows the board.
    """
    cleaning = cleaning or CleaningOptions()
    filtering = filtering or FilterOptions()
    filtering.check_rate(camera.fps)
    if long_gap not in LONG_GAP_MODES:
        raise InputError(f"long_gap: expected one of {list(LONG_GAP_MODES)}, got {long_gap!r}")
    if start < 0 or (end is not None and end < start):
        raise InputError(f"start/end: expected 0 <= start <= end, got start={start}, end={end}")
    first = int(np.ceil(start * camera.fps - 1e-9))
    last = None if end is None else int(np.floor(end * camera.fps + 1e-9))
    tracker = BoardTracker(camera, board, min_markers=min_markers, corner_refinement=corner_refinement)
    src = open_source(source, first, last)
    warnings: list[str] = []
    if src.size != camera.size:
        src.close()
        raise InputError(f"{src.name}: images are {src.size[0]} x {src.size[1]} px but {camera.source} "
                         f"(width, height) says {camera.width} x {camera.height}")
    if src.native_fps and abs(src.native_fps - camera.fps) > 0.01 * camera.fps:
        warnings.append(f"{src.name} reports {src.native_fps:g} fps; timestamps use {camera.source} fps "
                        f"{camera.fps:g}")
    indices: list[int] = []
    rvecs: list[np.ndarray] = []
    tvecs: list[np.ndarray] = []
    errors: list[float] = []
    markers: list[int] = []
    t0 = time.perf_counter()
    try:
        for done, (k, gray) in enumerate(src, start=1):
            obs = tracker.observe(gray)
            indices.append(k)
            if obs is None:
                rvecs.append(np.full(3, np.nan))
                tvecs.append(np.full(3, np.nan))
                errors.append(np.nan)
                markers.append(0)
            else:
                rvecs.append(obs.rvec)
                tvecs.append(obs.tvec)
                errors.append(obs.reprojection_error)
                markers.append(obs.n_markers)
            if progress is not None:
                progress(done, src.total, done / max(time.perf_counter() - t0, 1e-9))
    finally:
        src.close()
    elapsed = time.perf_counter() - t0
    if not indices:
        raise InputError(f"{src.name}: no frame in the requested range (start={start} s, end={end} s)")
    if src.kind == "video" and src.total is not None and len(indices) < src.total:
        warnings.append(f"{src.name}: the video ends after frame {indices[-1]} but its header promises "
                        f"{src.total} frames from frame {first} (the file is cut short or damaged): "
                        f"{len(indices)} of them read")
    frame_idx = np.asarray(indices)
    valid = np.isfinite(np.asarray(errors))
    if not valid.any():
        raise InputError(f"{src.name}: the board ({board.source}: {board.dictionary}, ids {board.first_id}.."
                         f"{board.first_id + board.markers[0] * board.markers[1] - 1}) was not found in any of "
                         f"{len(indices)} frames")
    tv = np.asarray(tvecs)
    quat = np.full((len(indices), 4), np.nan)
    quat[valid] = rvec_to_quaternion(np.asarray(rvecs)[valid])
    pos = tv.copy()
    frame_name = "camera"
    if extrinsic is not None:
        pos[valid], quat[valid] = compose(extrinsic, tv[valid], quat[valid])
        frame_name = "base_link"
    quat[valid] = continuous_quaternions(quat[valid])
    return _clean(frame_name, camera.fps, frame_idx, pos, quat, np.asarray(errors), np.asarray(markers),
                  valid, cleaning, filtering, long_gap, str(src.name), elapsed, warnings)


def _clean(frame_name: str, fps: float, frame_idx: np.ndarray, pos: np.ndarray, quat: np.ndarray,
           errors: np.ndarray, markers: np.ndarray, valid: np.ndarray, cleaning: CleaningOptions,
           filtering: FilterOptions, long_gap: str, source: str, elapsed: float, warnings: list[str]
           ) -> Recording:
    times = frame_idx / fps
    dropped = frame_idx[~valid].tolist()
    rejected = reject_outliers(times, pos, quat, valid, errors, cleaning)
    kept = valid.copy()
    kept[list(rejected)] = False
    if not kept.any():
        raise InputError(f"{source}: every pose was rejected as an outlier ({len(rejected)} frames)")
    filled_pos, filled_quat, gaps = fill_gaps(times, pos, quat, kept, cleaning.max_gap)
    rejected_frames = [int(frame_idx[i]) for i in rejected]
    reasons = list(rejected.values())
    rejected_by_frame = dict(zip(rejected_frames, reasons))
    interpolated = [int(frame_idx[i]) for i in gaps.interpolated]
    report = GapReport([(int(frame_idx[a]), int(frame_idx[b])) for a, b in gaps.segments], interpolated,
                       [(int(frame_idx[a]), int(frame_idx[b])) for a, b in gaps.long_gaps])
    segments = []
    discarded = [(int(frame_idx[a]), int(frame_idx[b])) for a, b in gaps.segments if b - a + 1 < MIN_SEGMENT_SAMPLES]
    for first, last in discarded:
        warnings.append(f"frames {first}-{last}: fewer than {MIN_SEGMENT_SAMPLES} frames between long gaps, "
                        "discarded")
    for a, b in gaps.segments:
        if b - a + 1 < MIN_SEGMENT_SAMPLES:
            continue
        sel = slice(a, b + 1)
        p, q = smooth_poses(filled_pos[sel], filled_quat[sel], fps, filtering)
        segments.append(DemoSegment(frame_name, frame_idx[sel], times[sel], p, q, dropped, interpolated,
                                    rejected_frames, reasons, report.long_gaps, filtering.method, source))
    if not segments:
        raise InputError(f"{source}: no run of at least {MIN_SEGMENT_SAMPLES} frames with the board "
                         f"(runs: {report.segments})")
    if long_gap == "report" and len(segments) > 1:
        segments = [merge_segments(segments)]
    return Recording(frame_name, fps, frame_idx, pos, quat, errors, markers, dropped, rejected_by_frame, report,
                     segments, len(frame_idx) / max(elapsed, 1e-9), warnings, discarded)


def segment_paths(output: str | Path, n_segments: int) -> list[Path]:
    """Where :func:`save_recording` writes: ``output`` for one segment, ``<stem>_1<suffix>``... for several."""
    out = Path(output)
    if n_segments == 1:
        return [out]
    return [out.with_name(f"{out.stem}_{i + 1}{out.suffix}") for i in range(n_segments)]


def save_recording(recording: Recording, output: str | Path) -> list[Path]:
    """Write each segment of ``recording`` as demo YAML with :func:`wbqp.dmp.save_demo` (atomically; file names in
    :func:`segment_paths`). ``dropped_frames`` and ``interpolated`` are top-level keys; the rest of the bookkeeping is under ``meta``."""
    from wbqp.dmp import save_demo

    paths = segment_paths(output, len(recording.segments))
    demos = [seg.to_demo() for seg in recording.segments]
    for path, demo in zip(paths, demos):
        save_demo(path, demo)
    return paths
