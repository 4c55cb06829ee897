"""Synthetic demonstrations end to end, for experiments: trajectory -> rendered video -> recorder -> demo file.

:func:`synthetic_demonstration` runs the same chain as ``wbqp synth-demo`` followed by ``wbqp record``: it renders
the board along a pose trajectory in ``base_link``, records the video with the recorder (detection, PnP,
outliers, gaps, filter) and writes the demo YAML, so an experiment learns from a demonstration that carries the
recorder's real errors, and can compare with the truth.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np
from scipy.spatial.transform import Rotation

from wbqp.record.cleaning import CleaningOptions, FilterOptions
from wbqp.record.models import BoardModel, CameraModel, data_path, load_board, load_camera, load_extrinsic
from wbqp.record.poses import Pose
from wbqp.record.recorder import Recording, record, save_recording
from wbqp.record.synth import SynthNoise, SynthResult, render_demo


@dataclass
class SyntheticDemonstration:
    """What :func:`synthetic_demonstration` made: the demo (a :class:`wbqp.dmp.Demo`, read back from its file), the
    file(s), the recording, and the renderer's result (video, truth)."""

    demo: object
    demo_paths: list[Path]
    recording: Recording
    synth: SynthResult


def facing_camera(extrinsic: Pose, n: int, tilt_deg: tuple[float, float, float] = (0.0, 0.0, 0.0)) -> np.ndarray:
    """Quaternions (n x 4) in ``base_link`` of a board whose frame is parallel to the camera's (board z along the
    optical axis: the printed side faces the camera), rotated by ``tilt_deg`` (x, y, z Euler angles in the board
    frame [deg])."""
    rot = Rotation.from_quat(extrinsic.quaternion) * Rotation.from_euler("xyz", tilt_deg, degrees=True)
    return np.tile(rot.as_quat(), (n, 1))


def synthetic_demonstration(t: np.ndarray, positions: np.ndarray, output_dir: str | Path, *,
                            quaternions: np.ndarray | None = None, camera: CameraModel | None = None,
                            board: BoardModel | None = None, extrinsic: Pose | None = None, seed: int = 0,
                            noise: SynthNoise | None = None, filtering: FilterOptions | None = None,
                            cleaning: CleaningOptions | None = None, name: str = "demo") -> SyntheticDemonstration:
    """Render and record a demonstration of the board origin moving along ``positions`` (n x 3, ``base_link`` [m])
    at times ``t`` (n,) [s].

    Defaults: the shipped 640 x 400 camera, 4 x 5 board and example extrinsic (camera 1.3 m in front of the base),
    the board facing the camera (:func:`facing_camera`), default image noise, a Savitzky-Golay filter. Writes
    ``<output_dir>/<name>.avi``, its truth YAML and ``<name>.yaml`` (or ``<name>_1.yaml``... when a long gap splits
    the demo); returns the first segment as ``demo``.
    """
    from wbqp.dmp import load_demo

    camera = camera or load_camera(data_path("camera_640x400.yaml"))
    board = board or load_board(data_path("board_4x5.yaml"))
    extrinsic = extrinsic or load_extrinsic(data_path("extrinsic_example.yaml"))
    positions = np.asarray(positions, dtype=float)
    if quaternions is None:
        quaternions = facing_camera(extrinsic, len(positions))
    out = Path(output_dir)
    out.mkdir(parents=True, exist_ok=True)
    synth = render_demo((np.asarray(t, dtype=float), positions, np.asarray(quaternions, dtype=float)), camera,
                        board, out / f"{name}.avi", extrinsic=extrinsic, seed=seed, noise=noise or SynthNoise())
    recording = record(synth.video, camera, board, extrinsic=extrinsic, cleaning=cleaning,
                       filtering=filtering or FilterOptions("savgol"))
    paths = save_recording(recording, out / f"{name}.yaml")
    return SyntheticDemonstration(load_demo(paths[0]), paths, recording, synth)
