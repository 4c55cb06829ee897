"""Recorder end to end on small synthetic videos: gaps, dropped frames, extrinsic, filters, CLI, sources."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from wbqp.cli import main
from wbqp.dmp import load_demo
from wbqp.record.accuracy import facing_poses, sweep_trajectory
from wbqp.record.cleaning import FilterOptions
from wbqp.record.models import data_path, load_extrinsic
from wbqp.record.poses import compose, rotation_angle_between
from wbqp.record.recorder import record, save_recording
from wbqp.record.synth import Occlusion, SynthNoise, load_truth, render_demo, save_trajectory_csv


def _errors(segment, truth, key="positions"):
    idx = segment.frame_indices
    pos = np.asarray(truth[key])[idx]
    quat = np.asarray(truth[key.replace("positions", "orientations")])[idx]
    return (np.linalg.norm(segment.positions - pos, axis=1),
            np.rad2deg(rotation_angle_between(segment.orientations, quat)))


@pytest.fixture(scope="module")
def gappy_video(tmp_path_factory, small_camera, board):
    """60 frames: the board fully occluded in frames 20-23 (short gap), out of view in 40-52 (long gap)."""
    t, pos, quat = sweep_trajectory(60, small_camera.fps, board)
    pos[40:53, 0] += 2.0
    out = tmp_path_factory.mktemp("gappy") / "gappy.avi"
    occl = [Occlusion(20 / 30 - 1e-6, 24 / 30 - 1e-6, 1.0)]
    result = render_demo((t, pos, quat), small_camera, board, out, seed=3, occlusions=occl)
    return result


def test_dropped_frames_are_reported_short_gaps_interpolated_long_gaps_split(gappy_video, small_camera, board):
    truth = gappy_video.truth
    assert truth["hidden_frames"] == list(range(20, 24)) + list(range(40, 53))
    rec = record(gappy_video.video, small_camera, board)
    assert rec.dropped_frames == truth["hidden_frames"]
    assert rec.gaps.interpolated == [20, 21, 22, 23]
    assert rec.gaps.segments == [(0, 39), (53, 59)]
    assert rec.gaps.long_gaps == [(40, 52)]
    assert not rec.rejected
    first = rec.segments[0]
    assert first.frame == "camera"
    assert np.allclose(first.timestamps, np.arange(40) / 30)
    pos_err, ang_err = _errors(first, truth)
    assert np.median(pos_err) < 0.005 and np.median(ang_err) < 0.5
    assert np.max(pos_err[20:24]) < 0.01
    pos_err2, _ = _errors(rec.segments[1], truth)
    assert np.median(pos_err2) < 0.008


def test_report_mode_writes_one_file_and_split_mode_one_per_segment(gappy_video, small_camera, board, tmp_path):
    rec = record(gappy_video.video, small_camera, board, long_gap="report")
    paths = save_recording(rec, tmp_path / "one.yaml")
    assert paths == [tmp_path / "one.yaml"]
    demo = load_demo(paths[0])
    assert demo.meta["long_gaps"] == [[40, 52]]
    assert demo.positions.shape == (40 + 7, 3) and demo.orientations.shape == (47, 4)
    assert demo.dropped_frames == list(range(20, 24)) + list(range(40, 53))
    assert demo.interpolated == [20, 21, 22, 23]
    assert np.allclose(demo.timestamps, np.r_[0:40, 53:60] / 30)
    split = record(gappy_video.video, small_camera, board)
    paths = save_recording(split, tmp_path / "demo.yaml")
    assert [p.name for p in paths] == ["demo_1.yaml", "demo_2.yaml"]
    assert load_demo(paths[1]).n_samples == 7


def test_start_end_select_frames(gappy_video, small_camera, board):
    rec = record(gappy_video.video, small_camera, board, start=0.5, end=1.0)
    assert rec.frame_indices[0] == 15 and rec.frame_indices[-1] == 30
    assert rec.segments[0].timestamps[0] == pytest.approx(0.5)


def test_extrinsic_gives_base_link_poses(tmp_path, small_camera, board):
    ext = load_extrinsic(data_path("extrinsic_example.yaml"))
    t, pos_c, quat_c = sweep_trajectory(30, small_camera.fps, board, depth=(0.7, 0.9))
    pos_b, quat_b = compose(ext, pos_c, quat_c)
    csv = tmp_path / "traj.csv"
    save_trajectory_csv(csv, t, pos_b, quat_b)
    result = render_demo(csv, small_camera, board, tmp_path / "ext.avi", extrinsic=ext, seed=1)
    assert result.truth["frame"] == "base_link"
    assert np.allclose(result.truth["camera_positions"], pos_c, atol=1e-9)
    rec = record(result.video, small_camera, board, extrinsic=ext)
    seg = rec.segments[0]
    assert seg.frame == "base_link"
    pos_err, ang_err = _errors(seg, result.truth)
    assert np.median(pos_err) < 0.005 and np.median(ang_err) < 0.5


def test_filters_reduce_error_against_truth_under_hand_shake(tmp_path, small_camera, board):
    t, pos, quat = sweep_trajectory(60, small_camera.fps, board, depth=(0.6, 0.8), tilt_deg=15.0)
    noise = SynthNoise(jitter=0.003, jitter_rotation=0.5)
    result = render_demo((t, pos, quat), small_camera, board, tmp_path / "shake.avi", seed=5, noise=noise)
    rms = {}
    for method in ("none", "savgol", "lowpass"):
        rec = record(result.video, small_camera, board, filtering=FilterOptions(method=method))
        pos_err, _ = _errors(rec.segments[0], result.truth, "intended_positions")
        rms[method] = float(np.sqrt(np.mean(pos_err ** 2)))
    print("hand-shake RMS position error vs intended path [mm]:", {k: round(v * 1e3, 2) for k, v in rms.items()})
    assert rms["savgol"] < 0.8 * rms["none"]
    assert rms["lowpass"] < 0.7 * rms["none"]


def test_outlier_frames_are_rejected(tmp_path, small_camera, board):
    """Two frames render a pose 8 cm off the smooth path (as a wrong PnP solution would): rejected as jumps and
    interpolated, the rest unchanged; frame numbers stay source frame numbers when reading from a later start."""
    t, pos, quat = sweep_trajectory(30, small_camera.fps, board, depth=(0.7, 0.8))
    pos[[10, 17], 1] += 0.08
    result = render_demo((t, pos, quat), small_camera, board, tmp_path / "jump.avi", seed=2)
    late = record(result.video, small_camera, board, start=5 / 30)
    assert late.rejected == {10: "jump", 17: "jump"} and late.gaps.interpolated == [10, 17]
    rec = record(result.video, small_camera, board)
    assert rec.rejected == {10: "jump", 17: "jump"}
    assert rec.gaps.interpolated == [10, 17]
    smooth_truth = np.asarray(result.truth["positions"])
    smooth_truth[[10, 17], 1] -= 0.08
    err = np.linalg.norm(rec.segments[0].positions - smooth_truth, axis=1)
    assert np.max(err) < 0.012


def test_cli_record_and_synth_demo(tmp_path, small_camera, board, capsys):
    t, pos, quat = sweep_trajectory(20, small_camera.fps, board)
    csv = tmp_path / "traj.csv"
    save_trajectory_csv(csv, t, pos, quat)
    cam, brd = str(data_path("camera_640x400.yaml")), str(data_path("board_4x5.yaml"))
    assert main(["synth-demo", str(csv), "--camera", cam, "--board", brd, "-o", str(tmp_path / "v.mp4"),
                 "--seed", "4", "--noise", "jitter=0.001", "blur=0.8", "--json"]) == 0
    assert (tmp_path / "v.mp4.truth.yaml").is_file()
    capsys.readouterr()
    assert main(["record", str(tmp_path / "v.mp4"), "--camera", cam, "--board", brd, "-o",
                 str(tmp_path / "demo.yaml"), "--filter", "lowpass", "--progress-every", "10", "--json"]) == 0
    captured = capsys.readouterr()
    assert "record: frame 10/20" in captured.err
    demo = load_demo(tmp_path / "demo.yaml")
    assert demo.frame == "camera" and demo.meta["filter"] == "lowpass" and demo.n_samples == 20
    truth = load_truth(tmp_path / "v.mp4.truth.yaml")
    assert len(truth["intended_positions"]) == 20 and load_demo(tmp_path / "v.mp4.truth.yaml").n_samples == 20


def test_image_folder_source(tmp_path, small_camera, board):
    t, pos, quat = sweep_trajectory(12, small_camera.fps, board)
    result = render_demo((t, pos, quat), small_camera, board, tmp_path / "frames", seed=6)
    assert len(list((tmp_path / "frames").glob("frame_*.png"))) == 12
    rec = record(tmp_path / "frames", small_camera, board)
    pos_err, _ = _errors(rec.segments[0], result.truth)
    assert rec.n_frames == 12 and np.median(pos_err) < 0.004


def test_single_pose_frames_recover_rotation(tmp_path, small_camera, board):
    """A strongly tilted board (45 deg about its x axis) at 0.8 m: the orientation is recovered."""
    n = 6
    centres = np.tile([0.0, 0.0, 0.8], (n, 1))
    rv = np.tile(Rotation.from_euler("x", 45, degrees=True).as_rotvec(), (n, 1))
    pos, quat = facing_poses(centres, rv, board)
    result = render_demo((np.arange(n) / 30, pos, quat), small_camera, board, tmp_path / "tilt.avi", seed=7)
    rec = record(result.video, small_camera, board)
    _, ang_err = _errors(rec.segments[0], result.truth)
    assert np.median(ang_err) < 0.5


def test_timestamps_follow_the_camera_fps_and_a_mismatch_is_warned(gappy_video, small_camera, board):
    cam25 = dataclasses.replace(small_camera, fps=25.0)
    rec = record(gappy_video.video, cam25, board, end=0.4)
    assert np.allclose(rec.segments[0].timestamps, np.arange(11) / 25.0)
    assert any("reports 30 fps; timestamps use" in w for w in rec.warnings)
