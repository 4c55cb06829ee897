"""End to end: synthetic parabola video -> record -> learn a DMP -> roll to the demo's goal vs the true path."""

from __future__ import annotations

import numpy as np
from conftest import look_at
from scipy.spatial.transform import Rotation

from wbqp.dmp import DiscreteDMP, load_demo, path_errors
from wbqp.record.cleaning import FilterOptions
from wbqp.record.recorder import record, save_recording
from wbqp.record.synth import render_demo


def test_parabola_video_to_dmp_rollout_follows_the_true_path(tmp_path, small_camera, board):
    start, goal = np.array([0.522, -0.058, 0.042]), np.array([0.537, 0.161, 0.044])   # SPEC 7, parabola 1
    ext = look_at(np.array([1.25, 0.05, 0.30]), np.array([0.50, 0.10, -0.06]))

    def path(s: np.ndarray) -> np.ndarray:
        """Minimum-jerk progress along the line start -> goal plus a 6 cm parabolic lift."""
        u = 10 * s ** 3 - 15 * s ** 4 + 6 * s ** 5
        return start + np.outer(u, goal - start) + np.outer(4 * 0.06 * u * (1 - u), [0.0, 0.0, 1.0])

    t = np.linspace(0.0, 3.0, 91)
    facing = Rotation.from_quat(ext.quaternion) * Rotation.from_euler("x", 10, degrees=True)
    quat = np.tile(facing.as_quat(), (len(t), 1))
    video = tmp_path / "parabola.avi"
    render_demo((t, path(t / 3.0), quat), small_camera, board, video, extrinsic=ext, seed=11)
    rec = record(video, small_camera, board, extrinsic=ext, filtering=FilterOptions("savgol"))
    assert len(rec.segments) == 1 and not rec.dropped_frames
    demo = load_demo(save_recording(rec, tmp_path / "parabola.yaml")[0])
    assert demo.frame == "base_link" and demo.n_samples == 91
    dmp = DiscreteDMP.from_demo(demo, n_bfs=50, dt=0.01)
    roll = dmp.rollout(goal=demo.positions[-1])
    true_path = path(np.linspace(0.0, 1.0, 3001))
    err = path_errors(roll.y, true_path)
    print(f"DMP rollout vs true parabola: E(P,Q) = {err.forward * 1e3:.2f} mm, E(Q,P) = {err.reverse * 1e3:.2f} mm, "
          f"Hausdorff {err.hausdorff * 1e3:.2f} mm")
    assert err.forward <= 0.003 and err.reverse <= 0.003
