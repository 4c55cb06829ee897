"""Accuracy targets of issue 4 at 1280 x 800: per distance band 0.5-1.0 m and 1.0-1.5 m, tilt up to 50 degrees,
median position error <= 2 mm, p90 <= 5 mm, median orientation error <= 0.5 degree, through a compressed video."""

from __future__ import annotations

import numpy as np
import pytest

from wbqp.record.accuracy import accuracy_trajectory, band_statistics
from wbqp.record.recorder import record
from wbqp.record.synth import render_demo


@pytest.mark.parametrize("suffix", [".avi", ".mp4"])
def test_accuracy_per_distance_band(tmp_path, hd_camera, board, suffix):
    t, pos, quat = accuracy_trajectory(hd_camera, board, 120)
    result = render_demo((t, pos, quat), hd_camera, board, tmp_path / f"accuracy{suffix}", seed=21)
    tilt = np.rad2deg(2 * np.arccos(np.clip(np.abs(np.asarray(result.truth["camera_orientations"])[:, 3]), 0, 1)))
    assert tilt.max() > 45.0
    rec = record(result.video, hd_camera, board)
    assert not rec.dropped_frames and not rec.rejected
    seg = rec.segments[0]
    stats = band_statistics(result.truth, board, seg.frame_indices, seg.positions, seg.orientations)
    for s in stats:
        print(suffix, s.line())
        assert s.recorded == s.frames >= 40
        assert s.position_median <= 0.002 and s.position_p90 <= 0.005
        assert s.orientation_median <= 0.5
