"""One controller-name rule: ``wbqp run``, ``wbqp compare``, the Python API and ``wbqp ros controller --experiment``
pick the same YAML for the same name (:func:`wbqp.control.registry.controller_path`)."""

from __future__ import annotations

from pathlib import Path

import pytest

import wbqp
from wbqp.api import controller_file
from wbqp.cli import build_parser
from wbqp.config import load_yaml
from wbqp.experiment.compare import controller_files
from wbqp.experiment.run import ControllerSource
from wbqp.experiment.spec import load_experiment

ROOT = Path(wbqp.__file__).resolve().parent
EXPERIMENTS = Path(__file__).resolve().parents[2] / "experiments"
DATA = ROOT / "control" / "data"
ARM_QP = (EXPERIMENTS / "controllers" / "youbot_arm" / "qp.yaml").resolve()

#: experiment -> (controller name, the YAML every entry point must pick)
CASES = {
    "youbot_arm_only.yaml": [("qp", ARM_QP), ("baseline", DATA / "baseline_youbot.yaml"),
                             ("baseline_youbot_production", DATA / "baseline_youbot_production.yaml"),
                             ("controllers/youbot_arm/qp.yaml", ARM_QP)],
    "youbot_whole_body.yaml": [("qp", DATA / "qp_youbot.yaml"), ("baseline", DATA / "baseline_youbot.yaml"),
                               ("baseline_youbot_production", DATA / "baseline_youbot_production.yaml"),
                               ("controllers/youbot_arm/qp.yaml", ARM_QP)],
}
PAIRS = [(e, n, f) for e, cases in CASES.items() for n, f in cases]


def _run(exp, name: str) -> Path:
    """The file ``wbqp run`` uses (run_experiment reads a name with ControllerSource.read)."""
    return ControllerSource.read(exp, name).path


def _compare(exp, name: str) -> Path:
    """The file ``wbqp compare --controllers NAME`` (and ``wbqp sweep``) hands to its runs."""
    (file,) = controller_files(exp, [name]).values()
    return Path(file)


def _ros(exp_path: Path, name: str, tmp_path: Path) -> Path:
    """The file ``wbqp ros controller --experiment ... --controller NAME`` loads (build_core, ROS-free)."""
    from wbqp.ros.cli import build_core

    args = build_parser().parse_args(["ros", "controller", "--experiment", str(exp_path), "--controller", name,
                                      "--record", str(tmp_path / "ros.npz")])
    core, _ = build_core(args)
    return Path(core.controller_file)


@pytest.mark.parametrize(("experiment", "name", "expected"), PAIRS, ids=[f"{e[:-5]}-{n}" for e, n, _ in PAIRS])
def test_run_compare_api_and_ros_pick_the_same_file(experiment, name, expected, tmp_path, monkeypatch):
    exp_path = EXPERIMENTS / experiment
    monkeypatch.chdir(tmp_path)  # a relative YAML path is found beside the experiment, not in the current folder
    exp = load_experiment(exp_path)
    picked = {"run": _run(exp, name), "compare": _compare(exp, name),
              "api": controller_file(name, exp.robot, exp), "ros": _ros(exp_path, name, tmp_path)}
    assert picked == dict.fromkeys(picked, expected.resolve())
    assert wbqp.controller_config(name, exp.robot, exp) == load_yaml(expected).data


def test_without_an_experiment_a_type_name_is_the_robots_default():
    from wbqp.control.registry import controller_path

    assert controller_path("qp", "youbot") == (DATA / "qp_youbot.yaml").resolve()
    assert controller_path("qp", "youbot", ["baseline", str(ARM_QP)]) == ARM_QP
    assert controller_path("qp", "youbot", ["baseline", "qp", str(ARM_QP)]) == (DATA / "qp_youbot.yaml").resolve()
