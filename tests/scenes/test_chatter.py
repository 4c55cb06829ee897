"""A blocked robot holds still (issue 27): the two kinds of run where the arm reversed between opposite velocity
limits dozens of times a second, with the shipped QP configs.

- A youBot whose base is held (a blind laser: every beam NaN from the second tick) while its tool is asked to go
  1.2 m ahead: the arm stretches to the edge of its workspace and must come to rest there. Without the QP's
  Levenberg-Marquardt term and acceleration bounds (the configuration before issue 27) the same run flips arm
  joints 3 and 4 between their limits dozens of times a second: the cause, shown. With the acceleration bounds
  alone the flipping only slows down: the arm swings on between its limits and never comes to rest.
- A TIAGo whose goal lies behind the wall beside a 0.9 m doorway (1.8 m ahead, 0.8 m to the left): the straight path
  grazes the jamb, the base wedges next to it and the arm presses against the wall; the run ends stalled, with the
  arm still.

Measured: reversals per second of every joint (``wbqp.experiment.analysis.metrics.velocity_reversals``) and the arm's largest
commanded speed over the last second of the run as a share of each joint's velocity limit (still, or creeping
smoothly, below :data:`STILL`: the wedged TIAGo's torso creeps at 7 % of its 0.07 m/s as the arm keeps pressing
against the wall's damper rows, its other joints under 1 %; the youBot's arm comes to rest; a chattering arm runs at
its limits).
"""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest
import yaml
from scene_experiments import MAX_REVERSALS_PER_S, scene_experiment

import wbqp
from wbqp.control.interface import Resolver
from wbqp.experiment.analysis.metrics import base_axes_command, velocity_reversals
from wbqp.experiment.run import run_experiment
from wbqp.experiment.spec import load_experiment

#: the arm is still: its largest commanded joint speed over the last second of the run, as a share of the joint's
#: velocity limit
STILL = 0.1


class BlindAfterFirstTick(Resolver):
    """A resolver wrapper: every beam NaN (invalid) from the second tick on; the base is then held."""

    name = "qp"

    def __init__(self, inner):
        self.inner, self.k = inner, 0

    def reset(self, q0):
        self.inner.reset(q0)
        self.k = 0

    def set_scene(self, scene, localised=False):
        self.inner.set_scene(scene, localised)

    def solve(self, inp):
        self.k += 1
        if self.k > 1:
            inp = dataclasses.replace(inp, scan_ranges=np.full_like(inp.scan_ranges, np.nan),
                                      obstacle_points=np.zeros((0, 2)))
        return self.inner.solve(inp)


def _figures(run, robot) -> tuple[np.ndarray, float]:
    a = run.arrays
    rev = velocity_reversals(base_axes_command(a["q_odom"], a["qd_cmd"]), robot.v_max, 0.01)
    last = np.abs(a["qd_cmd"][-100:, 3:]) / robot.v_max[3:]
    return rev, float(last.max())


def _experiment(tmp_path, scene: str, robot: str, goal: list[float]):
    exp = scene_experiment(scene, robot, trials=1)
    exp["primitives"][0]["demo"]["end"] = goal
    exp["primitives"][0]["goals"] = [goal]
    path = tmp_path / f"{scene}_{robot}.yaml"
    path.write_text(yaml.safe_dump(exp, sort_keys=False))
    return load_experiment(path)


@pytest.mark.parametrize("variant", ["shipped", "acceleration_bounds_alone", "before_issue_27"])
def test_youbot_with_its_base_held_brings_its_arm_to_rest(tmp_path, variant):
    exp = _experiment(tmp_path, "open", "youbot", [1.2, 0.0, 0.15])
    config = wbqp.controller_config("qp", exp.robot)
    if variant != "shipped":
        config["lm_damping"] = 0.0
    if variant == "before_issue_27":
        del config["constraints"]["acceleration"]
    run = run_experiment(exp, BlindAfterFirstTick(wbqp.build_controller(config, exp.robot)), controller_type="qp")
    rev, last = _figures(run, exp.robot)
    print(variant, "reversals/s", rev.round(2).tolist(), "last-second arm speed / limit", round(last, 4))
    assert np.abs(run.arrays["q_true"][:, :3] - run.arrays["q_true"][0, :3]).max() < 0.01  # the base was held
    if variant == "shipped":
        assert run.outcome.startswith("stalled"), run.outcome
        assert rev.max() <= MAX_REVERSALS_PER_S, rev
        assert last <= STILL, last
    elif variant == "acceleration_bounds_alone":  # slower, but the arm never settles
        assert last > 0.5, last
    else:  # the cause: without the Levenberg-Marquardt term the stretched arm chatters
        assert rev[3:].max() > 20.0, rev


def test_tiago_wedged_at_a_jamb_keeps_its_arm_still(tmp_path):
    exp = _experiment(tmp_path, "doorway", "tiago", [1.8, 0.8, 0.62])
    run = run_experiment(exp, "qp")
    rev, last = _figures(run, exp.robot)
    print("tiago reversals/s", rev.round(2).tolist(), "last-second arm speed / limit", round(last, 4))
    assert run.outcome.startswith("stalled"), run.outcome  # the goal behind the wall is out of reach
    assert float(np.nanmin(run.arrays["clearance_base"])) > 0.0 and float(np.nanmin(run.arrays["clearance_arm"])) > 0.0
    assert rev.max() <= MAX_REVERSALS_PER_S, rev
    assert last <= STILL, last
