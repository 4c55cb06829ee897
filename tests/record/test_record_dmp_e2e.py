"""End to end: synthetic parabola video -> record -> learn a DMP -> roll to the demo's goal vs the true path."""

from __future__ import annotations

import numpy as np

from wbqp.dmp import DiscreteDMP, load_demo, path_errors
from wbqp.record.endtoend import facing_camera, synthetic_demonstration
from wbqp.record.models import data_path, load_extrinsic


def test_parabola_video_to_dmp_rollout_follows_the_true_path(tmp_path, small_camera, board):
    start, goal = np.array([0.522, -0.058, 0.042]), np.array([0.537, 0.161, 0.044])   # SPEC 7, parabola 1

    def path(s: np.ndarray) -> np.ndarray:
        """Minimum-jerk progress along the line start -> goal plus a 6 cm parabolic lift."""
        u = 10 * s ** 3 - 15 * s ** 4 + 6 * s ** 5
        return start + np.outer(u, goal - start) + np.outer(4 * 0.06 * u * (1 - u), [0.0, 0.0, 1.0])

    t = np.linspace(0.0, 3.0, 91)
    ext = load_extrinsic(data_path("extrinsic_example.yaml"))
    made = synthetic_demonstration(t, path(t / 3.0), tmp_path, quaternions=facing_camera(ext, len(t), (10, 0, 0)),
                                   camera=small_camera, board=board, extrinsic=ext, seed=11)
    assert len(made.demo_paths) == 1 and not made.recording.dropped_frames and not made.recording.rejected
    assert min(made.synth.truth["visible_markers"]) == board.markers[0] * board.markers[1]
    demo = load_demo(made.demo_paths[0])
    assert demo.frame == "base_link" and demo.n_samples == 91 and demo.meta["filter"] == "savgol"
    dmp = DiscreteDMP.from_demo(demo, n_bfs=50, dt=0.01)
    roll = dmp.rollout(goal=demo.positions[-1])
    true_path = path(np.linspace(0.0, 1.0, 3001))
    err = path_errors(roll.y, true_path)
    print(f"DMP rollout vs true parabola: E(P,Q) = {err.forward * 1e3:.2f} mm, E(Q,P) = {err.reverse * 1e3:.2f} mm, "
          f"Hausdorff {err.hausdorff * 1e3:.2f} mm")
    assert err.forward <= 0.003 and err.reverse <= 0.003
