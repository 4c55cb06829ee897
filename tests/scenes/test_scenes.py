"""Scenes nobody tuned for (issues 19 and 27, "Done when"): a doorway, a corridor, a corner, clutter, a low wall with
the goal behind it, an isolated table and no scene at all, all in open space (most beams of the lasers return
nothing within range), for youBot, HSR and TIAGo, both controllers, 3 trials each (``scene_experiments``).

On every (scene, robot) the QP has 0 true collisions (any link at any height and the footprint,
``wbqp.sim.distances``), 0 joint limit violations, 0 STOPPED runs, a success rate at least the baseline's, no
joint reversing more than twice a second and every commanded acceleration within its configured bound."""

from __future__ import annotations

from pathlib import Path

import pytest
from scene_experiments import ROBOTS, SCENES, command_problems, write_scene_experiment

from wbqp.experiment.compare import CompareOptions, compare

#: every (scene, robot). The low wall's experiment has a map (scene_experiments.MAPPED, issue 23): without one the
#: youBot's shipped QP takes every scan point for a 1 m prism and cannot reach over the 0.25 m wall (0/3, stalled);
#: with the scene as its map the points the wall explains take its true height
CASES = [(s, r) for s in SCENES for r in ROBOTS]


@pytest.mark.parametrize(("scene", "robot"), CASES)
def test_scene(scene: str, robot: str, tmp_path: Path) -> None:
    path = write_scene_experiment(scene, robot, tmp_path)
    result = compare(path, tmp_path / "out", CompareOptions(trials=3, workers=1, figures=False, progress=False))
    rows = {r["controller"]: r for r in result.summary}
    qp, baseline = rows["qp"], rows["baseline"]
    stopped = [f"trial {r.trial}: {r.reason}" for r in result.records
               if r.controller == "qp" and str(r.reason).startswith("stopped")]
    table = {c: (r["success_rate"], r["collisions"], r["worst_clearance_m"]) for c, r in rows.items()}
    assert int(qp["failures"]) == 0, table
    assert int(qp["collisions"]) == 0, table
    assert int(qp["limit_violations"]) == 0, table
    assert not stopped, stopped
    assert float(qp["success_rate"]) >= float(baseline["success_rate"]), table
    assert not command_problems(tmp_path / "out", "qp"), command_problems(tmp_path / "out", "qp")
