"""wbqp sweep: keys and values of --set, errors before anything runs (file, key, closest names; nothing
written), and a 3x3 sweep over two QP weights on the whole-body experiment whose table moves with the weights."""

from __future__ import annotations

import csv
from pathlib import Path

import pytest

from wbqp.cli import main
from wbqp.errors import ConfigError, InputError
from wbqp.experiment.batch.sources import Sources
from wbqp.experiment.compare import CompareOptions
from wbqp.experiment.spec import load_experiment
from wbqp.experiment.sweep import Axis, apply, parse_set, split_key, sweep

ROOT = Path(__file__).resolve().parents[2]
WHOLE_BODY = ROOT / "experiments" / "youbot_whole_body.yaml"
QP = ROOT / "wbqp" / "control" / "data" / "qp_youbot.yaml"


def test_set_values_split_outside_brackets_and_read_as_yaml() -> None:
    assert parse_set("run.goal_tolerance=0.01,0.02") == Axis("run.goal_tolerance", (0.01, 0.02))
    axis = parse_set("controllers.qp.tasks[frame].Wx=[1, 1, 1, 0, 0, 0],[2,2,2,0,0,0]")
    assert axis.values == ([1, 1, 1, 0, 0, 0], [2, 2, 2, 0, 0, 0])
    assert parse_set("executor.type=path_follower,time_tracker").values == ("path_follower", "time_tracker")
    for bad in ("run.goal_tolerance", "=1,2", "run.goal_tolerance=1,,2"):
        with pytest.raises(InputError, match="--set"):
            parse_set(bad)
    assert split_key("tasks[frame].Wx") == ["tasks", "[frame]", "Wx"]
    assert split_key("primitives[0].goals[2]") == ["primitives", 0, "goals", 2]
    with pytest.raises(InputError, match="cannot read the key"):
        split_key("run..max_time")


def test_keys_reach_the_experiment_and_its_controllers() -> None:
    src = Sources.read(WHOLE_BODY, {"qp": str(QP)})
    apply(src, Axis("simulation.slip.multiplicative", ()), 0.1)
    apply(src, Axis("primitives[square_wave_1].dmp.n_bfs", ()), 100)
    apply(src, Axis("controllers.qp.tasks[posture].weight", ()), 0.5)
    apply(src, Axis("controllers.qp.constraints.base_obstacles.d_i", ()), 0.4)
    assert src.experiment["simulation"]["slip"]["multiplicative"] == 0.1
    assert src.experiment["primitives"][1]["dmp"]["n_bfs"] == 100
    assert src.controllers["qp"]["tasks"][2]["weight"] == 0.5
    assert src.controllers["qp"]["constraints"]["base_obstacles"]["d_i"] == 0.4
    assert Sources.read(WHOLE_BODY, {"qp": str(QP)}).controllers["qp"]["tasks"][2]["weight"] == 0.1  # untouched


def test_materialized_sources_load_as_the_original(tmp_path: Path) -> None:
    m = Sources.read(WHOLE_BODY, {"qp": str(QP)}).materialize(tmp_path)
    a, b = load_experiment(WHOLE_BODY), load_experiment(m.experiment)
    assert a.name == b.name and a.scene.primitives() == b.scene.primitives()
    assert [p.demo for p in a.primitives] == [p.demo for p in b.primitives]
    assert b.controllers == ("controllers/qp.yaml",) and m.controllers["qp"].is_file()


@pytest.mark.parametrize(("key", "message"), [
    ("simulation.slip.sigma", (r"youbot_whole_body.yaml: key 'simulation.slip.sigma': 'simulation.slip' has no "
                               r"key 'sigma' \(it has: multiplicative, additive\)")),
    ("simualtion.dt", r"'\(top\)' has no key 'simualtion' \(closest: simulation\)"),
    ("controllers.qp.tasks[frme].weight", (r"qp_youbot.yaml: key 'tasks\[frme\].weight': 'tasks' has no entry "
                                           r"of type or name 'frme' \(closest: frame;")),
    ("controllers.pq.damping", r"controllers.<label>.<key> with a label of \['baseline', 'qp'\]"),
    ("controllers.qp.tasks.weight", r"'tasks' is a list: select an entry with \[N\] or \[NAME\]"),
])
def test_an_unknown_key_is_an_error_naming_file_and_key(key: str, message: str) -> None:
    src = Sources.read(WHOLE_BODY, {"baseline": str(QP.with_name("baseline_youbot.yaml")), "qp": str(QP)})
    with pytest.raises(ConfigError, match=message):
        apply(src, Axis(key, ()), 1.0)


def test_cli_fails_before_anything_runs(tmp_path: Path, capsys: pytest.CaptureFixture) -> None:
    out = tmp_path / "never"
    assert main(["sweep", str(WHOLE_BODY), "--set", "run.goal_tolerance=0.01", "--set", "run.stal_time=1,2",
                 "--out", str(out)]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "key 'run.stal_time'" in err and "closest: stall_time" in err
    # a bad value is found by the experiment's own parser, at the grid point that has it
    assert main(["sweep", str(WHOLE_BODY), "--set", "run.goal_tolerance=0.01,-1", "--out", str(out)]) == 2
    err = capsys.readouterr().err
    assert "sweep point p02 (run.goal_tolerance=-1)" in err and "key 'run.goal_tolerance'" in err
    assert not out.exists()


def test_3x3_sweep_over_two_qp_weights_moves_the_base_share(tmp_path: Path) -> None:
    """The base-regularization and posture tasks share priority 1: a heavier base cost moves less base."""
    base_w, posture_w = (0.1, 0.3, 1.0), (0.01, 0.1, 1.0)
    res = sweep(WHOLE_BODY, [Axis("controllers.qp.tasks[base_regularization].weight", base_w),
                             Axis("controllers.qp.tasks[posture].weight", posture_w)], tmp_path,
                CompareOptions(trials=1, controllers=("qp",), primitives=("parabola",), goals=(1,), progress=False))
    rows = list(csv.DictReader((tmp_path / "sweep.csv").open()))
    assert len(rows) == 9 and res.ran == 9 and {r["controller"] for r in rows} == {"qp"}
    share = {(float(r["controllers.qp.tasks[base_regularization].weight"]),
              float(r["controllers.qp.tasks[posture].weight"])): float(r["base_share"]) for r in rows}
    assert all(r["success_rate"] == "1" for r in rows)
    for p in posture_w[:2]:
        assert share[(0.1, p)] > share[(0.3, p)] > share[(1.0, p)], share
    assert share[(1.0, 0.01)] < share[(1.0, 1.0)]  # a heavier posture task shifts the motion to the base
    for name in ("sweep_controllers_qp_tasks_base_regularization_weight.png",
                 "sweep_controllers_qp_tasks_posture_weight.png", "sweep.md"):
        assert (tmp_path / name).is_file(), name
    point = tmp_path / "points" / "p09"
    assert (point / "summary.csv").is_file() and (point / "config" / "controllers" / "qp.yaml").is_file()
    first = (tmp_path / "sweep.csv").read_bytes()
    again = sweep(WHOLE_BODY, [Axis("controllers.qp.tasks[base_regularization].weight", base_w),
                               Axis("controllers.qp.tasks[posture].weight", posture_w)], tmp_path,
                  CompareOptions(trials=1, controllers=("qp",), primitives=("parabola",), goals=(1,),
                                 progress=False, figures=False))
    assert (again.ran, again.skipped) == (0, 9)  # every point resumed
    assert (tmp_path / "sweep.csv").read_bytes() == first


def test_address_without_the_ray_engine_is_an_error(tmp_path: Path, capsys: pytest.CaptureFixture) -> None:
    for command in (["compare", str(WHOLE_BODY)], ["sweep", str(WHOLE_BODY), "--set", "run.goal_tolerance=0.01"]):
        assert main([*command, "--out", str(tmp_path / "never"), "--address", "auto"]) == 2
        assert "--address joins a Ray cluster: it needs --engine ray" in capsys.readouterr().err
    assert not (tmp_path / "never").exists()
