"""The QP runs' executor (issue 19 item 5): progress along the path by the closest point cannot hold still behind a
waypoint, where the thesis's path follower does after an overshoot; selectable per controller type in the YAML."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
import yaml

from wbqp.control.executors import PathFollower, PathProgress
from wbqp.errors import WbqpError
from wbqp.experiment.plan import plan
from wbqp.experiment.run import run_experiment
from wbqp.experiment.spec import load_experiment

EXP = Path(__file__).resolve().parents[2] / "experiments"


def _drive(executor, p0: np.ndarray, ticks: int = 2000, dt: float = 0.01) -> tuple[np.ndarray, bool, float]:
    """A tool that moves exactly as commanded (p += v dt): (final position, done, distance travelled [m])."""
    p, travelled = p0.copy(), 0.0
    executor.reset(p0, np.eye(3))
    for k in range(ticks):
        cmd = executor.command(k * dt, p, np.eye(3))
        if cmd.done:
            return p, True, travelled
        p += cmd.twist[:3] * dt
        travelled += float(np.linalg.norm(cmd.twist[:3])) * dt
    return p, False, travelled


def test_overshoot_holds_the_thesis_follower_still_but_not_path_progress():
    path = np.column_stack([np.linspace(0.0, 0.3, 301), np.zeros(301), np.zeros(301)])  # 1 mm steps along x
    # 6 mm beyond waypoint 101 (k_ff/k_fb = 6 steps): feed-forward and feedback cancel, outside the 5 mm tolerance
    p0 = path[101] + np.array([0.006, 0.0, 0.0])
    follower = PathFollower(path, k_ff=60, k_fb=10, speed_cap=0.05, waypoint_tolerance=0.005)
    follower.i = 100
    cmd = follower.command(0.0, p0, np.eye(3))
    assert np.linalg.norm(cmd.twist[:3]) < 1e-12 and cmd.waypoint == 100
    progress = PathProgress(path, k_fb=10, speed_cap=0.05, lookahead=0.01, window=0.1)
    p, done, _ = _drive(progress, p0)
    assert done and np.linalg.norm(p - path[-1]) < 0.001
    assert progress.s == pytest.approx(progress.total, abs=0.011)


def test_path_progress_follows_a_path_that_comes_back_near_itself():
    """A hairpin (out 0.2 m along x, back 2 cm beside): the window keeps the projection on the near part, so the
    tool goes round the bend instead of cutting across to the return leg."""
    out = np.column_stack([np.linspace(0.0, 0.2, 201), np.zeros(201), np.zeros(201)])
    back = np.column_stack([np.linspace(0.2, 0.0, 201), np.full(201, 0.02), np.zeros(201)])
    path = np.vstack([out, back])
    ex = PathProgress(path, k_fb=10, speed_cap=0.05, lookahead=0.005, window=0.05)
    p, done, travelled = _drive(ex, path[0].copy(), ticks=4000)
    assert done and np.linalg.norm(p - path[-1]) < 0.001
    assert travelled > 0.38  # about the path's 0.42 m, not the 0.02 m shortcut


def test_by_controller_selects_the_executor_per_controller_type(tmp_path):
    data = yaml.safe_load((EXP / "youbot_whole_body_noslip.yaml").read_text())
    data["scene"] = str(EXP / "scenes" / "youbot_whole_body.yaml")
    data["executor"]["by_controller"] = {"qp": {"type": "path_progress", "k_fb": 10, "speed_cap": 0.05}}
    good = tmp_path / "good.yaml"
    good.write_text(yaml.safe_dump(data))
    exp = load_experiment(good)
    pl = plan(exp, 0, 0)
    assert isinstance(exp.executor_for("baseline").build(pl, exp.robot, exp.base), PathFollower)
    assert isinstance(exp.executor_for("qp").build(pl, exp.robot, exp.base), PathProgress)
    res, a, _ = run_experiment(exp, "qp", goal=0)
    assert res.outcome == "reached" and np.linalg.norm(a["ee_true"][-1, :3] - a["goal"]) <= 0.005
    data["executor"]["by_controller"]["qp"]["lookahaed"] = 0.01
    bad = tmp_path / "bad.yaml"
    bad.write_text(yaml.safe_dump(data))
    with pytest.raises(WbqpError, match="lookahaed"):  # every executor section is checked at load
        load_experiment(bad)
    data["executor"]["by_controller"] = {"mpc": {"type": "path_progress"}}
    bad.write_text(yaml.safe_dump(data))
    with pytest.raises(WbqpError, match="mpc"):
        load_experiment(bad)
