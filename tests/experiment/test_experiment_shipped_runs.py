"""The experiments of issue 5 in simulation: youBot arm-only and whole body (with and without slip), HSR table."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
import yaml

from wbqp.dmp.metrics import path_errors
from wbqp.experiment.run import run_experiment
from wbqp.experiment.spec import load_experiment
from wbqp.world.scene import Scene

EXP = Path(__file__).resolve().parents[2] / "experiments"
DATA = Path(__file__).resolve().parents[2] / "wbqp" / "control" / "data"


def _final_errors(arrays):
    ee_true, ee_bel = arrays["ee_true"][-1, :3], arrays["ee_believed"][-1, :3]
    return np.linalg.norm(ee_true - arrays["goal"]), np.linalg.norm(ee_bel - arrays["goal"])


def test_youbot_arm_only_parabola1_five_goals():
    exp = load_experiment(EXP / "youbot_arm_only.yaml")
    for goal in range(5):
        res, a, meta = run_experiment(exp, "baseline", goal=goal)
        true_err, _ = _final_errors(a)
        assert res.outcome == "reached" and true_err <= 0.005, (goal, res.outcome, true_err)
        np.testing.assert_array_equal(a["q_true"][:, :3], 0.0)  # the base never moved
        assert path_errors(a["ee_true"][:, :3], a["path_planned"]).hausdorff < 0.01
        assert meta["base_locked"] and meta["goal_index"] == goal


def test_youbot_whole_body_without_slip_moves_the_base_and_reaches_every_goal():
    exp = load_experiment(EXP / "youbot_whole_body_noslip.yaml")
    travel = []
    for goal in range(5):
        res, a, _ = run_experiment(exp, "baseline_youbot_production", goal=goal)
        true_err, bel_err = _final_errors(a)
        assert res.outcome == "reached" and true_err <= 0.005, (goal, res.outcome, true_err)
        assert true_err == pytest.approx(bel_err, abs=1e-12)
        travel.append(np.linalg.norm(a["q_true"][-1, :2] - a["q_true"][0, :2]))
    assert min(travel[2:]) > 0.05 and travel[4] > 0.15  # the far goals need the base


def test_youbot_whole_body_thesis_thresholds_stall_at_the_joint_limit():
    """With s_l, s_h = 0.01, 0.085 the arm reaches arm_joint_2's limit before s_min < s_h: the base never takes over
    (documented in docs/control.md)."""
    exp = load_experiment(EXP / "youbot_whole_body_noslip.yaml").with_run(max_time=25.0)
    res, a, _ = run_experiment(exp, "baseline", goal=4)
    assert res.outcome == "timeout"
    assert a["q_true"][-1, 4] == pytest.approx(exp.robot.q_upper[4], abs=1e-3)
    assert _final_errors(a)[0] > 0.05


def test_youbot_whole_body_with_slip_believed_error_small_true_error_grows():
    exp = load_experiment(EXP / "youbot_whole_body.yaml")
    true_e, bel_e = [], []
    for goal in (1, 4):
        res, a, _ = run_experiment(exp, "baseline_youbot_production", goal=goal, seed=1)
        assert res.outcome == "reached"
        t, b = _final_errors(a)
        true_e.append(t)
        bel_e.append(b)
        assert np.linalg.norm(a["q_true"][-1, :2] - a["q_odom"][-1, :2]) > 1e-3  # odometry drifted
    assert max(bel_e) <= 0.005
    assert min(t - b for t, b in zip(true_e, bel_e, strict=True)) > 0.0


def test_hsr_table_obstacle_split_aborts():
    exp = load_experiment(EXP / "hsr_table_abort.yaml")
    res, a, _ = run_experiment(exp, "baseline")
    assert res.outcome == "stopped: m_cap + b_cap < 0.05: motion impossible"
    assert a["status"][-1] == 2 and a["m_cap"][-1] + a["b_cap"][-1] < 0.05
    assert np.nanmin(a["clearance_base"]) > 0.0  # stopped before touching the legs
    assert a["d_obs"][0] > 0.4 and a["d_obs"][-1] < 0.06


def test_hsr_table_obstacle_split_slows_the_base(tmp_path):
    """The HSR's position s_min never exceeds 0.141 on this model, so with the thesis's s_l = 0.15 m_cap is 0 and the
    base keeps full share until it stops; with s_l, s_h = 0.03, 0.10 the arm shares and the base slows down."""
    cfg = yaml.safe_load((DATA / "baseline_hsr.yaml").read_text())
    cfg["split"].update(s_low=0.03, s_high=0.10)
    path = tmp_path / "hsr_rescaled.yaml"
    path.write_text(yaml.safe_dump(cfg))
    exp = load_experiment(EXP / "hsr_table_abort.yaml")
    res, a, _ = run_experiment(exp, str(path))
    assert res.outcome.startswith("stopped: m_cap + b_cap")
    vb = np.linalg.norm(a["qd_cmd"][:, :2], axis=1)
    free = a["b_cap"] == 1.0
    near = (a["b_cap"] < 0.5) & (a["status"] == 0)
    assert np.all(np.diff(vb[near]) < 0.0)  # the base keeps slowing as the legs come closer
    assert vb[near][-1] < 0.5 * vb[free].max()
    # the same without the table, in a 6 m room (an empty world, where no beam returns, is a scan fault): no abort
    exp = exp.replace(scene=Scene.from_dict({"obstacles": [
        {"type": "box", "center": [3.0, 0.0, 0.5], "size": [0.1, 6.0, 1.0]},
        {"type": "box", "center": [-3.0, 0.0, 0.5], "size": [0.1, 6.0, 1.0]},
        {"type": "box", "center": [0.0, 3.0, 0.5], "size": [6.0, 0.1, 1.0]},
        {"type": "box", "center": [0.0, -3.0, 0.5], "size": [6.0, 0.1, 1.0]}]})).with_run(max_time=3.0)
    res, a, _ = run_experiment(exp, str(path))
    assert res.outcome == "timeout" and np.all(a["status"] == 0)


def test_hsr_thesis_split_touches_an_obstacle_dead_ahead():
    """d is measured from the scanner (SPEC 4.2), 0.0625 m behind the HSR footprint's front: with a box dead ahead the
    base stops at d = 0.055 m already inside it (documented in docs/control.md)."""
    exp = load_experiment(EXP / "hsr_table_abort.yaml").replace(
        scene=Scene.from_dict({"obstacles": [{"type": "box", "center": [0.75, 0.0, 0.2], "size": [0.1, 0.3, 0.4]}]}))
    res, a, _ = run_experiment(exp, "baseline")
    assert res.outcome.startswith("stopped: m_cap + b_cap")
    assert a["d_obs"][-1] == pytest.approx(0.055, abs=0.002)
    assert np.nanmin(a["clearance_base"]) < 0.0
