"""The public Python API: the README's example as written there, a resolver object passed to run_experiment, a QP
weight changed in Python between two runs."""

from __future__ import annotations

import dataclasses
import re
from pathlib import Path

import numpy as np
import pytest

import wbqp

ROOT = Path(__file__).resolve().parents[2]
EXP = ROOT / "experiments"


def test_readme_python_example_runs(tmp_path, monkeypatch, capsys):
    readme = (ROOT / "README.md").read_text(encoding="utf-8")
    section = readme[readme.index("## Python\n"):]
    code = re.search(r"```python\n(.*?)```\n", section, re.DOTALL).group(1)
    (tmp_path / "experiments").symlink_to(EXP)
    monkeypatch.chdir(tmp_path)
    exec(compile(code, "README.md", "exec"), {})  # noqa: S102 - the README's own example, run as written
    out = capsys.readouterr().out
    assert out.startswith("reached goal error ")
    assert (tmp_path / "run.npz").is_file() and (tmp_path / "run.html").stat().st_size > 10_000
    assert wbqp.load_run(tmp_path / "run.npz")["meta"]["controller"] == "qp"
    assert "qp_posture" in out and "baseline" in out


def test_import_wbqp_exports_names_lazily():
    assert set(wbqp.__all__) <= set(dir(wbqp))
    assert callable(wbqp.run_experiment) and wbqp.Status.STOPPED == 2


def _qp(robot, base_weight: float):
    """The youBot's whole-body QP built from task and constraint objects in Python."""
    cols = wbqp.variable_columns(robot.nv, robot.base_locked)
    tasks = [wbqp.FrameTask(robot, cols, np.diag([1.0, 1.0, 1.0, 0.0, 0.0, 0.0]), priority=0),
             wbqp.BaseRegularizationTask(robot, cols, weight=base_weight, priority=1),
             wbqp.PostureTask(robot, cols, target="center", weight=0.1, gain=0.5, priority=1)]
    bounds = [wbqp.JointVelocityLimit(robot, cols), wbqp.JointPositionLimit(robot, cols, gain=0.5)]
    return wbqp.QPResolver(robot, tasks, bounds, [wbqp.BaseVelocityLimit(robot, cols)])


def test_a_larger_base_weight_set_in_python_moves_the_base_less():
    exp = wbqp.load_experiment(EXP / "youbot_whole_body_noslip.yaml").with_run(max_time=8.0)
    travel = {}
    for weight in (0.1, 3.0):
        run = wbqp.run_experiment(exp, _qp(exp.robot, weight), goal=4, seed=0)
        q = run.arrays["q_true"]
        travel[weight] = float(np.sum(np.linalg.norm(np.diff(q[:, :2], axis=0), axis=1)))
        assert run.meta["controller"] == "qp" and run.meta["controller_file"] is None
    assert travel[3.0] < 0.8 * travel[0.1], travel


def test_configure_changes_one_task_of_a_config_copy():
    robot = wbqp.load_robot("youbot")
    config = wbqp.controller_config("qp", robot)
    changed = wbqp.configure(config, "base_regularization", weight=2.0, priority=0)
    before, after = (next(t for t in c["tasks"] if t["type"] == "base_regularization") for c in (config, changed))
    assert after == {**before, "weight": 2.0, "priority": 0} and before["weight"] != 2.0
    assert [t["weight"] for t in config["tasks"]] != [t["weight"] for t in changed["tasks"]]
    assert isinstance(wbqp.build_controller(changed, robot), wbqp.QPResolver)


def test_an_experiment_is_parsed_once_into_frozen_objects():
    exp = wbqp.load_experiment(EXP / "youbot_arm_only.yaml")
    with pytest.raises(dataclasses.FrozenInstanceError):
        exp.run.max_time = 1.0  # type: ignore[misc]
    k_ff = exp.executor.kwargs()["k_ff"]
    exp.executor.data["k_ff"] = -1.0  # the section as written: kept for the run file's meta, never read again
    pl = wbqp.plan(exp, 0, 0)
    follower = exp.executor_for("baseline").build(pl, exp.robot, exp.base)
    assert isinstance(follower, wbqp.PathFollower) and follower.k_ff == k_ff > 0
    assert isinstance(exp.executor_for("qp").build(pl, exp.robot, exp.base), wbqp.PathProgress)  # by_controller
    assert exp.with_run(max_time=1.0).run.max_time == 1.0 and exp.run.max_time > 1.0
