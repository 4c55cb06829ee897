"""An executor that finishes (issue 27): TIAGo reaching behind and over the 0.25 m low wall, the QP, in an experiment
that names no executor type. It gets ``path_progress`` (``wbqp.control.executors.DEFAULT_EXECUTOR``), which follows
the path by its closest point and cannot wait behind a waypoint it cannot reach exactly, as the thesis's path
follower can after an overshoot (its feed-forward cancelling its feedback there:
``tests/control/test_control_executor_progress.py``). The issue's stall of the follower 3-6 mm from this goal was
not reproduced here (this scene, the follower's defaults and 12 goals behind the wall, main and this tree: every
run reached); the default that finishes is what this test shows.
"""

from __future__ import annotations

import yaml
from scene_experiments import scene_experiment

from wbqp.control.executors import DEFAULT_EXECUTOR
from wbqp.experiment.compare import CompareOptions, compare
from wbqp.experiment.spec import load_experiment


def test_a_new_experiment_s_default_executor_finishes(tmp_path):
    data = scene_experiment("low_wall", "tiago")
    data["controllers"] = ["qp"]
    del data["executor"]  # a new experiment: no executor named
    path = tmp_path / "low_wall_tiago.yaml"
    path.write_text(yaml.safe_dump(data, sort_keys=False))
    exp = load_experiment(path)
    assert exp.executor_for("qp").kind == DEFAULT_EXECUTOR == "path_progress"
    # one trial: the scene test runs the same QP and executor for three (tests/scenes/test_scenes.py)
    result = compare(path, tmp_path / "out", CompareOptions(trials=1, workers=1, figures=False, progress=False))
    assert [r.reason for r in result.records] == [""]  # reached, not stalled
    assert result.summary[0]["success_rate"] == 1.0 and result.summary[0]["collisions"] == 0, result.summary
