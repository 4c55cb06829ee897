"""TIAGo's default controllers (issue 19 item 6) and the shipped TIAGo experiment that uses them."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import yaml

from wbqp.control.executors import PathFollower, PathProgress
from wbqp.control.registry import controller_path, load_controller
from wbqp.experiment.plan import plan
from wbqp.experiment.run import run_experiment
from wbqp.experiment.spec import load_experiment

EXP = Path(__file__).resolve().parents[2] / "experiments"


def test_tiago_has_default_baseline_and_qp_configs():
    exp = load_experiment(EXP / "tiago_doorway.yaml")
    assert exp.robot.name == "tiago" and exp.controllers == ("baseline", "qp")
    for name in exp.controllers:
        path = controller_path(name, "tiago")
        assert path.name == f"{name}_tiago.yaml"
        resolver, node = load_controller(path, exp.robot)
        assert node.string("type") == name and resolver is not None
    pl = plan(exp, 0, 0)
    assert isinstance(exp.executor_for("baseline").build(pl, exp.robot, exp.base), PathFollower)
    assert isinstance(exp.executor_for("qp").build(pl, exp.robot, exp.base), PathProgress)


def test_tiago_experiment_runs_both_controllers(tmp_path):
    """The first second of each controller: no STOPPED tick, the tool moves towards the doorway, the ground-truth
    clearance is measured on every tick (meshes included)."""
    data = yaml.safe_load((EXP / "tiago_doorway.yaml").read_text())
    data["scene"] = str(EXP / "scenes" / "doorway.yaml")
    data["run"]["max_time"] = 1.0
    path = tmp_path / "short.yaml"
    path.write_text(yaml.safe_dump(data))
    exp = load_experiment(path)
    for name in ("baseline", "qp"):
        _, a, meta = run_experiment(exp, name, goal=0)
        assert meta["controller_file"].endswith(f"{name}_tiago.yaml")
        assert not np.any(a["status"] == 2)
        assert a["ee_true"][-1, 0] > a["ee_true"][0, 0] + 0.02
        assert np.all(np.isfinite(a["clearance_base"])) and np.all(np.isfinite(a["clearance_arm"]))
        assert np.nanmin(a["clearance_base"]) > 0.3
