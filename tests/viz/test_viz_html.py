"""Offline HTML export, checked as a file and in headless chromium (WBQP_REQUIRE_CHROMIUM=1 makes chromium
mandatory, as in CI)."""

from __future__ import annotations

import base64
import os
import re
import shutil
import subprocess
from pathlib import Path

import numpy as np
import pytest

from wbqp.errors import ConfigError
from wbqp.viz import write_html
from wbqp.viz.playback import load_playback

CHROMIUM_FLAGS = ["--headless", "--no-sandbox", "--enable-unsafe-swiftshader", "--disable-gpu",
                  "--disable-background-networking", "--disable-component-update", "--no-first-run",
                  "--hide-scrollbars", "--window-size=800,600", "--virtual-time-budget=4000"]


def _chromium() -> str:
    exe = shutil.which("chromium") or shutil.which("chromium-browser")
    if exe is None:
        if os.environ.get("WBQP_REQUIRE_CHROMIUM") == "1":
            pytest.fail("WBQP_REQUIRE_CHROMIUM=1 but no chromium on PATH")
        pytest.skip("chromium not installed")
    return exe


def _screenshot(html: Path, query: str, out: Path, tmp: Path) -> np.ndarray:
    import cv2

    profile = tmp / f"profile-{out.stem}"
    cmd = [_chromium(), *CHROMIUM_FLAGS, f"--user-data-dir={profile}", f"--screenshot={out}",
           html.resolve().as_uri() + query]
    subprocess.run(cmd, timeout=60, capture_output=True, check=False)
    img = cv2.imread(str(out))
    assert img is not None, f"chromium wrote no screenshot for {query}"
    return img


def _masks(img: np.ndarray) -> dict[str, np.ndarray]:
    """Colour classes (OpenCV HSV: H 0..180): the youBot's orange, the executed blue #1f77b4, the planned light
    blue #9ecae9, the background (white sky, light grey floor). The legend rows (top 60 px) are left out."""
    import cv2

    hsv = cv2.cvtColor(img, cv2.COLOR_BGR2HSV).astype(int)
    h, s, v = hsv[..., 0], hsv[..., 1], hsv[..., 2]
    out = {"robot": (h >= 8) & (h <= 22) & (s > 150) & (v > 100),
           "executed": (h >= 96) & (h <= 110) & (s > 140) & (v > 60),
           "planned": (h >= 96) & (h <= 110) & (s > 40) & (s <= 140) & (v > 150),
           "background": (s < 25) & (v > 180)}
    for m in out.values():
        m[:60] = False
    return out


def test_html_is_self_contained_and_replays_the_commands(youbot_run, tmp_path):
    out = tmp_path / "run.html"
    info = write_html([youbot_run], out)
    text = out.read_text(encoding="utf-8")
    assert info["bytes"] == len(text.encode("utf-8"))
    assert info["frames"] == 81 and info["duration"] == pytest.approx(4.0)
    assert "MeshCat.Viewer" in text and "handle_command_bytearray" in text
    assert not re.search(r"<script[^>]+src=|<link[^>]+href=", text)   # nothing loaded from elsewhere
    blobs = re.findall(r'"([A-Za-z0-9+/=]{40,})"', text)
    assert len(blobs) > 100
    assert any(b"set_animation" in base64.b64decode(b) for b in blobs[-1:])
    assert info["runs"][0]["robot"] == "youbot"


def test_html_write_is_atomic(youbot_run, tmp_path):
    out = tmp_path / "keep.html"
    out.write_text("previous", encoding="utf-8")
    bad = tmp_path / "bad.npz"
    bad.write_bytes(b"not a zip")
    with pytest.raises(ConfigError):
        write_html([youbot_run, bad], out)
    assert out.read_text(encoding="utf-8") == "previous"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["bad.npz", "keep.html"]


def test_chromium_screenshots_show_robot_and_paths_moving(youbot_run, tmp_path):
    """Seek to 0.5 s and 3.5 s of a 4 s run where the youBot drives 2 m along x: the robot (orange) is visible at
    both times, in different places; the planned path is drawn; the executed trail grows."""
    _chromium()
    html = tmp_path / "run.html"
    write_html([youbot_run], html)
    a = _masks(_screenshot(html, "?t=0.5", tmp_path / "a.png", tmp_path))
    b = _masks(_screenshot(html, "?t=3.5", tmp_path / "b.png", tmp_path))
    for m in (a, b):
        assert m["background"].mean() > 0.5
        assert m["robot"].sum() > 500
        assert m["planned"].sum() > 100
    assert b["executed"].sum() > 300
    assert b["executed"].sum() > 2 * a["executed"].sum()
    ca = np.argwhere(a["robot"]).mean(axis=0)
    cb = np.argwhere(b["robot"]).mean(axis=0)
    assert np.linalg.norm(cb - ca) > 60, (ca, cb)
    ref = load_playback(youbot_run)
    assert ref.q[-1, 0] - ref.q[0, 0] == pytest.approx(2.0)


def test_chromium_compare_draws_two_colours(make_run, tmp_path):
    _chromium()
    a = make_run(tmp_path / "base.npz", scans=False)
    b = make_run(tmp_path / "qp.npz", y=0.4, dx=1.5, scans=False)
    html = tmp_path / "cmp.html"
    info = write_html([a, b], html)
    assert len(info["runs"]) == 2
    import cv2

    img = _screenshot(html, "?t=4", tmp_path / "cmp.png", tmp_path)
    hsv = cv2.cvtColor(img, cv2.COLOR_BGR2HSV).astype(int)
    hsv[:60] = 0
    red = ((hsv[..., 0] <= 4) | (hsv[..., 0] >= 174)) & (hsv[..., 1] > 150) & (hsv[..., 2] > 80)
    blue = (hsv[..., 0] >= 96) & (hsv[..., 0] <= 110) & (hsv[..., 1] > 140)
    assert red.sum() > 200 and blue.sum() > 200


def test_real_run_from_the_loop_with_an_inline_scene(tmp_path):
    """A short closed-loop run (``wbqp run``) of the youBot whole-body experiment with an inline scene: the HTML
    draws its obstacles (read back from the experiment file), planned path, goal and scan hits."""
    import yaml

    from wbqp.cli import main

    src = Path(__file__).resolve().parents[2] / "experiments" / "youbot_whole_body.yaml"
    exp = yaml.safe_load(src.read_text(encoding="utf-8"))
    exp["scene"] = {"obstacles": [{"type": "box", "center": [1.2, 0.0, 0.3], "size": [0.2, 1.0, 0.6],
                                   "name": "front_wall"}]}
    exp_file = tmp_path / "exp.yaml"
    exp_file.write_text(yaml.safe_dump(exp), encoding="utf-8")
    run = tmp_path / "run.npz"
    assert main(["run", str(exp_file), "-o", str(run)]) == 0
    play = load_playback(run)
    assert play.scene is not None and [p.name for p in play.scene.primitives()] == ["front_wall"]
    assert play.goal is not None and play.scan_points is not None
    assert not play.notes
    html = tmp_path / "real.html"
    info = write_html([run], html)
    assert abs(info["frames"] - (play.duration * 20 + 1)) <= 1
    text = html.read_text(encoding="utf-8")
    blobs = [base64.b64decode(b) for b in re.findall(r'"([A-Za-z0-9+/=]{40,})"', text)]
    for name in (b"front_wall", b"/planned", b"/goal", b"/scan/", b"/trail/", b"/base_trail/", b"/robot/j"):
        assert any(name in b for b in blobs), name


def test_mesh_robot_is_drawn_from_its_meshes(make_run, tmp_path):
    """TIAGo (example-robot-data, STL meshes): every visual geometry is sent, meshes as triangle buffers."""
    import meshcat
    import umsgpack

    from wbqp.robots import load_robot
    from wbqp.viz.drawing import draw_runs
    from wbqp.viz.html import RecordingWindow

    run = make_run(tmp_path / "tiago.npz", robot_name="tiago", duration=1.0, scans=False)
    window = RecordingWindow()
    draw_runs(meshcat.Visualizer(window=window), [load_playback(run)])
    objects = [umsgpack.unpackb(c) for c in window.commands()]
    objects = [c for c in objects if c["type"] == "set_object" and "/run0/robot/" in c["path"]]
    robot = load_robot("tiago")
    assert len(objects) == len(robot.visual_model.geometryObjects)
    buffers = [c for c in objects if c["object"]["geometries"][0]["type"] == "BufferGeometry"]
    n_mesh = sum(1 for g in robot.visual_model.geometryObjects if g.meshPath.lower().endswith(".stl"))
    assert len(buffers) == n_mesh > 10


def test_same_run_gives_the_same_bytes(youbot_run, tmp_path):
    write_html([youbot_run], tmp_path / "a.html")
    write_html([youbot_run], tmp_path / "b.html")
    assert (tmp_path / "a.html").read_bytes() == (tmp_path / "b.html").read_bytes()
