"""wbqp compare end to end on small slices of the real experiments: outputs, byte-identical summary, resume,
failures recorded, workers, the CLI, and the public tracking helper's failure message."""

from __future__ import annotations

from pathlib import Path

import pytest

from wbqp.cli import main
from wbqp.experiment.analysis.summary import SUMMARY_COLUMNS
from wbqp.experiment.compare import CompareOptions, compare
from wbqp.testing import Thresholds, assert_tracking, check_tracking

ROOT = Path(__file__).resolve().parents[2]
WHOLE_BODY = ROOT / "experiments" / "youbot_whole_body.yaml"
SMALL = CompareOptions(trials=2, controllers=("baseline",), primitives=("parabola",), goals=(1,), figures=False,
                       progress=False)


def test_same_seed_same_summary_bytes_and_resume_redoes_nothing(tmp_path: Path) -> None:
    a = compare(WHOLE_BODY, tmp_path / "a", SMALL)
    b = compare(WHOLE_BODY, tmp_path / "b", CompareOptions(**{**SMALL.__dict__, "workers": 2}))
    assert (tmp_path / "a" / "summary.csv").read_bytes() == (tmp_path / "b" / "summary.csv").read_bytes()
    assert (tmp_path / "a" / "runs.csv").read_bytes() == (tmp_path / "b" / "runs.csv").read_bytes()
    header = (tmp_path / "a" / "summary.csv").read_text().splitlines()[0].split(",")
    assert tuple(header) == SUMMARY_COLUMNS
    assert a.stats.ran == 2 and b.stats.ran == 2
    again = compare(WHOLE_BODY, tmp_path / "a", SMALL)
    assert again.stats.skipped == 2 and again.stats.ran == 0
    assert (tmp_path / "a" / "summary.csv").read_bytes() == (tmp_path / "b" / "summary.csv").read_bytes()
    other = compare(WHOLE_BODY, tmp_path / "c", CompareOptions(**{**SMALL.__dict__, "seed": 1}))
    assert other.summary[0]["goal_err_mm"] != a.summary[0]["goal_err_mm"]  # slip noise follows the seed
    assert sorted(p.name for p in (tmp_path / "a" / "runs").iterdir()) == [
        "baseline__parabola__g1__t00.npz", "baseline__parabola__g1__t01.npz"]


def test_a_broken_controller_stops_the_comparison_before_the_first_run(tmp_path: Path) -> None:
    """Every controller is built before the sweep (issue 12): a broken one is a ConfigError naming its file and key,
    no run is made and nothing is written (failures during runs are recorded: test_experiment_runner)."""
    from wbqp.errors import ConfigError

    bad = tmp_path / "broken_controller.yaml"
    bad.write_text("type: baseline\nrobot: youbot\nwdls: {Wx: [1, 1, 1]}\n")  # wrong length
    with pytest.raises(ConfigError, match=r"broken_controller.yaml: key 'wdls.Wx'"):
        compare(WHOLE_BODY, tmp_path / "out", CompareOptions(**{**SMALL.__dict__, "trials": 1,
                                                              "controllers": ("baseline", str(bad))}))
    assert not (tmp_path / "out").exists()


def test_cli_prints_the_table_and_writes_every_output(tmp_path: Path, capsys: pytest.CaptureFixture) -> None:
    out = tmp_path / "cli"
    rc = main(["compare", str(WHOLE_BODY), "--out", str(out), "--trials", "1", "--controllers", "baseline,qp",
               "--primitives", "parabola", "--goals", "1", "--quiet"])
    assert rc == 0
    text = capsys.readouterr().out
    assert "baseline" in text and "parabola" in text and "tick med/p95 us" in text and "shape err mm" in text
    for name in ("summary.csv", "runs.csv", "timing.csv", "report.md", "sweep.json", "paths_parabola.png",
                 "timeseries_parabola.png", "errors.png"):
        assert (out / name).is_file(), name
    assert "tick_median_us" in (out / "timing.csv").read_text().splitlines()[0]
    assert main(["compare", str(WHOLE_BODY), "--out", str(out), "--goals", "9"]) == 2
    assert "goals are numbered" in capsys.readouterr().err


def test_check_tracking_names_metric_goal_and_margin() -> None:
    row = {"controller": "qp", "primitive": "parabola", "goal": 3, "success_rate": 0.5, "path_err_mean_mm": 7.5,
           "path_err_max_mm": 9.0, "goal_err_mm": 2.0, "worst_clearance_m": float("nan"), "collisions": 0,
           "limit_violations": 1, "trials": 2, "failures": 0}
    problems = check_tracking([row], Thresholds(path_err_mm=5.0))
    assert "qp, parabola goal 3: path_err_mean_mm = 7.5 > 5 (exceeds by 2.5)" in problems
    assert any("success_rate = 0.5 < 1 (short by 0.5)" in p for p in problems)
    assert any("limit_violations = 1 > 0" in p for p in problems)
    assert not any("worst_clearance" in p for p in problems)  # no scene: not measured, not a failure


def test_assert_tracking_raises_a_readable_error(tmp_path: Path) -> None:
    with pytest.raises(AssertionError, match=r"baseline, parabola goal 1: path_err_mean_mm = .* > 0\.001"):
        assert_tracking(WHOLE_BODY, tmp_path, controllers=["baseline"], primitives=["parabola"], goals=[1],
                        thresholds=Thresholds(path_err_mm=0.001))


@pytest.mark.parametrize("name", ["youbot", "hsr", "tiago"])
def test_the_recorded_arm_s_min_is_each_configuration_s_smallest_singular_value(name: str) -> None:
    import numpy as np

    from wbqp.experiment.compare import arm_s_min
    from wbqp.robots.loader import load_robot

    robot = load_robot(name)
    q = np.random.default_rng(3).uniform(-0.8, 0.8, (300, robot.nq))
    q[7] = robot.neutral()  # the home configuration among them
    got = arm_s_min(robot, q)
    one_by_one = np.array([robot.singular_values(qk)[-1] for qk in q])
    assert got.shape == (300,)
    assert np.allclose(got, one_by_one, rtol=1e-12, atol=1e-15)
    assert arm_s_min(robot, np.zeros((0, robot.nq))).shape == (0,)


def test_the_figures_do_not_depend_on_the_number_of_workers(tmp_path: Path) -> None:
    opt = {**SMALL.__dict__, "figures": True, "trials": 1, "controllers": ("baseline", "qp")}
    compare(WHOLE_BODY, tmp_path / "one", CompareOptions(**opt))
    compare(WHOLE_BODY, tmp_path / "two", CompareOptions(**{**opt, "workers": 2}))
    pngs = sorted(p.name for p in (tmp_path / "one").glob("*.png"))
    assert pngs == ["errors.png", "paths_parabola.png", "timeseries_parabola.png"]
    for name in pngs:
        assert (tmp_path / "one" / name).read_bytes() == (tmp_path / "two" / name).read_bytes(), name
