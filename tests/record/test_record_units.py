"""Unit tests of the recorder's pure parts: pose arithmetic, outlier rejection, gaps, filters, renderer seeding."""

from __future__ import annotations

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from wbqp.errors import InputError
from wbqp.record.accuracy import sweep_trajectory
from wbqp.record.cleaning import CleaningOptions, FilterOptions, fill_gaps, reject_outliers, smooth_poses
from wbqp.record.models import data_path, load_board, load_camera, load_extrinsic
from wbqp.record.poses import Pose, compose, continuous_quaternions, interpolate_poses, rotation_angle_between
from wbqp.record.synth import SynthNoise, hand_shake, render_frames


def test_example_files_load():
    cam = load_camera(data_path("camera_1280x800.yaml"))
    assert cam.size == (1280, 800) and not cam.has_distortion
    assert load_camera(data_path("camera_640x400.yaml")).has_distortion
    board = load_board(data_path("board_4x5.yaml"))
    assert board.size == pytest.approx((0.21, 0.265))
    ext = load_extrinsic(data_path("extrinsic_example.yaml"))
    forward = ext.rotation[:, 2]
    assert np.allclose(forward, [-0.848, 0.0, -0.530], atol=1e-3)  # looks back at the robot, 32 deg down


def test_compose_and_inverse_round_trip():
    rng = np.random.default_rng(0)
    a = Pose(rng.normal(size=3), Rotation.random(random_state=1).as_quat())
    pos, quat = rng.normal(size=(5, 3)), Rotation.random(5, random_state=2).as_quat()
    p1, q1 = compose(a, pos, quat)
    p2, q2 = compose(a.inverse(), p1, q1)
    assert np.allclose(p2, pos) and np.all(rotation_angle_between(q2, quat) < 1e-7)
    assert np.allclose(p1[0], a.rotation @ pos[0] + a.position)


def test_continuous_quaternions_and_interpolation():
    q = Rotation.from_euler("z", np.linspace(0, 90, 4)[:, None], degrees=True).as_quat()
    q[[1, 3]] *= -1
    c = continuous_quaternions(q)
    assert np.all(np.einsum("ij,ij->i", c[1:], c[:-1]) > 0)
    pos, quat = interpolate_poses(np.array([0.0, 1.0]), np.array([[0, 0, 0], [1, 2, 3.0]]),
                                  Rotation.from_euler("z", [[0], [90]], degrees=True).as_quat(), np.array([0.25]))
    assert np.allclose(pos, [[0.25, 0.5, 0.75]])
    assert Rotation.from_quat(quat[0]).as_euler("xyz", degrees=True)[2] == pytest.approx(22.5)


def _line(n=30):
    t = np.arange(n) / 30.0
    pos = np.column_stack([0.5 * t, 0.1 * np.sin(t), np.ones(n)])
    quat = Rotation.from_euler("z", 30 * t[:, None], degrees=True).as_quat()
    return t, pos, quat


def test_reject_outliers_by_reprojection_and_jumps():
    t, pos, quat = _line()
    pos[5, 2] += 0.05
    quat[0] = Rotation.from_euler("x", 40, degrees=True).as_quat()
    quat[20] = Rotation.from_euler("x", 25, degrees=True).as_quat()
    valid = np.ones(len(t), bool)
    valid[12] = False
    err = np.full(len(t), 0.3)
    err[9] = 5.0
    rej = reject_outliers(t, pos, quat, valid, err, CleaningOptions())
    assert rej == {0: "jump", 5: "jump", 9: "reprojection", 20: "jump"}


def test_jump_test_does_not_reach_across_long_gaps():
    """Three frames seen 20 cm away between two 0.2 s gaps are judged on their own (kept), not against the frames
    beyond the gaps (which would reject them when the gaps count as short)."""
    t, pos, quat = _line(40)
    pos[16:19, 1] += 0.2
    valid = np.zeros(len(t), bool)
    valid[0:10] = valid[16:19] = valid[25:] = True
    err = np.full(len(t), 0.3)
    assert reject_outliers(t, pos, quat, valid, err, CleaningOptions(max_gap=0.1)) == {}
    assert reject_outliers(t, pos, quat, valid, err, CleaningOptions(max_gap=1.0)) == {16: "jump", 17: "jump",
                                                                                    18: "jump"}


def test_fill_gaps_interpolates_short_and_splits_long():
    t, pos, quat = _line()
    valid = np.ones(len(t), bool)
    valid[[0, 4, 5, 6]] = False
    valid[15:25] = False
    truth = pos.copy()
    p, q, report = fill_gaps(t, np.where(valid[:, None], pos, np.nan), np.where(valid[:, None], quat, np.nan),
                             valid, max_gap=0.2)
    assert report.segments == [(1, 14), (25, 29)] and report.long_gaps == [(15, 24)]
    assert report.interpolated == [4, 5, 6]
    assert np.allclose(p[4:7, 0], truth[4:7, 0])
    assert np.all(rotation_angle_between(q[4:7], quat[4:7]) < 1e-9)  # slerp is exact at constant angular rate


@pytest.mark.parametrize("method", ["savgol", "lowpass"])
def test_smooth_poses_removes_tremor_and_keeps_slow_motion(method):
    n, fps = 90, 30.0
    t = np.arange(n) / fps
    slow = np.column_stack([0.2 * t, 0.05 * np.sin(t), np.zeros(n)])
    quat = Rotation.from_euler("z", 10 * t[:, None], degrees=True).as_quat()
    shake = hand_shake(n, fps, 0.002, (5.0, 10.0), np.random.default_rng(3))
    rv = hand_shake(n, fps, np.deg2rad(0.5), (5.0, 10.0), np.random.default_rng(4))
    noisy_q = (Rotation.from_rotvec(rv) * Rotation.from_quat(quat)).as_quat()
    p, q = smooth_poses(slow + shake, noisy_q, fps, FilterOptions(method))
    assert np.sqrt(np.mean((p - slow) ** 2)) < 0.35 * np.sqrt(np.mean(shake ** 2))
    ang = rotation_angle_between(q, quat)
    assert np.sqrt(np.mean(ang ** 2)) < 0.5 * np.sqrt(np.mean(np.sum(rv ** 2, axis=1)))
    assert np.allclose(np.linalg.norm(q, axis=1), 1.0)


def test_filter_options_are_checked():
    with pytest.raises(InputError, match="filter: expected one of"):
        FilterOptions("kalman")
    with pytest.raises(InputError, match="below the Nyquist frequency"):
        smooth_poses(np.zeros((20, 3)), np.tile([0, 0, 0, 1.0], (20, 1)), 4.0, FilterOptions("lowpass"))


def test_renderer_is_seeded():
    cam = load_camera(data_path("camera_640x400.yaml"))
    board = load_board(data_path("board_4x5.yaml"))
    t, pos, quat = sweep_trajectory(3, cam.fps, board)
    noise = SynthNoise(jitter=0.002, occlusion=2.0)

    def run(seed):
        truth, frames = render_frames(t, pos, quat, cam, board, seed=seed, noise=noise)
        return truth, np.stack(list(frames))

    (ta, a), (tb, b), (_, c) = run(1), run(1), run(2)
    assert np.array_equal(a, b) and ta["positions"] == tb["positions"]
    assert not np.array_equal(a, c)
    assert np.allclose(ta["intended_positions"], pos)


def test_board_seen_from_behind_is_not_drawn_and_counts_as_hidden():
    cam = load_camera(data_path("camera_640x400.yaml"))
    board = load_board(data_path("board_4x5.yaml"))
    t, pos, quat = sweep_trajectory(2, cam.fps, board)
    # turned half a turn about its x axis and moved along its y axis by its height: the same area of the image,
    # seen from the back
    flipped = (Rotation.from_quat(quat) * Rotation.from_rotvec([np.pi, 0, 0])).as_quat()
    behind = pos + Rotation.from_quat(quat).as_matrix()[:, :, 1] * 0.265
    noise = SynthNoise(blur=0.0, pixel=0.0, lighting=0.0)
    truth_front, front = render_frames(t, pos, quat, cam, board, seed=4, noise=noise)
    truth_back, back = render_frames(t, behind, flipped, cam, board, seed=4, noise=noise)
    front, back = np.stack(list(front)), np.stack(list(back))
    assert min(truth_front["visible_markers"]) == 20 and max(truth_back["visible_markers"]) == 0
    _, empty = render_frames(t, pos + [5.0, 0, 0], quat, cam, board, seed=4, noise=noise)
    assert np.array_equal(back, np.stack(list(empty))) and not np.array_equal(front, back)
