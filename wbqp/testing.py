"""Task tracking under pytest: assert that a controller tracks an experiment's references on a robot.

For a user's own robot, controller and experiment YAML, in their own pytest suite::

    from wbqp.testing import Thresholds, assert_tracking

    def test_my_controller_tracks_the_parabola(tmp_path):
        assert_tracking("experiments/my_robot_reach.yaml", tmp_path, controllers=["my_qp.yaml"], trials=1,
                        goals=[1, 2], thresholds=Thresholds(path_err_mm=5.0, goal_err_mm=10.0))

``assert_tracking`` runs ``wbqp compare`` (same references and seeds as the CLI, resumable in ``out``) and checks
every (controller, primitive, goal) row of its summary against the thresholds; on failure the AssertionError names
each failing metric, the controller, the primitive and goal, the value, the limit and the margin::

    tracking failed on 1 of 2 rows (experiment my_robot_reach, thresholds: ...):
      qp, parabola goal 2: path_err_mean_mm = 7.31 > 5 (exceeds by 2.31)
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, fields
from pathlib import Path
from typing import Any


@dataclass(frozen=True)
class Thresholds:
    """Limits on the summary row of every (controller, primitive, goal); None = not checked.

    Attributes:
        success_rate: minimum share of successful trials (goal within the experiment's tolerance, no collision,
            not stopped).
        path_err_mm: maximum mean path error E(executed, planned) [mm] (thesis eq. 3.14), mean over trials.
        path_err_max_mm: maximum Hausdorff distance executed-planned [mm], mean over trials.
        goal_err_mm: maximum final goal error (true position) [mm], mean over trials.
        min_clearance_m: minimum true clearance [m] over all trials (rows without a scene are not checked).
        collisions: maximum number of trials with a true collision.
        limit_violations: maximum number of trials with a joint- or velocity-limit violation.
    """

    success_rate: float | None = 1.0
    path_err_mm: float | None = None
    path_err_max_mm: float | None = None
    goal_err_mm: float | None = None
    min_clearance_m: float | None = 0.0
    collisions: int | None = 0
    limit_violations: int | None = 0


#: threshold field -> (summary column, True when the value must stay at or below the threshold)
CHECKS: dict[str, tuple[str, bool]] = {
    "success_rate": ("success_rate", False),
    "path_err_mm": ("path_err_mean_mm", True),
    "path_err_max_mm": ("path_err_max_mm", True),
    "goal_err_mm": ("goal_err_mm", True),
    "min_clearance_m": ("worst_clearance_m", False),
    "collisions": ("collisions", True),
    "limit_violations": ("limit_violations", True),
}

#: columns that may be NaN because they were not measured (no scene: no clearance); they are skipped, not failed
MAY_BE_UNMEASURED = ("worst_clearance_m",)


def check_tracking(rows: Sequence[Mapping[str, Any]], thresholds: Thresholds, records: Sequence[Any] = ()
                   ) -> list[str]:
    """One readable line per violated (row, metric); empty when every row meets every threshold.

    A metric that is NaN where it should have been measured (e.g. a path error of a run that failed with an
    error) is a violation; with the comparison's per-run ``records`` (``wbqp.experiment.analysis.summary.RunRecord``) the line
    quotes the first failed trial's error.
    """
    errors: dict[tuple, str] = {}
    for rec in records:
        if rec.failed:
            errors.setdefault((rec.controller, rec.primitive, int(rec.goal)), f"trial {rec.trial}: {rec.reason}")
    problems = []
    for row in rows:
        where = f"{row['controller']}, {row['primitive']} goal {row['goal']}"
        error = errors.get((row["controller"], row["primitive"], int(row["goal"])))
        for f in fields(thresholds):
            limit = getattr(thresholds, f.name)
            if limit is None:
                continue
            column, upper = CHECKS[f.name]
            value = float(row[column])
            if math.isnan(value):
                if column not in MAY_BE_UNMEASURED:
                    problems.append(f"{where}: {column} is not available (NaN; {row.get('failures', 0)} of "
                                    f"{row.get('trials', '?')} trials failed with an error"
                                    + (f"; {error})" if error else ")"))
                continue
            if upper and value > limit:
                problems.append(f"{where}: {column} = {value:.4g} > {limit:g} (exceeds by {value - limit:.4g})")
            elif not upper and value < limit:
                problems.append(f"{where}: {column} = {value:.4g} < {limit:g} (short by {limit - value:.4g})")
    return problems


def assert_tracking(experiment: str | Path, out: str | Path, *, controllers: Sequence[str] | None = None,
                    primitives: Sequence[str] | None = None, goals: Sequence[int] | None = None,
                    trials: int | None = 1, seed: int | None = None, no_slip: bool = False, workers: int = 1,
                    thresholds: Thresholds | None = None) -> list[dict[str, object]]:
    """Run the comparison into ``out`` (figures off, no progress bar) and assert :func:`check_tracking`.

    Returns the summary rows (for further checks). Raises AssertionError with every violation listed.
    """
    from wbqp.experiment.compare import CompareOptions, compare

    th = thresholds if thresholds is not None else Thresholds()
    opts = CompareOptions(trials=trials, seed=seed, controllers=tuple(controllers) if controllers else None,
                          primitives=tuple(primitives) if primitives else None,
                          goals=tuple(goals) if goals else None, workers=workers, no_slip=no_slip,
                          figures=False, progress=False)
    result = compare(experiment, out, opts)
    problems = check_tracking(result.summary, th, result.records)
    if problems:
        experiment_name = result.summary[0]["experiment"] if result.summary else Path(experiment).stem
        raise AssertionError(
            f"tracking failed on {len({p.split(':')[0] for p in problems})} of {len(result.summary)} rows "
            f"(experiment {experiment_name}, thresholds: {th}):\n  " + "\n  ".join(problems))
    return result.summary
