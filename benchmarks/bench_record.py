"""Recorder benchmark: throughput at 1280 x 800 and accuracy per distance band, against named peers.

Renders a synthetic MJPG video (board at 0.5-1.5 m, tilt up to 50 deg, wbqp.record.synth default noise and a
harder noise set), then measures:

- throughput of ``wbqp.record.record`` end to end (decode + detect + PnP + cleaning) [frames/s], and of the tracker
  alone on decoded frames, for the peers: wbqp's default (SUBPIX, corner-shrink compensation, region tracking),
  the same without region tracking, plain SUBPIX, no refinement, CONTOUR and APRILTAG (OpenCV's corner refinements,
  whole-image search; APRILTAG on a subset, it is slow);
- median / p90 position and orientation errors per band (0.5-1.0 m, 1.0-1.5 m) for each peer.

Run: ``/work/venv/bin/python benchmarks/bench_record.py [--frames 150] [--apriltag-frames 20]``.
"""

from __future__ import annotations

import argparse
import os
import tempfile
import time
from pathlib import Path

import numpy as np

from wbqp.record.accuracy import accuracy_trajectory, band_statistics
from wbqp.record.models import data_path, load_board, load_camera
from wbqp.record.poses import rvec_to_quaternion
from wbqp.record.recorder import record
from wbqp.record.sources import open_source
from wbqp.record.synth import SynthNoise, render_demo
from wbqp.record.tracking import BoardTracker

#: (label, corner refinement, corner-shrink compensation, region tracking)
PEERS = (
    ("wbqp (subpix+shrink+roi)", "subpix", True, True),
    ("wbqp without roi", "subpix", True, False),
    ("subpix", "subpix", False, False),
    ("none", "none", False, False),
    ("contour", "contour", False, False),
    ("apriltag", "apriltag", False, False),
)


def _track(frames, camera, board, refinement, compensation, roi):
    tracker = BoardTracker(camera, board, corner_refinement=refinement, shrink_compensation=compensation,
                           roi_tracking=roi)
    idx, pos, quat = [], [], []
    t0 = time.perf_counter()
    for k, gray in frames:
        obs = tracker.observe(gray)
        if obs is not None:
            idx.append(k)
            pos.append(obs.tvec)
            quat.append(rvec_to_quaternion(obs.rvec)[0])
    elapsed = time.perf_counter() - t0
    return np.array(idx, dtype=int), np.array(pos), np.array(quat), len(frames) / elapsed


def run_condition(name: str, noise: SynthNoise, n_frames: int, n_april: int, folder: Path) -> None:
    camera = load_camera(data_path("camera_1280x800.yaml"))
    board = load_board(data_path("board_4x5.yaml"))
    t, pos, quat = accuracy_trajectory(camera, board, n_frames)
    t0 = time.perf_counter()
    result = render_demo((t, pos, quat), camera, board, folder / f"{name}.avi", seed=1, noise=noise)
    render_fps = n_frames / (time.perf_counter() - t0)
    load = os.getloadavg()[0]
    print(f"\n== {name} noise: {n_frames} frames 1280 x 800 MJPG (rendered at {render_fps:.1f} fps); "
          f"load average {load:.1f} on {os.cpu_count()} cores (timings are per process, shared machine)")
    t0 = time.perf_counter()
    rec = record(result.video, camera, board)
    e2e_fps = rec.n_frames / (time.perf_counter() - t0)
    src = open_source(result.video)
    frames = list(src)
    src.close()
    print(f"record() end to end (decode + track + clean): {e2e_fps:.1f} fps (target >= 30)")
    base_fps = None
    for label, refinement, compensation, roi in PEERS:
        subset = frames if refinement != "apriltag" else frames[:: max(1, len(frames) // n_april)]
        idx, p, q, fps = _track(subset, camera, board, refinement, compensation, roi)
        base_fps = base_fps or fps
        print(f"  {label:26s} tracker {fps:7.1f} fps ({fps / base_fps:4.2f} x wbqp), "
              f"{len(idx)}/{len(subset)} frames with a pose")
        for stats in band_statistics(result.truth, board, idx, p, q):
            print(f"      {stats.line()}")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--frames", type=int, default=150)
    parser.add_argument("--apriltag-frames", type=int, default=20)
    args = parser.parse_args()
    with tempfile.TemporaryDirectory() as tmp:
        run_condition("default", SynthNoise(), args.frames, args.apriltag_frames, Path(tmp))
        run_condition("hard", SynthNoise(blur=1.2, pixel=5.0, lighting=0.3), args.frames, args.apriltag_frames,
                      Path(tmp))


if __name__ == "__main__":
    main()
