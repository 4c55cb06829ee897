"""Demonstration recording from an ArUco board (SPEC section 3) and a synthetic renderer with a known truth.

Python API (imported lazily so that ``wbqp --help`` does not load OpenCV)::

    from wbqp.record import load_camera, load_board, load_extrinsic, record, save_recording, render_demo

    camera, board = load_camera("cam.yaml"), load_board("board.yaml")
    truth = render_demo("traj.csv", camera, board, "demo.avi", seed=1)          # video + demo.avi.truth.yaml
    rec = record("demo.avi", camera, board, filtering=FilterOptions("savgol"))   # poses, gaps, outliers
    save_recording(rec, "demo.yaml")                                             # the DEMO.yaml of wbqp.dmp

Modules: :mod:`~wbqp.record.models` (YAML formats), :mod:`~wbqp.record.sources` (video, folder, camera),
:mod:`~wbqp.record.tracking` (detection + PnP), :mod:`~wbqp.record.cleaning` (outliers, gaps, filters),
:mod:`~wbqp.record.recorder` (the pipeline), :mod:`~wbqp.record.synth` (the renderer), :mod:`~wbqp.record.endtoend`
(trajectory -> video -> demo in one call, for experiments), :mod:`~wbqp.record.accuracy`, :mod:`~wbqp.record.poses`.
"""

from __future__ import annotations

from wbqp._lazy import lazy_exports

_EXPORTS = {
    "BoardModel": "models", "CameraModel": "models", "load_board": "models", "load_camera": "models",
    "load_extrinsic": "models", "data_path": "models",
    "Pose": "poses",
    "BoardTracker": "tracking", "BoardObservation": "tracking",
    "CleaningOptions": "cleaning", "FilterOptions": "cleaning",
    "DemoSegment": "recorder", "Recording": "recorder", "record": "recorder", "save_recording": "recorder",
    "stderr_progress": "recorder",
    "Occlusion": "synth", "SynthNoise": "synth", "SynthResult": "synth", "render_demo": "synth",
    "render_frames": "synth", "load_trajectory_csv": "synth", "save_trajectory_csv": "synth", "load_truth": "synth",
    "SyntheticDemonstration": "endtoend", "synthetic_demonstration": "endtoend", "facing_camera": "endtoend",
}

__all__ = list(_EXPORTS)

__getattr__, __dir__ = lazy_exports(globals(), _EXPORTS)
