"""Tracking on every experiment and controller, with stated thresholds, on reduced slices (1 trial, a few goals):
the claims of experiments/README.md, checked with the public helper wbqp.testing.

Thresholds (mm unless said): success rate 1 where a controller must succeed; mean path error E(executed, planned)
<= 5; goal error <= the experiment's success tolerance (5 mm arm-only, 10 mm whole body and
HSR); zero true collisions (clearance >= 0) and zero joint- or velocity-limit violations for the QP everywhere.
"""

from __future__ import annotations

from pathlib import Path

import pytest

from wbqp.experiment.compare import CompareOptions, compare
from wbqp.testing import Thresholds, assert_tracking, check_tracking

EXP = Path(__file__).resolve().parents[2] / "experiments"
YOUBOT = Thresholds(success_rate=1.0, path_err_mm=5.0, goal_err_mm=10.0, min_clearance_m=0.0, collisions=0,
                    limit_violations=0)


def test_whole_body_without_slip_the_qp_reaches_every_parabola_goal(tmp_path: Path) -> None:
    assert_tracking(EXP / "youbot_whole_body.yaml", tmp_path, controllers=["qp"], primitives=["parabola"],
                    no_slip=True, thresholds=YOUBOT)


def test_whole_body_baseline_succeeds_near_and_fails_far_where_the_qp_succeeds(tmp_path: Path) -> None:
    res = compare(EXP / "youbot_whole_body.yaml", tmp_path, CompareOptions(
        trials=1, controllers=("baseline", "qp"), primitives=("parabola",), goals=(1, 5), no_slip=True,
        figures=False, progress=False))
    rows = {(r["controller"], r["goal"]): r for r in res.summary}
    assert not check_tracking([rows[("baseline", 1)]], YOUBOT)
    assert rows[("baseline", 5)]["success_rate"] == 0.0  # the arm stalls at its limits, the base stops with it
    assert rows[("qp", 5)]["success_rate"] == 1.0
    stalled = [r for r in res.records if r.controller == "baseline" and r.goal == 5]
    assert stalled[0].reason.startswith("stalled")


def test_whole_body_square_wave_zero_separation_goal_with_slip(tmp_path: Path) -> None:
    rows = assert_tracking(EXP / "youbot_whole_body.yaml", tmp_path, controllers=["qp"],
                           primitives=["square_wave_1", "square_wave_1_robust"], goals=[4],
                           thresholds=Thresholds(success_rate=1.0, path_err_mm=5.0, goal_err_mm=10.0))
    shape = {r["primitive"]: r["shape_err_mean_mm"] for r in rows}
    assert shape["square_wave_1"] > 2.5 * shape["square_wave_1_robust"]  # classic: no take-off, wave flattened


@pytest.mark.parametrize("controller", ["baseline", "controllers/youbot_arm/qp.yaml"])
def test_arm_repetition_tracks_parabola_and_step(tmp_path: Path, controller: str) -> None:
    assert_tracking(EXP / "youbot_arm_repetition.yaml", tmp_path, controllers=[controller],
                    primitives=["parabola_3", "step"], goals=[1, 2],
                    thresholds=Thresholds(success_rate=1.0, path_err_mm=5.0, goal_err_mm=5.0))


def test_arm_repetition_recorded_demonstration_end_to_end(tmp_path: Path) -> None:
    """parabola_1 learns from a demo rendered as a synthetic ArUco video and recorded back (wbqp.record)."""
    assert_tracking(EXP / "youbot_arm_repetition.yaml", tmp_path, controllers=["baseline"], primitives=["parabola_1"],
                    goals=[1], thresholds=Thresholds(success_rate=1.0, path_err_mm=5.0, goal_err_mm=5.0))


def test_arm_repetition_robust_dmp_rescues_the_square_wave(tmp_path: Path) -> None:
    res = compare(EXP / "youbot_arm_repetition.yaml", tmp_path, CompareOptions(
        trials=1, controllers=("baseline",), primitives=("square_wave", "square_wave_robust"), goals=(2,),
        figures=False, progress=False))
    rows = {r["primitive"]: r for r in res.summary}
    assert rows["square_wave"]["success_rate"] == 0.0 and rows["square_wave"]["goal_err_mm"] > 100.0
    assert not check_tracking([rows["square_wave_robust"]], Thresholds(path_err_mm=5.0, goal_err_mm=5.0))


def test_hsr_pick_place_qp_places_where_the_baseline_stalls_at_the_table(tmp_path: Path) -> None:
    """Goal 1, trials 0-2: without the arm-obstacle rows the QP's upper arm went into the high table in trials 1
    and 2 (clearance -0.079 and -0.027 m); with them every trial places, clear of the table."""
    res = compare(EXP / "hsr_pick_place.yaml", tmp_path, CompareOptions(
        trials=3, controllers=("baseline", "qp"), goals=(1,), figures=False, progress=False))
    rows = {r["controller"]: r for r in res.summary}
    assert not check_tracking([rows["qp"]], Thresholds(success_rate=1.0, path_err_mm=5.0, goal_err_mm=10.0,
                                                        min_clearance_m=0.0, collisions=0, limit_violations=0))
    assert rows["baseline"]["success_rate"] == 0.0


def test_hsr_grasping_first_object_both_controllers(tmp_path: Path) -> None:
    assert_tracking(EXP / "hsr_grasping.yaml", tmp_path, controllers=["baseline", "qp"], goals=[1],
                    thresholds=Thresholds(success_rate=1.0, path_err_mm=5.0, goal_err_mm=10.0))


def test_hsr_grasping_shelf_the_qp_reaches_where_the_baseline_aborts(tmp_path: Path) -> None:
    res = compare(EXP / "hsr_grasping.yaml", tmp_path, CompareOptions(
        trials=1, controllers=("baseline", "qp"), goals=(3,), figures=False, progress=False))
    rows = {r["controller"]: r for r in res.summary}
    assert not check_tracking([rows["qp"]], Thresholds(success_rate=1.0, goal_err_mm=10.0, min_clearance_m=0.0,
                                                        collisions=0, limit_violations=0))
    assert rows["baseline"]["success_rate"] == 0.0
    assert next(r.reason for r in res.records if r.controller == "baseline").startswith("stopped")


def test_dmp_parameter_study_error_falls_with_n_bfs_and_grows_with_dt(tmp_path: Path) -> None:
    res = compare(EXP / "dmp_parameter_study.yaml", tmp_path)
    err = {(r["formulation"], r["parameter"], r["value"]): r["err_fwd"] for r in res.summary}
    for form in ("classic", "robust"):
        assert err[(form, "n_bfs", 10.0)] > 5 * err[(form, "n_bfs", 2000.0)]
        assert err[(form, "dt", 0.05)] > 3 * err[(form, "dt", 0.001)]
    assert (tmp_path / "summary.csv").is_file() and (tmp_path / "report.md").is_file()
