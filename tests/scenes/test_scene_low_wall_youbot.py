"""The youBot behind the low wall (issue 19, "Done when"; ``scene_experiments``): a 0.25 m wall with the goal behind
and above it. A planar laser cannot know how tall what it sees is, so the shipped youBot QP (``qp_youbot.yaml``,
``arm_obstacles.source: scan``) stands every scan point for a 1 m prism and its arm cannot reach over the wall
(0/3, stalled). With the map known, ``qp_youbot_map.yaml`` (``source: both``) drops the scan points that a map
primitive explains (the map gives their true height) and keeps the prism for the others.

Both controllers, 3 trials: the QP has 0 true collisions (any link, any height), 0 limit violations, 0 STOPPED runs,
a success rate at least the baseline's, and a command that neither chatters nor exceeds its acceleration bounds."""

from __future__ import annotations

from pathlib import Path

import yaml
from scene_experiments import command_problems, scene_experiment

from wbqp.control.registry import controller_path
from wbqp.experiment.compare import CompareOptions, compare


def test_scene_low_wall_youbot(tmp_path: Path) -> None:
    exp = scene_experiment("low_wall", "youbot")
    exp["controllers"] = ["baseline", str(controller_path("qp_youbot_map", "youbot"))]
    path = tmp_path / "low_wall_youbot.yaml"
    path.write_text(yaml.safe_dump(exp, sort_keys=False))
    result = compare(path, tmp_path / "out", CompareOptions(trials=3, workers=1, figures=False, progress=False))
    rows = {r["controller"]: r for r in result.summary}
    assert sorted(rows) == ["baseline", "qp_youbot_map"], sorted(rows)
    qp, baseline = rows["qp_youbot_map"], rows["baseline"]
    stopped = [f"trial {r.trial}: {r.reason}" for r in result.records
               if r.controller == "qp_youbot_map" and str(r.reason).startswith("stopped")]
    table = {c: (r["success_rate"], r["collisions"], r["worst_clearance_m"]) for c, r in rows.items()}
    print(table)
    assert int(qp["failures"]) == 0, table
    assert int(qp["collisions"]) == 0, table
    assert int(qp["limit_violations"]) == 0, table
    assert not stopped, stopped
    assert float(qp["success_rate"]) >= float(baseline["success_rate"]), table
    assert not command_problems(tmp_path / "out", "qp_youbot_map"), command_problems(tmp_path / "out", "qp_youbot_map")
