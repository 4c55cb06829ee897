"""``wbqp play --compare`` warns when the two runs are not of the same robot, experiment, primitive or goal."""

from __future__ import annotations

import json

from wbqp.cli import main


def test_play_compare_warns_about_runs_of_different_robots(tmp_path, make_run, capsys):
    youbot = make_run(tmp_path / "youbot.npz", duration=1.0)
    hsr = make_run(tmp_path / "hsr.npz", robot_name="hsr", duration=1.0)
    out = tmp_path / "both.html"
    assert main(["play", str(youbot), "--compare", str(hsr), "--html", str(out), "--json"]) == 0
    captured = capsys.readouterr()
    warnings = json.loads(captured.out)["warnings"]
    assert warnings == ["--compare: the two runs differ in robot: youbot has 'youbot', hsr has 'hsr'"]
    assert f"wbqp: warning: {warnings[0]}\n" in captured.err and out.is_file()


def test_play_compare_of_the_same_robot_and_experiment_does_not_warn(tmp_path, make_run, capsys):
    a = make_run(tmp_path / "a.npz", duration=1.0)
    b = make_run(tmp_path / "b.npz", duration=1.0, y=0.3)
    assert main(["play", str(a), "--compare", str(b), "--html", str(tmp_path / "ab.html"), "--json"]) == 0
    captured = capsys.readouterr()
    assert json.loads(captured.out)["warnings"] == [] and "warning" not in captured.err
