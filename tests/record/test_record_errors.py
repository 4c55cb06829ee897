"""Bad input gives errors naming the file, the key and what was expected; a failed run never replaces an output."""

from __future__ import annotations

import numpy as np
import pytest

from wbqp.cli import main
from wbqp.errors import ConfigError, InputError
from wbqp.record.accuracy import sweep_trajectory
from wbqp.record.cleaning import CleaningOptions
from wbqp.record.models import data_path, load_board, load_camera
from wbqp.record.recorder import record
from wbqp.record.synth import load_trajectory_csv, parse_noise, render_demo

CAM = str(data_path("camera_640x400.yaml"))
BOARD = str(data_path("board_4x5.yaml"))


@pytest.fixture(scope="module")
def no_board_video(tmp_path_factory, small_camera, board):
    """10 frames of background only (the board is 3 m to the side)."""
    t, pos, quat = sweep_trajectory(10, small_camera.fps, board)
    pos[:, 0] += 3.0
    return render_demo((t, pos, quat), small_camera, board, tmp_path_factory.mktemp("nb") / "empty.avi").video


def _write(path, text):
    path.write_text(text)
    return path


def test_missing_video(small_camera, board, tmp_path):
    with pytest.raises(InputError, match="nothere.avi: no such video file"):
        record(tmp_path / "nothere.avi", small_camera, board)


def test_unreadable_video(small_camera, board, tmp_path):
    bad = tmp_path / "garbage.avi"
    bad.write_bytes(b"RIFF" + bytes(range(256)) * 40)
    with pytest.raises(InputError, match=r"garbage\.avi: (cannot open as a video|no frame could be decoded)"):
        record(bad, small_camera, board)


def test_empty_folder(small_camera, board, tmp_path):
    (tmp_path / "frames").mkdir()
    (tmp_path / "frames" / "notes.txt").write_text("no image here")
    with pytest.raises(InputError, match=r"frames: the folder holds no image \(expected files ending in .png"):
        record(tmp_path / "frames", small_camera, board)


def test_camera_needs_an_end(small_camera, board):
    with pytest.raises(InputError, match="camera 7: a live camera needs an end time"):
        record(7, small_camera, board)


def test_video_without_board_fails_and_keeps_the_existing_output(no_board_video, tmp_path, capsys):
    out = _write(tmp_path / "demo.yaml", "previous: content\n")
    with pytest.raises(InputError, match=r"empty\.avi: the board .*DICT_4X4_50, ids 0\.\.19.* not found in any of 10"):
        record(no_board_video, load_camera(CAM), load_board(BOARD))
    assert main(["record", str(no_board_video), "--camera", CAM, "--board", BOARD, "-o", str(out)]) == 2
    assert "wbqp: error:" in capsys.readouterr().err
    assert out.read_text() == "previous: content\n"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["demo.yaml"]


def test_image_size_must_match_the_camera(no_board_video, board):
    hd = load_camera(data_path("camera_1280x800.yaml"))
    with pytest.raises(InputError, match=r"images are 640 x 400 px but .*camera_1280x800.yaml .* 1280 x 800"):
        record(no_board_video, hd, board)


def test_codec_that_cannot_be_opened_keeps_existing_files(tmp_path, small_camera, board):
    video = tmp_path / "out.mp4"
    video.write_bytes(b"old video")
    truth = _write(tmp_path / "out.mp4.truth.yaml", "old: truth\n")
    t, pos, quat = sweep_trajectory(5, small_camera.fps, board)
    with pytest.raises(InputError, match=r"out\.mp4: cannot open a video writer with codec H264"):
        render_demo((t, pos, quat), small_camera, board, video, codec="H264")
    assert video.read_bytes() == b"old video" and truth.read_text() == "old: truth\n"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["out.mp4", "out.mp4.truth.yaml"]
    with pytest.raises(InputError, match="unknown video file ending"):
        render_demo((t, pos, quat), small_camera, board, tmp_path / "out.xyz")


def test_unknown_dictionary(tmp_path):
    path = _write(tmp_path / "board.yaml", "type: grid\ndictionary: DICT_4X4_51\nmarkers: [4, 5]\n"
                                           "marker_length: 0.04\nmarker_separation: 0.01\n")
    with pytest.raises(ConfigError, match=r"board.yaml: key 'dictionary': expected an OpenCV predefined dictionary "
                                          r"name \(DICT_4X4_100, .*got 'DICT_4X4_51'"):
        load_board(path)


def test_board_needs_enough_ids(tmp_path):
    path = _write(tmp_path / "board.yaml", "type: grid\ndictionary: DICT_4X4_50\nmarkers: [8, 8]\n"
                                           "marker_length: 0.04\nmarker_separation: 0.01\n")
    with pytest.raises(ConfigError, match="key 'markers': expected at most 50 markers"):
        load_board(path)


@pytest.mark.parametrize(("k_text", "expected"), [
    ("[[450, 0, 320], [0, 450, 200]]", "expected a 3 x 3 matrix"),
    ("[[450, 0, 320, 0], [0, 450, 200, 0], [0, 0, 1, 0]]", "expected a 3 x 3 matrix"),
    ("[[450, 0, 320], [0, 450, 200], [0, 0, 2]]", r"expected \[\[fx, s, cx\], \[0, fy, cy\], \[0, 0, 1\]\]"),
])
def test_k_must_be_3x3_intrinsics(tmp_path, k_text, expected):
    path = _write(tmp_path / "cam.yaml", f"width: 640\nheight: 400\nfps: 30\nK: {k_text}\ndist: [0, 0, 0, 0]\n")
    with pytest.raises(ConfigError, match=rf"cam.yaml: key 'K': {expected}"):
        load_camera(path)


def test_dist_length_and_cli_error(tmp_path, capsys, no_board_video):
    path = _write(tmp_path / "cam.yaml", "width: 640\nheight: 400\nfps: 30\n"
                                         "K: [[450, 0, 320], [0, 450, 200], [0, 0, 1]]\ndist: [0, 0, 0]\n")
    with pytest.raises(ConfigError, match="key 'dist': expected 0, 4, 5, 8, 12, 14 coefficients"):
        load_camera(path)
    assert main(["record", str(no_board_video), "--camera", str(path), "--board", BOARD, "-o",
                 str(tmp_path / "d.yaml")]) == 2
    assert "cam.yaml: key 'dist'" in capsys.readouterr().err
    assert not (tmp_path / "d.yaml").exists()


def test_bad_trajectory_csv_and_noise(tmp_path):
    with pytest.raises(ConfigError, match="key 'line 3': expected 8 finite numbers"):
        load_trajectory_csv(_write(tmp_path / "a.csv", "t,x,y,z,qx,qy,qz,qw\n0,0,0,1,0,0,0,1\n1,0,0,1,0,0,0\n"))
    with pytest.raises(ConfigError, match="key 't': expected strictly increasing times"):
        load_trajectory_csv(_write(tmp_path / "b.csv", "0,0,0,1,0,0,0,1\n0,0,0,1,0,0,0,1\n"))
    with pytest.raises(InputError, match="--noise 'blurr=1': expected KEY=VALUE with KEY one of"):
        parse_noise(["blurr=1"])
    with pytest.raises(InputError, match="expected a float value for jitter"):
        parse_noise(["jitter=much"])
    assert parse_noise(["background=false", "jitter=0.002"]).background is False


def test_corrupt_image_in_folder_fails_without_output(tmp_path, small_camera, board, capsys):
    t, pos, quat = sweep_trajectory(4, small_camera.fps, board)
    render_demo((t, pos, quat), small_camera, board, tmp_path / "frames")
    (tmp_path / "frames" / "frame_00002.png").write_bytes(b"not a png")
    out = tmp_path / "demo.yaml"
    assert main(["record", str(tmp_path / "frames"), "--camera", CAM, "--board", BOARD, "-o", str(out)]) == 2
    assert "frame_00002.png: cannot read the image" in capsys.readouterr().err
    assert not out.exists()
    assert np.all([p.suffix == ".png" for p in (tmp_path / "frames").iterdir()])


def test_start_after_the_end_of_the_video_and_bad_cleaning_bounds(no_board_video, small_camera, board):
    with pytest.raises(InputError, match=r"empty\.avi: the start is frame 300 but the video has 10 frames"):
        record(no_board_video, small_camera, board, start=10.0)
    with pytest.raises(InputError, match="start/end: expected 0 <= start <= end"):
        record(no_board_video, small_camera, board, start=1.0, end=0.5)
    with pytest.raises(InputError, match="cleaning: expected jump_window >= 0 and max_gap >= 0 s"):
        CleaningOptions(max_gap=-1.0)


def test_negative_seed_is_a_usage_error(tmp_path, capsys):
    traj = _write(tmp_path / "t.csv", "t,x,y,z,qx,qy,qz,qw\n0,0,0,0.8,0,0,0,1\n1,0,0,0.8,0,0,0,1\n")
    with pytest.raises(SystemExit) as info:
        main(["synth-demo", str(traj), "--camera", CAM, "--board", BOARD, "-o", str(tmp_path / "v.avi"),
              "--seed", "-1"])
    err = capsys.readouterr().err
    assert info.value.code == 2 and err.startswith("wbqp: error: synth-demo: argument --seed: expected an integer")
    assert sorted(p.name for p in tmp_path.iterdir()) == ["t.csv"]


def test_video_in_a_codec_that_cannot_be_decoded(no_board_video, tmp_path, capsys):
    """A well-formed AVI whose stream says codec ZZZZ (no decoder): a clear one-line error, the output kept."""
    data = no_board_video.read_bytes()
    assert data.count(b"MJPG") >= 1
    video = tmp_path / "zz.avi"
    video.write_bytes(data.replace(b"MJPG", b"ZZZZ"))
    out = _write(tmp_path / "demo.yaml", "previous: content\n")
    assert main(["record", str(video), "--camera", CAM, "--board", BOARD, "-o", str(out)]) == 2
    err = capsys.readouterr().err
    assert err.startswith("wbqp: error: ") and "zz.avi: cannot open as a video" in err and err.count("\n") == 1
    assert out.read_text() == "previous: content\n"
