"""wbqp.testing quotes the error of a failed trial (issue 19 item 6), not only "1 of 1 trials failed"."""

from __future__ import annotations

from wbqp.experiment.analysis.summary import RunRecord
from wbqp.testing import Thresholds, check_tracking


def test_check_tracking_quotes_the_failed_trials_error() -> None:
    nan = float("nan")
    row = {"controller": "qp", "primitive": "parabola", "goal": 2, "success_rate": 0.0, "path_err_mean_mm": nan,
           "path_err_max_mm": nan, "goal_err_mm": nan, "worst_clearance_m": nan, "collisions": 0,
           "limit_violations": 0, "trials": 1, "failures": 1}
    failed = RunRecord("e", "tiago", "qp", "parabola", 2, 0, 0, failed=True,
                       reason="InputError: tool_position: a position the arm reaches from arm_seed")
    other = RunRecord("e", "tiago", "qp", "parabola", 3, 0, 0, failed=True, reason="ValueError: elsewhere")
    problems = check_tracking([row], Thresholds(path_err_mm=5.0), [other, failed])
    line = next(p for p in problems if "path_err_mean_mm is not available" in p)
    assert line.endswith("1 of 1 trials failed with an error; trial 0: InputError: tool_position: a position the arm "
                         "reaches from arm_seed)")
    assert not any("elsewhere" in p for p in problems)
    bare = check_tracking([row], Thresholds(path_err_mm=5.0))
    assert any(p.endswith("path_err_mean_mm is not available (NaN; 1 of 1 trials failed with an error)") for p in bare)
