"""Localisation in the closed loop (issue 23): ``experiments/youbot_mapped_room.yaml`` (a youBot in a 6 x 5 m room
with walls, a pillar and two boxes, base slip 5 % + [5 mm/s, 5 mm/s, 0.01 rad/s], laser noise 1 cm, robust DMP,
goals 1.0, 1.5 and 2.5 m away) with the controller localising against the room's map.

- The QP's true goal error: median <= 3 mm and max <= 5 mm at each goal over 3 trials; the localisation error
  (estimate vs truth, every tick) median <= 2 mm and 0.1 deg, p99 <= 10 mm.
- A box the map does not have, in view: the localisation error median <= 5 mm, the goal still reached.
- Localisation off (``--no-localisation``) is the run of the same experiment without the section, array for array.
- A frozen scan (a driver republishing its last ranges with fresh stamps) is the localiser's FAULT: the tick's scan
  fault within 3 ticks of the base moving, and the base held.
- The section's keys are checked like every other (file, key, what was expected).
"""

from __future__ import annotations

import csv
import math
from pathlib import Path

import numpy as np
import pytest
import yaml

from wbqp.control.loop import run_loop, to_odom_axes
from wbqp.control.registry import build_resolver, controller_path
from wbqp.errors import ConfigError
from wbqp.experiment.compare import CompareOptions, compare
from wbqp.experiment.plan import plan
from wbqp.experiment.run import run_experiment
from wbqp.experiment.spec import load_experiment
from wbqp.sim.setup import seeded_simulation
from wbqp.world.mapfile import write_map
from wbqp.world.raster import rasterise
from wbqp.world.scene import Scene

ROOT = Path(__file__).resolve().parents[2]
MAPPED = ROOT / "experiments" / "youbot_mapped_room.yaml"
ROOM = ROOT / "experiments" / "scenes" / "mapped_room.yaml"


def _rows(path: Path) -> list[dict[str, str]]:
    with open(path, newline="") as fh:
        return list(csv.DictReader(fh))


@pytest.fixture(scope="module")
def mapped_out(tmp_path_factory) -> Path:
    out = tmp_path_factory.mktemp("mapped")
    compare(MAPPED, out, CompareOptions(trials=3, controllers=("qp",), workers=2, figures=False, progress=False))
    return out


@pytest.fixture(scope="module")
def mapped_runs(mapped_out) -> list[dict[str, str]]:
    return _rows(mapped_out / "runs.csv")


def test_compare_reports_the_localisation_error_beside_the_odometry_drift(mapped_out):
    header = (mapped_out / "summary.csv").read_text().splitlines()[0].split(",")
    assert header.index("loc_err_median_mm") > header.index("odom_drift_mm")
    report = (mapped_out / "report.md").read_text()
    assert "## Localisation" in report and "localisation error median" in report and "odometry drift" in report


def test_the_qp_reaches_every_goal_within_3_mm_median_5_mm_max(mapped_runs):
    by_goal: dict[str, list[float]] = {}
    for r in mapped_runs:
        assert r["failed"] == "0" and r["success"] == "1", r
        by_goal.setdefault(r["goal"], []).append(float(r["goal_err_mm"]))
    assert sorted(by_goal) == ["1", "2", "3"]
    for goal, errors in by_goal.items():
        assert len(errors) == 3
        assert float(np.median(errors)) <= 3.0 and max(errors) <= 5.0, (goal, errors)


def test_the_localisation_error_is_within_2_mm_and_0_1_deg_median_10_mm_p99(mapped_runs):
    for r in mapped_runs:
        assert float(r["loc_err_median_mm"]) <= 2.0, r
        assert float(r["loc_yaw_err_median_deg"]) <= 0.1, r
        assert float(r["loc_err_p99_mm"]) <= 10.0, r
        assert float(r["loc_fault_ticks"]) == 0.0, r
        # odometry alone drifted: the error the localisation removed is there to remove
        assert float(r["odom_drift_mm"]) > float(r["loc_err_final_mm"]), r


def test_an_unmapped_box_in_view(tmp_path):
    """The room's map as a map_server file (the scene without the box), the world with a box beside the path."""
    room = Scene.from_yaml(ROOM)
    exp = load_experiment(MAPPED)
    _, scanner = seeded_simulation(exp.robot, exp.simulation, exp.q_start, room, 0)
    write_map(rasterise(scanner.scanner.section, 0.02), tmp_path / "room.yaml")
    data = yaml.safe_load(MAPPED.read_text())
    world = yaml.safe_load(ROOM.read_text())
    # 0.45 x 0.35 m, 0.6 m tall, 0.7 m ahead of the base's path up the room: in view the whole way
    world["obstacles"].append({"type": "box", "name": "parcel", "center": [-1.1, -0.9, 0.3],
                               "size": [0.45, 0.35, 0.6], "yaw": 0.2})
    data["scene"] = world
    data["localisation"] = {"enabled": True, "map": str(tmp_path / "room.yaml")}
    path = tmp_path / "unmapped.yaml"
    path.write_text(yaml.safe_dump(data, sort_keys=False))
    compare(path, tmp_path / "out", CompareOptions(trials=1, controllers=("qp",), goals=(2,), figures=False,
                                                   progress=False))
    (r,) = _rows(tmp_path / "out" / "runs.csv")
    assert float(r["loc_err_median_mm"]) <= 5.0, r
    assert r["success"] == "1", r


def test_localisation_off_is_the_experiment_without_the_section(tmp_path):
    data = yaml.safe_load(MAPPED.read_text())
    del data["localisation"]
    data["scene"] = str(ROOM)
    data["run"]["max_time"] = 3.0
    plain = tmp_path / "plain.yaml"
    plain.write_text(yaml.safe_dump(data, sort_keys=False))
    off = load_experiment(MAPPED).with_run(max_time=3.0).without_localisation()
    a = run_experiment(off, "qp", goal=0, seed=1).arrays
    b = run_experiment(load_experiment(plain), "qp", goal=0, seed=1).arrays
    assert "q_believed" not in a and "loc_status" not in a
    on = run_experiment(load_experiment(MAPPED).with_run(max_time=1.0), "qp", goal=0, seed=1).arrays
    assert on["loc_inliers"].shape == on["t"].shape and np.nanmin(on["loc_inliers"]) > 0.9
    assert np.nanmax(on["loc_residual"]) < 0.02 and np.all(np.isfinite(on["loc_std"]))
    for key in ("q_true", "q_odom", "qd_cmd", "ee_believed", "status"):
        np.testing.assert_array_equal(a[key], b[key], err_msg=key)


class FrozenScanner:
    """The experiment's scanner until tick ``frozen_from``, then its last ranges again with fresh stamps (a driver
    republishing old data)."""

    def __init__(self, inner, frozen_from: int):
        self.inner, self.frozen_from, self.k = inner, frozen_from, 0
        self.scanner, self.offset = inner.scanner, inner.offset

    def pose(self, q):
        return self.inner.pose(q)

    def scan(self, q, out):
        self.k += 1
        if self.k <= self.frozen_from:
            return self.inner.scan(q, out=out)
        return out  # the ranges of the last scan stay; the loop restamps it


def test_a_frozen_scan_is_a_localisation_fault_and_holds_the_base():
    exp = load_experiment(MAPPED).with_run(max_time=4.0)
    robot = exp.robot
    resolver = build_resolver_for(exp)
    pl = plan(exp, 0, 1)
    executor = exp.executor_for("qp").build(pl, robot, exp.base)
    sim, scanner = seeded_simulation(robot, exp.simulation, exp.q_start, exp.scene, 0)
    localiser = exp.localisation.localiser(exp.scene, scanner.scanner.height, scanner.offset,
                                           scanner.scanner.spec.range_min, scanner.scanner.spec.range_max)
    freeze = 150  # [ticks] the base is moving by then
    res = run_loop(robot, resolver, executor, sim, FrozenScanner(scanner, freeze), max_time=4.0, end_on_stop=False,
                   localiser=localiser)
    a = res.arrays
    loc, status, q = a["loc_status"], a["status"], a["q_true"]
    reasons = [str(a["reasons"][c]) for c in a["reason_code"]]
    assert np.all(loc[:freeze] != 2) and not any(r.startswith("frozen") for r in reasons[:freeze])
    from wbqp.scan.monitor import FROZEN_MOTION

    moved = np.hypot(*(q[freeze:freeze + 20, :2] - q[freeze, :2]).T)
    assert moved.max() > FROZEN_MOTION[0]  # the base moved on after the freeze: what tells a frozen scan apart
    first = freeze + int(np.argmax(loc[freeze:] == 2))
    assert loc[first] == 2 and first - freeze <= 3, (first, freeze)
    reason = str(a["loc_reasons"][a["loc_reason_code"][first]])
    assert reason.startswith("frozen scan"), reason
    assert np.all(status[first:] != 0)
    assert str(a["reasons"][a["reason_code"][first]]).startswith("frozen scan")
    held = np.abs(a["qd_cmd"][first:, :3]).max()
    assert held <= 1e-9, held  # the base held (the additive slip still jiggles a base commanded to stand)


def build_resolver_for(exp):
    from wbqp.config import Node, load_yaml

    path = controller_path("qp", exp.robot.name, exp.controllers, exp.path.parent)
    resolver = build_resolver(Node(load_yaml(path).data, path), exp.robot)
    resolver.set_scene(exp.scene)
    return resolver


def test_to_odom_axes_keeps_the_base_axis_command():
    qd = np.array([0.3, -0.2, 0.1, 0.5])
    yaw, yaw_odom = 0.4, 0.43
    out = to_odom_axes(qd, yaw, yaw_odom, np.zeros(4))

    def base_axes(v, a):
        return np.array([math.cos(a) * v[0] + math.sin(a) * v[1], -math.sin(a) * v[0] + math.cos(a) * v[1]])

    np.testing.assert_allclose(base_axes(out, yaw_odom), base_axes(qd, yaw), rtol=0, atol=1e-15)
    np.testing.assert_array_equal(out[2:], qd[2:])


@pytest.mark.parametrize(("section", "key", "words"), [
    ({"enabled": "yes"}, "enabled", "true or false"),
    ({"enabled": True, "resolution": 0}, "resolution", "> 0"),
    ({"enabled": True, "matcher": {"huber": 0.2}}, "matcher", "huber <= truncation"),
    ({"enabled": True, "matcher": {"hubr": 0.01}}, "hubr", "huber"),
    ({"enabled": True, "odometry_noise": {"relative": [0.05, 0.05]}}, "relative", "3"),
    ({"enabled": True, "frozen_motion": [0.0, 0.002]}, "frozen_motion", "> 0"),
    ({"enabled": True, "fault_after": 0}, "fault_after", ">= 1"),
    ({"enabled": True, "map": "no_such_map.yaml"}, "map", "no_such_map.yaml"),
    ({"enabled": True, "mapp": "x.yaml"}, "mapp", "map"),
])
def test_bad_localisation_sections_name_the_file_and_key(tmp_path, section, key, words):
    data = yaml.safe_load(MAPPED.read_text())
    data["scene"] = str(ROOM)
    data["localisation"] = section
    path = tmp_path / "bad.yaml"
    path.write_text(yaml.safe_dump(data, sort_keys=False))
    with pytest.raises(ConfigError) as info:
        load_experiment(path)
    text = str(info.value)
    assert "bad.yaml" in text and key in text and words in text, text


def test_localisation_without_a_map_or_scene_is_refused(tmp_path):
    data = yaml.safe_load(MAPPED.read_text())
    del data["scene"]
    path = tmp_path / "nomap.yaml"
    path.write_text(yaml.safe_dump(data, sort_keys=False))
    with pytest.raises(ConfigError) as info:
        load_experiment(path)
    assert "localisation.map" in str(info.value) or "map" in str(info.value), str(info.value)


def test_wbqp_run_prints_the_localisation_error(tmp_path, capsys):
    import json

    from wbqp.cli import main

    data = yaml.safe_load(MAPPED.read_text())
    data["scene"] = str(ROOM)
    data["run"]["max_time"] = 2.0
    path = tmp_path / "short.yaml"
    path.write_text(yaml.safe_dump(data, sort_keys=False))
    assert main(["run", str(path), "--controller", "qp", "-o", str(tmp_path / "r.npz")]) == 0
    assert "localisation error median" in capsys.readouterr().out
    assert main(["run", str(path), "--controller", "qp", "-o", str(tmp_path / "r.npz"), "--json"]) == 0
    loc = json.loads(capsys.readouterr().out)["localisation"]
    assert loc["loc_err_median_mm"] < 2.0 and loc["loc_fault_ticks"] == 0


def test_the_summary_has_localisation_columns_only_when_a_run_localised():
    from wbqp.experiment.analysis.summary import (
        RUN_COLUMNS,
        SUMMARY_COLUMNS,
        RunRecord,
        run_columns,
        summary_columns,
    )

    plain = [RunRecord("e", "youbot", "qp", "p", 0, 0, 0, metrics={"goal_err_mm": 1.0})]
    assert summary_columns(plain) == SUMMARY_COLUMNS and run_columns(plain) == RUN_COLUMNS
    loc = [*plain, RunRecord("e", "youbot", "qp", "p", 0, 1, 1, metrics={"loc_err_median_mm": 0.3})]
    assert summary_columns(loc)[len(SUMMARY_COLUMNS):][:2] == ("loc_err_median_mm", "loc_err_median_mm_std")
    assert "loc_err_median_mm" in run_columns(loc)


def test_a_map_file_travels_with_the_jobs(tmp_path):
    """The Ray engine's and the sweep's Sources carry localisation.map (its YAML and image) into a worker's folder,
    which then loads the same map."""
    from wbqp.control.registry import controller_path as path_of
    from wbqp.experiment.batch.sources import Sources
    from wbqp.world.mapfile import read_map

    exp = load_experiment(MAPPED)
    _, scanner = seeded_simulation(exp.robot, exp.simulation, exp.q_start, exp.scene, 0)
    (tmp_path / "maps").mkdir()
    write_map(rasterise(scanner.scanner.section, 0.05), tmp_path / "maps" / "room.yaml")
    data = yaml.safe_load(MAPPED.read_text())
    data["scene"] = str(ROOM)
    data["localisation"] = {"enabled": True, "map": "maps/room.yaml"}
    path = tmp_path / "with_map.yaml"
    path.write_text(yaml.safe_dump(data, sort_keys=False))
    m = Sources.read(path, {"qp": str(path_of("qp", "youbot"))}).materialize(tmp_path / "worker")
    moved = load_experiment(m.experiment)
    assert moved.localisation.map_file == tmp_path / "worker" / "map" / "room.yaml"
    assert read_map(moved.localisation.map_file) == read_map(tmp_path / "maps" / "room.yaml")


def test_the_mapped_room_is_the_room_of_the_matcher_bench():
    """experiments/scenes/mapped_room.yaml and wbqp bench --matcher's drive (tests/scan's too) are one room."""
    from wbqp.bench.localisation import ROOM as BENCH_ROOM
    from wbqp.bench.localisation import START

    assert yaml.safe_load(ROOM.read_text())["obstacles"] == BENCH_ROOM
    assert tuple(yaml.safe_load(MAPPED.read_text())["start"]["base"]) == START
