"""``wbqp run`` end to end: the run file loads back with its documented keys; bad input is a one-line error."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest

from wbqp.cli import main
from wbqp.control.executors import ExecutorSpec
from wbqp.control.runfile import OPTIONAL_KEYS, REQUIRED_KEYS, load_run
from wbqp.experiment.plan import plan
from wbqp.experiment.run import run_experiment
from wbqp.experiment.spec import load_experiment

EXP = Path(__file__).resolve().parents[2] / "experiments"


def test_wbqp_run_writes_a_run_file_that_loads_back(tmp_path, capsys):
    out = tmp_path / "run.npz"
    rc = main(["run", str(EXP / "youbot_arm_only.yaml"), "--controller", "baseline", "-o", str(out), "--goal", "2",
               "--seed", "3", "--json"])
    assert rc == 0
    summary = json.loads(capsys.readouterr().out)
    assert summary["outcome"] == "reached" and summary["goal_error_true_mm"] <= 5.0
    run = load_run(out)
    documented = set(REQUIRED_KEYS) | set(OPTIONAL_KEYS)
    assert set(run) <= documented and set(REQUIRED_KEYS) <= set(run)
    assert run["meta"]["goal_index"] == 1 and run["meta"]["primitive_index"] == 0 and run["meta"]["seed"] == 3 and run["meta"]["robot"] == "youbot"
    assert run["ee_true"].shape == (run["t"].shape[0], 7)
    again = tmp_path / "again.npz"
    assert main(["run", str(EXP / "youbot_arm_only.yaml"), "-o", str(again), "--goal", "2", "--primitive", "parabola1",
                 "--seed", "3"]) == 0
    np.testing.assert_array_equal(load_run(again)["q_true"], run["q_true"])  # same seed, same run


@pytest.mark.parametrize("args,message", [
    (["--goal", "9"], "goals numbered from 1 to 5, got 9"),
    (["--goal", "0"], "goals numbered from 1 to 5, got 0"),
    (["--primitive", "nope"], "expected a name or a number from 1 (1 parabola1)"),
    (["--controller", "nope"], "controller 'nope'"),
])
def test_wbqp_run_bad_input(tmp_path, capsys, args, message):
    out = tmp_path / "run.npz"
    assert main(["run", str(EXP / "youbot_arm_only.yaml"), "-o", str(out), *args]) == 2
    err = capsys.readouterr().err
    assert err.startswith("wbqp: error:") and message in err
    assert not out.exists()


@pytest.mark.parametrize("executor", [{"type": "time_tracker", "K": 10.0, "speed_cap": 0.05},
                                      {"type": "online_dmp", "K": 10.0, "error_gain": 20.0}])
def test_time_indexed_and_online_dmp_executors_reach_the_goal(executor):
    exp = load_experiment(EXP / "youbot_arm_only.yaml").replace(executor=ExecutorSpec.from_dict(executor, EXP))
    res, a, _ = run_experiment(exp, "baseline", goal=0)
    assert res.outcome == "reached"
    assert np.linalg.norm(a["ee_true"][-1, :3] - a["goal"]) <= 0.005
    assert np.all(a["waypoint"] == -1)


def test_online_dmp_error_coupling_slows_the_phase():
    """The same primitive stepped online: with error coupling the reference waits for the robot (the speed cap makes
    it lag), so the primitive's clock runs slower than the wall clock and the tracking error stays smaller."""
    loaded = load_experiment(EXP / "youbot_arm_only.yaml").with_run(max_time=0.8)
    errs, clocks = [], []
    for gain in (0.0, 50.0):
        spec = ExecutorSpec.from_dict({"type": "online_dmp", "K": 5.0, "error_gain": gain, "speed_cap": 0.05})
        exp = loaded.replace(executor=spec)
        pl = plan(exp, 0, 0)
        ex = spec.build(pl, exp.robot, exp.base)
        _, a, _ = run_experiment(exp, "baseline", goal=0)
        errs.append(np.max(np.linalg.norm(a["ee_believed"][:, :3] - a["ee_ref"][:, :3], axis=1)))
        ex.reset(pl.path[0], np.eye(3))
        for k in range(50):
            ex.command(k * 0.01, pl.path[0], np.eye(3))  # the robot does not move: maximal lag
        clocks.append(ex.primitive_clock)
    assert clocks[0] == pytest.approx(0.5) and clocks[1] < 0.7 * clocks[0]
    assert errs[1] < 0.5 * errs[0]
