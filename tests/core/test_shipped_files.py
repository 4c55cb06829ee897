"""Every shipped YAML loads under the strict readers (unknown keys are errors), and every shipped experiment runs
with every controller it lists (one short goal each)."""

from __future__ import annotations

from pathlib import Path

import pytest

import wbqp

ROOT = Path(wbqp.__file__).resolve().parent  # the installed package (its data YAMLs)
REPO = Path(__file__).resolve().parents[2]  # the checkout: experiments/ is not installed
EXPERIMENTS = REPO / "experiments"
SHIPPED = sorted([*EXPERIMENTS.rglob("*.yaml"), *ROOT.glob("*/data/*.yaml")])
assert any(p.is_relative_to(EXPERIMENTS) for p in SHIPPED), f"no experiment YAML found under {EXPERIMENTS}"


def _load(path: Path) -> object:
    """Load ``path`` with the reader of its kind (by folder and name)."""
    from wbqp.config import load_yaml

    if path.parent == EXPERIMENTS:
        if "study" in load_yaml(path):
            from wbqp.experiment.study import study_formulations

            return study_formulations(load_yaml(path))
        from wbqp.experiment.spec import load_experiment

        return load_experiment(path)  # every section checked at load, the comparison's too
    if path.parent.name == "scenes":
        from wbqp.world.scene import Scene

        return Scene.from_yaml(path)
    if "controllers" in path.parts or path.parent == ROOT / "control" / "data":
        from wbqp.control.registry import load_controller
        from wbqp.robots import load_robot

        robot_name = load_yaml(path).raw("robot", None) or path.stem.split("_")[1]
        robot = load_robot(robot_name)
        if load_yaml(path).raw("base", None) == "locked":
            from wbqp.experiment.spec import lock_base

            lock_base(robot)
        return load_controller(path, robot)
    if path.parent == ROOT / "robots" / "data":
        from wbqp.robots import load_robot

        return load_robot(path)
    if path.parent == ROOT / "record" / "data":
        from wbqp.record.models import load_board, load_camera, load_extrinsic

        kind = path.stem.split("_")[0]
        return {"camera": load_camera, "board": load_board, "extrinsic": load_extrinsic}[kind](path)
    raise AssertionError(f"no reader known for {path}: add it to this test")


@pytest.mark.parametrize("path", SHIPPED, ids=[str(p.relative_to(REPO) if p.is_relative_to(REPO) else Path("wbqp") / p.relative_to(ROOT)) for p in SHIPPED])
def test_every_shipped_yaml_loads(path):
    assert _load(path) is not None


def _experiments_and_controllers() -> list[tuple[Path, str]]:
    from wbqp.config import load_yaml

    out = []
    for path in sorted(EXPERIMENTS.glob("*.yaml")):
        node = load_yaml(path)
        if "study" not in node:
            out += [(path, c) for c in node.strings("controllers", ["baseline"])]
    return out


@pytest.mark.parametrize(("path", "controller"), _experiments_and_controllers(),
                         ids=[f"{p.stem}-{c}" for p, c in _experiments_and_controllers()])
def test_every_shipped_experiment_runs_with_every_listed_controller(path, controller):
    """One short goal: the first primitive whose demo is synthesised directly (a recorded one renders a video),
    its first goal, 1.5 s of the loop. The run must start and move the tool."""
    import numpy as np

    from wbqp.control.interface import Status
    from wbqp.experiment.run import run_experiment
    from wbqp.experiment.spec import load_experiment

    exp = load_experiment(path)
    index = next((i for i, p in enumerate(exp.primitives) if not p.demo.recorded), 0)
    exp = exp.with_run(max_time=1.5)
    result, arrays, _ = run_experiment(exp, controller, goal=0, primitive=index)
    assert result.ticks > 10
    assert int(arrays["status"][0]) != int(Status.STOPPED)
    moved = np.linalg.norm(arrays["ee_true"][-1, :3] - arrays["ee_true"][0, :3])
    assert moved > 1e-3, f"{path.name} with {controller}: the tool moved {moved * 1e3:.2f} mm in 1.5 s"


def test_the_shorthand_names_pick_the_config_that_fits_the_experiment():
    """``--controller qp`` on an arm-only experiment is the base-locked QP it lists; elsewhere the robot's default."""
    from wbqp.control.registry import controller_path
    from wbqp.experiment.spec import load_experiment

    def controller_file(exp, name):
        return controller_path(name, exp.robot.name, exp.controllers, exp.path.parent)

    arm_only = load_experiment(EXPERIMENTS / "youbot_arm_only.yaml")
    assert controller_file(arm_only, "qp") == (EXPERIMENTS / "controllers" / "youbot_arm" / "qp.yaml").resolve()
    assert controller_file(arm_only, "baseline") == (ROOT / "control" / "data" / "baseline_youbot.yaml").resolve()
    whole_body = load_experiment(EXPERIMENTS / "youbot_whole_body.yaml")
    assert controller_file(whole_body, "qp") == (ROOT / "control" / "data" / "qp_youbot.yaml").resolve()
