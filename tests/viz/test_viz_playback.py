"""What the viewer takes from a run file: source selection, optional keys, scene resolution."""

from __future__ import annotations

import numpy as np
import pytest
import yaml

from wbqp.control.runfile import load_run, save_run
from wbqp.errors import ConfigError
from wbqp.viz.playback import load_playback

SCENE = {"obstacles": [{"type": "cylinder", "center": [1.0, 1.0, 0.3], "radius": 0.1, "height": 0.6,
                        "name": "post"}]}


def test_sources_pick_true_or_believed(youbot_run):
    gt = load_playback(youbot_run)
    od = load_playback(youbot_run, "odometry")
    data = load_run(youbot_run)
    assert np.array_equal(gt.q, data["q_true"]) and np.array_equal(od.q, data["q_odom"])
    assert np.array_equal(gt.ee, data["ee_true"][:, :3]) and np.array_equal(od.ee, data["ee_believed"][:, :3])
    with pytest.raises(ConfigError):
        load_playback(youbot_run, "belief")


def test_mapping_input_equals_file_input(youbot_run):
    a = load_playback(youbot_run)
    b = load_playback(load_run(youbot_run), name="youbot")
    assert np.array_equal(a.q, b.q) and np.array_equal(a.planned, b.planned) and a.label == b.label


def test_optional_keys_and_their_fallbacks(youbot_run):
    p = load_playback(youbot_run)
    data = load_run(youbot_run)
    assert np.array_equal(p.planned, data["ee_ref"][:, :3])
    assert np.array_equal(p.goal, data["ee_ref"][-1, :3])
    assert any("path_planned" in n for n in p.notes)
    data["path_planned"] = data["ee_ref"][::5, :3] + 0.01
    data["goal"] = np.array([1.0, 2.0, 0.5])
    q = load_playback(data)
    assert q.planned.shape == data["path_planned"].shape and np.array_equal(q.goal, [1.0, 2.0, 0.5])
    assert not any("path_planned" in n for n in q.notes)


def _with_scene(youbot_run, scene):
    data = load_run(youbot_run)
    data["meta"] = {**data["meta"], "scene": scene}
    return data


def test_scene_forms(youbot_run, tmp_path):
    assert [p.name for p in load_playback(_with_scene(youbot_run, SCENE)).scene.primitives()] == ["post"]
    scene_file = tmp_path / "scene.yaml"
    scene_file.write_text(yaml.safe_dump(SCENE), encoding="utf-8")
    assert load_playback(_with_scene(youbot_run, str(scene_file))).scene.primitives()[0].name == "post"
    exp_file = tmp_path / "exp.yaml"
    exp_file.write_text(yaml.safe_dump({"name": "e", "scene": SCENE}), encoding="utf-8")
    assert load_playback(_with_scene(youbot_run, str(exp_file))).scene.primitives()[0].name == "post"
    exp_ref = tmp_path / "exp_ref.yaml"
    exp_ref.write_text(yaml.safe_dump({"name": "e", "scene": "scene.yaml"}), encoding="utf-8")
    assert load_playback(_with_scene(youbot_run, str(exp_ref))).scene.primitives()[0].name == "post"
    inline = _with_scene(youbot_run, "inline")
    inline["meta"]["experiment_file"] = str(exp_file)
    assert load_playback(inline).scene.primitives()[0].name == "post"
    gone = load_playback(_with_scene(youbot_run, str(tmp_path / "gone.yaml")))
    assert gone.scene is None and any("not found" in n for n in gone.notes)
    assert load_playback(_with_scene(youbot_run, None)).scene is None
    with pytest.raises(ConfigError, match="scene"):
        load_playback(_with_scene(youbot_run, 3))


def test_bad_scene_mapping_names_the_key(youbot_run):
    bad = {"obstacles": [{"type": "box", "center": [0, 0], "size": [1, 1, 1]}]}
    with pytest.raises(ConfigError, match="center"):
        load_playback(_with_scene(youbot_run, bad))


def test_non_finite_configuration_and_decreasing_time(youbot_run, tmp_path):
    data = load_run(youbot_run)
    meta = data.pop("meta")
    data.pop("version")
    q = data["q_true"].copy()
    q[3, 0] = np.nan
    path = save_run(tmp_path / "nan.npz", {**data, "q_true": q}, meta)
    with pytest.raises(ConfigError, match="q_true"):
        load_playback(path)
    t = data["t"].copy()
    t[5] = -1.0
    path = save_run(tmp_path / "time.npz", {**data, "t": t}, meta)
    with pytest.raises(ConfigError, match="'t'"):
        load_playback(path)
