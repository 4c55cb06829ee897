"""Accuracy of the recorder against a synthetic truth: test trajectories, pose errors, statistics per distance band.

Used by the accuracy test and by ``benchmarks/bench_record.py``. Errors are measured per frame between the recorded
pose and the rendered truth: position error |p - p_true| [m] of the board origin, orientation error
angle(q, q_true) = 2 acos(|q . q_true|) [rad]; the distance of a frame is |c| of the board centre c in the camera
frame [m].
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.spatial.transform import Rotation

from wbqp.record.models import BoardModel, CameraModel
from wbqp.record.poses import rotation_angle_between

#: The distance bands [m] the accuracy targets are stated for.
BANDS = ((0.5, 1.0), (1.0, 1.5))


def board_centre_offset(board: BoardModel) -> np.ndarray:
    """The board centre in the board frame [m]: (w / 2, h / 2, 0)."""
    return np.array([board.size[0] / 2, board.size[1] / 2, 0.0])


def facing_poses(centres: np.ndarray, tilt_rotvecs: np.ndarray, board: BoardModel) -> tuple[np.ndarray, np.ndarray]:
    """Camera-frame board poses whose centre is at ``centres`` (n x 3) [m], the board facing the camera (board axes
    parallel to the camera's) and tilted by ``tilt_rotvecs`` (n x 3, axis * angle [rad]).

    Returns (board origin positions n x 3, quaternions n x 4): p = c - R (w / 2, h / 2, 0).
    """
    rot = Rotation.from_rotvec(np.asarray(tilt_rotvecs, dtype=float).reshape(-1, 3))
    return np.asarray(centres, dtype=float) - rot.apply(board_centre_offset(board)), rot.as_quat()


def sweep_trajectory(n: int, fps: float, board: BoardModel, *, depth: tuple[float, float] = (0.6, 1.0),
                     tilt_deg: float = 30.0, lateral: float = 0.08) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """A smooth camera-frame trajectory of ``n`` frames at ``fps``: depth from ``depth[0]`` to ``depth[1]`` [m], the
    centre on a lateral ellipse of ``lateral`` [m per m of depth], a tilt of amplitude ``tilt_deg`` about an
    in-plane axis turning once. Returns (t [s], positions n x 3, quaternions n x 4)."""
    t = np.arange(n) / fps
    s = np.linspace(0.0, 1.0, n)
    z = depth[0] + (depth[1] - depth[0]) * s
    centres = np.column_stack([lateral * np.sin(2 * np.pi * s) * z, 0.5 * lateral * np.cos(2 * np.pi * s) * z, z])
    angle = np.deg2rad(tilt_deg) * np.sin(np.pi * s + 0.3)
    axis = np.column_stack([np.cos(2 * np.pi * s), np.sin(2 * np.pi * s), np.zeros(n)])
    pos, quat = facing_poses(centres, axis * angle[:, None], board)
    return t, pos, quat


def accuracy_trajectory(camera: CameraModel, board: BoardModel, n: int, *, depth: tuple[float, float] = (0.5, 1.5),
                        max_tilt_deg: float = 50.0, tilt_cycles: float = 3.0, fill: float = 0.5
                        ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """A smooth camera-frame trajectory of ``n`` frames for accuracy studies.

    The board centre moves in depth from ``depth[0]`` to ``depth[1]`` [m] and on a Lissajous curve laterally over
    ``fill`` of the half field of view; the board faces the camera, tilted by theta(s) = max_tilt |sin(pi cycles s)|
    about an in-plane axis that turns with s (so every tilt direction is seen). Returns (t [s], board origin
    positions n x 3 [m], quaternions n x 4).
    """
    s = np.linspace(0.0, 1.0, n)
    t = np.arange(n) / camera.fps
    z = depth[0] + (depth[1] - depth[0]) * s
    half_x = fill * (camera.width / 2) / camera.K[0, 0]
    half_y = fill * (camera.height / 2) / camera.K[1, 1]
    centres = np.column_stack([half_x * z * np.sin(2 * np.pi * 2 * s), half_y * z * np.sin(2 * np.pi * 3 * s + 0.5), z])
    tilt = np.deg2rad(max_tilt_deg) * np.abs(np.sin(np.pi * tilt_cycles * s))
    axis = np.column_stack([np.cos(2 * np.pi * 1.5 * s), np.sin(2 * np.pi * 1.5 * s), np.zeros(n)])
    pos, quat = facing_poses(centres, axis * tilt[:, None], board)
    return t, pos, quat


@dataclass(frozen=True)
class BandStats:
    """Errors of the frames whose distance lies in [low, high): counts, position median / p90 [m], orientation
    median / p90 [deg]."""

    low: float
    high: float
    frames: int
    recorded: int
    position_median: float
    position_p90: float
    orientation_median: float
    orientation_p90: float

    def line(self) -> str:
        """One human-readable line (mm, deg)."""
        return (f"{self.low:.1f}-{self.high:.1f} m: {self.recorded}/{self.frames} frames, position median "
                f"{self.position_median * 1e3:.2f} mm, p90 {self.position_p90 * 1e3:.2f} mm; orientation median "
                f"{self.orientation_median:.3f} deg, p90 {self.orientation_p90:.3f} deg")


def pose_errors(frame_indices: np.ndarray, positions: np.ndarray, orientations: np.ndarray, truth: dict
                ) -> tuple[np.ndarray, np.ndarray]:
    """Position [m] and orientation [deg] errors of recorded samples against ``truth`` (the truth YAML dict)."""
    idx = np.asarray(frame_indices, dtype=int)
    pos_err = np.linalg.norm(np.asarray(positions) - np.asarray(truth["positions"])[idx], axis=1)
    ang_err = np.rad2deg(rotation_angle_between(orientations, np.asarray(truth["orientations"])[idx]))
    return pos_err, ang_err


def band_statistics(truth: dict, board: BoardModel, frame_indices: np.ndarray, positions: np.ndarray,
                    orientations: np.ndarray, bands: tuple[tuple[float, float], ...] = BANDS) -> list[BandStats]:
    """Error statistics per distance band of the board centre (camera frame) over the recorded frames."""
    cam_pos = np.asarray(truth["camera_positions"])
    rot = Rotation.from_quat(np.asarray(truth["camera_orientations"]))
    distance = np.linalg.norm(cam_pos + rot.apply(board_centre_offset(board)), axis=1)
    idx = np.asarray(frame_indices, dtype=int)
    pos_err, ang_err = pose_errors(idx, positions, orientations, truth)
    out = []
    for low, high in bands:
        in_band = (distance >= low) & (distance < high)
        sel = in_band[idx]
        pe, ae = pos_err[sel], ang_err[sel]
        if len(pe) == 0:
            out.append(BandStats(low, high, int(in_band.sum()), 0, np.nan, np.nan, np.nan, np.nan))
            continue
        out.append(BandStats(low, high, int(in_band.sum()), int(sel.sum()), float(np.median(pe)),
                             float(np.percentile(pe, 90)), float(np.median(ae)), float(np.percentile(ae, 90))))
    return out
