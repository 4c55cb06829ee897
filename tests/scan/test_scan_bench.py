"""``wbqp bench --matcher`` (wbqp.bench.localisation): runs, prints its figures, refuses what it does not take,
and records the same scans for the same seed. No timed assertions: the times are the benchmark's output."""

from __future__ import annotations

import json
import math
import sys

import numpy as np
import pytest
import yaml

from wbqp.bench.localisation import START, drive_scans, laser_robot
from wbqp.cli import main
from wbqp.robots.loader import robot_yaml_path

LINES = ("wbqp bench --matcher: hsr, 20 scans of 721 beams", "odometry prediction off by", "wbqp-matcher ",
         "wbqp-localiser ", "wbqp matcher median per scan:")


def test_matcher_bench_prints_its_figures_and_writes_json(tmp_path, capfd):
    out = tmp_path / "matcher.json"
    assert main(["bench", "--matcher", "--robot", "hsr", "--steps", "20", "--quiet", "--json", str(out)]) == 0
    captured = capfd.readouterr()
    assert captured.err == ""  # --quiet: no progress bar
    for line in (*LINES, "small_gicp-icp ", "small_gicp ICP / wbqp matcher time: "):
        assert line in captured.out
    data = json.loads(out.read_text())
    assert data["robot"] == "hsr" and data["scans"] == 20 and data["beams"] == 721 and data["small_gicp"]
    assert [r["method"] for r in data["results"]] == ["wbqp-matcher", "wbqp-localiser", "small_gicp-icp"]
    for r in data["results"]:
        assert 0 < r["median_us"] <= r["p90_us"] <= r["p99_us"]
        assert r["err_median_mm"] < 5.0 and r["yaw_err_median_deg"] < 0.2  # every method matched the scans
        assert ("searched_share" in r) == r["method"].startswith("wbqp")
        assert 0.0 <= r.get("searched_share", 0.0) <= 1.0


def test_matcher_bench_says_when_small_gicp_is_missing(monkeypatch, capfd):
    monkeypatch.setitem(sys.modules, "small_gicp", None)  # import small_gicp raises ImportError
    assert main(["bench", "--matcher", "--robot", "youbot", "--steps", "10", "--quiet"]) == 0
    printed = capfd.readouterr().out
    for line in LINES[1:]:
        assert line in printed
    assert "small_gicp: not installed (pip install small_gicp), its ICP skipped" in printed
    assert "small_gicp-icp " not in printed and "small_gicp ICP / wbqp" not in printed


def _robot_without_laser(tmp_path):
    path = robot_yaml_path("youbot")
    data = yaml.safe_load(path.read_text())
    del data["scanner"]
    data["urdf"] = str(path.parent / data["urdf"])
    out = tmp_path / "blind.yaml"
    out.write_text(yaml.safe_dump(data))
    return str(out)


@pytest.mark.parametrize("argv, message", [
    (["--config", "qp_hsr"], "wbqp: error: --matcher: does not take --config (the scans are its own drive's)"),
    (["--experiment", "experiments/hsr_pick_place.yaml"], "wbqp: error: --matcher: does not take --experiment"),
    (["--ticks", "20"], "wbqp: error: --matcher: does not take --ticks"),
    (["--breakdown"], "wbqp: error: --matcher: does not take --breakdown"),
    (["--robot", "nosuch"], "wbqp: error: nosuch: unknown robot"),
    (["--robot", "BLIND"], "wbqp: error: bench --matcher: robot 'youbot' has no base laser"),
])
def test_matcher_bench_bad_options_give_one_line_and_status_2(argv, message, tmp_path, capfd):
    argv = [_robot_without_laser(tmp_path) if a == "BLIND" else a for a in argv]
    assert main(["bench", "--matcher", "--steps", "10", "--quiet", *argv]) == 2
    captured = capfd.readouterr()
    assert captured.err.startswith(message) and captured.err.count("\n") == 1 and "Traceback" not in captured.err
    assert captured.out == ""


def test_matcher_bench_steps_below_ten_is_a_usage_error(capfd):
    with pytest.raises(SystemExit) as info:
        main(["bench", "--matcher", "--steps", "3"])
    assert info.value.code == 2
    err = capfd.readouterr().err
    assert "wbqp: error: bench: argument --steps: expected an integer >= 10, got 3" in err and err.count("\n") == 1


def _scans(robot_name: str, n: int, seed: int):
    robot, spec = laser_robot(robot_name)
    return list(drive_scans(robot, spec, n, seed))


def test_the_same_seed_gives_the_same_scans():
    a, b, other = _scans("youbot", 12, 3), _scans("youbot", 12, 3), _scans("youbot", 12, 4)
    for s, t in zip(a, b):
        assert s.stamp == t.stamp
        for field in ("truth", "odom", "ranges"):
            assert np.array_equal(getattr(s, field), getattr(t, field), equal_nan=True)
    assert not np.array_equal(a[-1].truth, other[-1].truth)  # another seed: another slip
    assert not np.array_equal(a[0].ranges, other[0].ranges, equal_nan=True)  # and other laser noise


def test_the_drive_runs_laps_at_the_scan_rate_with_slip():
    """40 scans a second; after one lap (81.4 s) odometry is back at the start on the commanded path (within a
    step of the integration: the legs' ends fall between steps), the truth off it by the slip; the next lap starts as the first."""
    lap = 18.4 + 14.8 + 19.6 + 14.8 + 1.2 + 4 * math.pi
    n = math.ceil(lap * 40.0)
    s = _scans("youbot", n + 40, 0)
    assert math.isclose(s[0].stamp, 0.025) and math.isclose(s[n - 1].stamp, n / 40.0)
    end = s[n - 1].odom
    assert math.hypot(end[0] - START[0], end[1] - START[1]) < 0.01 and abs(end[2] - 2 * math.pi) < 0.005
    slip = math.hypot(*(s[n - 1].truth[:2] - end[:2]))
    assert 1e-3 < slip < 0.1
    step = s[n + 39].odom - s[n - 1].odom  # one second into the second lap: 0.25 m along +x
    assert abs(step[0] - 0.25) < 0.01 and abs(step[1]) < 1e-3
    # the room in view: a return on at least 80 % of the beams (the youBot laser reaches 5.6 m: measured 82 %)
    assert all(np.isfinite(x.ranges).sum() >= 0.8 * x.ranges.shape[0] for x in s)


def test_matcher_bench_json_on_stdout_and_its_progress_bar(capfd):
    assert main(["bench", "--matcher", "--robot", "youbot", "--steps", "10", "--json"]) == 0
    captured = capfd.readouterr()
    data = json.loads(captured.out)  # the JSON alone, no table
    assert data["scans"] == 10 and data["robot"] == "youbot"
    assert "10/10 scans" in captured.err
