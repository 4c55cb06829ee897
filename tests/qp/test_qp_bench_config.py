"""``wbqp bench --config ... --experiment ...``: the recorded states, their replay, the phase wrappers, the errors.

No timing assertions: the tests check what is printed and recorded, that the replay reproduces the recorded
commands (1e-9) and statuses, and that the phase wrappers leave the resolver as it was."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest

from wbqp.bench.phases import PhaseTimer
from wbqp.bench.replay import build_contenders, replay
from wbqp.bench.states import load_states, record_states
from wbqp.cli import main
from wbqp.control.registry import controller_path, load_controller
from wbqp.experiment.run import run_experiment
from wbqp.experiment.spec import load_experiment

ROOT = Path(__file__).resolve().parents[2]
CASES = {"youbot": ("qp_youbot", ROOT / "experiments" / "youbot_whole_body.yaml"),
         "hsr": ("qp_hsr", ROOT / "experiments" / "hsr_pick_place.yaml")}


@pytest.mark.parametrize("robot", sorted(CASES))
def test_cli_runs_both_shipped_configs(robot, tmp_path, capfd):
    config, exp = CASES[robot]
    out = tmp_path / "bench.json"
    assert main(["bench", "--config", config, "--experiment", str(exp), "--ticks", "12", "--json", str(out)]) == 0
    cap = capfd.readouterr()
    printed = cap.out
    for field in ("median us", "cpu median", "p95 us", "p99 us", "max us", "replay check", "statuses equal 12/12", "phases of",
                  "robot.update", "backend.solve", "other", "ratios of the medians", "wbqp_1level/placo",
                  "one soft level", "/proc/loadavg"):
        assert field in printed, field
    assert "ticks replayed" in cap.err  # the progress bar
    data = json.loads(out.read_text())
    names = [r["contender"] for r in data["results"]]
    assert names[:3] == ["wbqp", "wbqp+phases", "baseline"]
    assert {"wbqp-1level", "placo", "wbqp-frame"} <= set(names)
    pink = "pink" in names
    assert pink or any(n.startswith("pink skipped") for n in data["notes"])
    for r in data["results"]:
        assert 0 < r["median_us"] <= r["p95_us"] <= r["p99_us"] <= r["max_us"]
        assert 0 < r["cpu"]["median_us"] <= r["cpu"]["max_us"]
        assert sum(r["status_counts"].values()) == 12
    for r in data["results"][:2]:
        assert r["check"]["max_abs_qd_diff"] <= 1e-9
        assert r["check"]["statuses_equal"] == r["check"]["ticks"] == 12
    placo = next(r for r in data["results"] if r["contender"] == "placo")
    assert placo["agreement"]["max_abs_qd_diff"] < 1e-5  # the same one-level problem, another solver
    assert {"wbqp_1level/placo", "wbqp/baseline"} <= set(data["ratios"])
    assert ("pink/wbqp_frame" in data["ratios"]) == pink == ("wbqp/pink" in data["ratios"])
    assert 0 <= data["phases"]["quiet_ticks"] <= 12
    assert all("median_us_quiet" in p for p in data["phases"]["per_tick"])
    phases = {p["phase"] for p in data["phases"]["per_tick"]}
    assert {"robot.update", "backend.solve", "other", "total"} <= phases
    assert any(p.startswith("task frame") for p in phases) and any(p.startswith("rows ") for p in phases)


def test_recording_is_the_run_and_the_replay_reproduces_it(tmp_path):
    config, path = CASES["youbot"]
    exp = load_experiment(path)
    cpath = controller_path(config, exp.robot.name)
    states = record_states(exp, cpath, ticks=60)
    assert len(states) == 60 and states.meta["robot"] == "youbot"
    # the recording is the `wbqp run` of the experiment: the same commands as run_experiment's first ticks
    _, arrays, _ = run_experiment(load_experiment(path), str(cpath))
    np.testing.assert_allclose(states.qd, arrays["qd_cmd"][:60], rtol=0, atol=1e-12)
    np.testing.assert_array_equal(states.status, arrays["status"][:60])
    file = tmp_path / "states.npz"
    states.save(file)
    loaded = load_states(file, exp.robot)
    assert len(loaded) == 60
    np.testing.assert_allclose(loaded.qd, states.qd, rtol=0, atol=0)  # stored as float64: the same numbers
    for a, b in zip(loaded.inputs, states.inputs):
        np.testing.assert_allclose(a.obstacle_points, b.obstacle_points, rtol=0, atol=0)
        np.testing.assert_allclose(a.scan_ranges, b.scan_ranges, rtol=0, atol=0)
    notes: list[str] = []
    contenders = build_contenders(path, Path(cpath), len(loaded), notes, peers=False)
    replay(loaded, contenders)
    for c in contenders:  # wbqp and wbqp+phases: every command within 1e-9, every status equal
        assert np.abs(c.qd - loaded.qd).max() <= 1e-9, c.name
        np.testing.assert_array_equal(c.status, loaded.status)
    # the states file replayed from the CLI: the same check passes
    assert main(["bench", "--config", config, "--experiment", str(path), "--states", str(file), "--ticks", "20",
                 "--quiet", "--json"]) == 0


def _reference_outputs(config, path, states):
    exp = load_experiment(path)
    r = load_controller(controller_path(config, exp.robot.name), exp.robot)[0]
    r.set_scene(exp.scene)
    r.reset(states.q0.copy())
    return [r.solve(i) for i in states.inputs]


def test_phase_wrappers_are_removed_and_the_resolver_works_as_before():
    config, path = CASES["hsr"]
    exp = load_experiment(path)
    cpath = controller_path(config, exp.robot.name)
    states = record_states(exp, cpath, ticks=25)
    resolver = load_controller(cpath, exp.robot)[0]
    resolver.set_scene(exp.scene)
    objs = [resolver.robot, resolver.backend, *resolver.tasks, *resolver.bounds, *resolver.rows]
    before = [dict(vars(o)) for o in objs]
    timer = PhaseTimer(resolver)
    assert not timer.skipped
    assert len(timer.labels) == 2 + len(resolver.tasks) + len(resolver.bounds) + len(resolver.rows)
    resolver.reset(states.q0.copy())
    with timer:
        assert hasattr(resolver.robot.update, "__wrapped__")
        for inp in states.inputs[:10]:
            resolver.solve(inp)
            timer.end_tick()
    assert not timer.installed
    for o, b in zip(objs, before):
        assert vars(o).keys() == b.keys()  # no instance attribute left behind
    for o, m in ((resolver.robot, "update"), (resolver.backend, "solve"), (resolver.tasks[0], "objective"),
                 (resolver.bounds[0], "bounds"), (resolver.rows[0], "inequality")):
        assert getattr(o, m).__func__ is getattr(type(o), m)
    calls = np.array(timer.calls)
    assert calls.shape == (10, len(timer.labels))
    assert np.all(calls[:, timer.labels.index("robot.update")] >= 1)
    assert np.all(np.array(timer.ns) >= 0)  # exclusive times: a nested wrapped call is not counted twice
    # the resolver goes on as one that was never wrapped: the same commands on the remaining ticks
    outs = [resolver.solve(inp) for inp in states.inputs[10:]]
    ref = _reference_outputs(config, path, states)[10:]
    for a, b in zip(outs, ref):
        np.testing.assert_allclose(a.qd, b.qd, rtol=0, atol=1e-9)
        assert a.status == b.status


def test_phase_timer_is_generic():
    class Robot:
        def update(self, q):
            return q

    class Row:
        def __init__(self, robot):
            self.robot = robot

        def inequality(self, ctx):
            return self.robot.update(ctx)  # a nested wrapped call

    class Odd:
        pass

    class Resolver:
        def __init__(self):
            self.robot = Robot()
            self.rows = [Row(self.robot), Odd()]

    r = Resolver()
    timer = PhaseTimer(r)
    assert timer.labels == ["robot.update", "rows Row"]
    assert any("backend" in s for s in timer.skipped) and any("Odd has no inequality" in s for s in timer.skipped)
    with timer:
        r.rows[0].inequality(1)
        timer.end_tick()
    assert timer.calls[0].tolist() == [1, 1]
    assert "update" not in vars(r.robot) and "inequality" not in vars(r.rows[0])
    rows = {p["phase"]: p for p in timer.summary(np.array([10_000_000]))}
    assert set(rows) == {"robot.update", "rows Row", "other", "total"}
    assert rows["total"]["median_us"] == pytest.approx(10_000.0)


def _states_file(tmp_path, **changes):
    config, path = CASES["hsr"]
    exp = load_experiment(path)
    states = record_states(exp, controller_path(config, exp.robot.name), ticks=5)
    good = tmp_path / "good.npz"
    states.save(good)
    data = dict(np.load(good))
    for k, v in changes.items():
        if v is None:
            del data[k]
        else:
            data[k] = v
    bad = tmp_path / "bad.npz"
    np.savez(bad, **data)
    return bad


@pytest.mark.parametrize("key, value", [("q", None), ("twist", np.zeros((5, 5))), ("status", np.full(5, 7)),
                                        ("meta", np.array(json.dumps({"format": 1, "robot": "youbot"})))])
def test_bad_states_file_names_file_and_key(tmp_path, capsys, key, value):
    bad = _states_file(tmp_path, **{key: value})
    rc = main(["bench", "--config", "qp_hsr", "--experiment", str(CASES["hsr"][1]), "--states", str(bad), "--quiet"])
    assert rc == 2
    err = capsys.readouterr().err.strip()
    assert str(bad) in err and f"key '{key}'" in err and len(err.splitlines()) == 1


@pytest.mark.parametrize("args, expected", [
    (["--config", "qp_nothing", "--experiment", "HSR"], "--config"),
    (["--config", "baseline_hsr", "--experiment", "HSR"], "key 'type'"),
    (["--config", "qp_hsr", "--experiment", "missing.yaml"], "--experiment: missing.yaml"),
    (["--config", "qp_hsr"], "--config: needs --experiment"),
    (["--states", "x.npz"], "--states: needs --config"),
    (["--config", "qp_hsr", "--experiment", "HSR", "--states", "no_such.npz"], "no_such.npz: no such file"),
    (["--config", "qp_hsr", "--experiment", "HSR", "--states", "NOT_NPZ"], "states file"),
    (["--config", "qp_hsr", "--experiment", "HSR", "--ticks", "0"], "argument --ticks: expected an integer >= 1"),
])
def test_bad_arguments_exit_2_in_one_line(tmp_path, capsys, args, expected):
    text = tmp_path / "not.npz"
    text.write_text("not a states file")
    args = [str(CASES["hsr"][1]) if a == "HSR" else str(text) if a == "NOT_NPZ" else a for a in args]
    try:
        rc = main(["bench", *args, "--quiet"])
    except SystemExit as exc:  # an argparse usage error (a flag's value)
        rc = exc.code
    assert rc == 2
    err = capsys.readouterr().err.strip()
    assert expected in err and len(err.splitlines()) == 1, err


def test_micro_breakdown_uses_the_phase_wrappers(monkeypatch):
    """``wbqp bench --breakdown``: the per-phase table from the timing wrappers, and the resolver's parts are
    unwrapped afterwards."""
    from wbqp.bench import runner
    from wbqp.control.qp import config as qp_config

    made = []
    build = qp_config.qp_from_mapping

    def keep(*args, **kwargs):
        res = build(*args, **kwargs)
        made.append(res)
        return res

    monkeypatch.setattr(qp_config, "qp_from_mapping", keep)
    data = runner.run_breakdown("youbot", 15)
    assert data["path"] == "generic"
    assert {"robot.update", "backend.solve", "other", "tick", "scan_reduction"} <= set(data["median_us"])
    assert "timing wrappers" in runner.format_breakdown(data)
    assert "solve" not in vars(made[0].backend) and "update" not in vars(made[0].robot)


def test_states_are_written_atomically(tmp_path, monkeypatch):
    """Issue 26 item 2: a states file that fails half-way leaves the previous file and no temporary file; a new
    folder is created."""
    from wbqp.bench import states as states_mod
    from wbqp.bench.states import RecordedStates, load_states
    from wbqp.control.interface import ResolverInput
    from wbqp.robots import load_robot

    robot = load_robot("youbot")
    inp = ResolverInput(0.0, 0.01, robot.neutral(), np.zeros(robot.nv), np.zeros(6), np.zeros(3), np.eye(3))
    rec = RecordedStates(robot.neutral(), [inp], np.zeros((1, robot.nv)), np.zeros(1, int), [""], {"robot": "youbot"})
    fresh = tmp_path / "new" / "s.npz"
    rec.save(fresh)
    assert len(load_states(fresh, robot)) == 1
    old = tmp_path / "s.npz"
    old.write_bytes(b"previous states")

    def broken(fh, **arrays):
        fh.write(b"PK\x03\x04 half")
        raise OSError("disk full")

    monkeypatch.setattr(states_mod.np, "savez_compressed", broken)
    with pytest.raises(OSError, match="disk full"):
        rec.save(old)
    assert old.read_bytes() == b"previous states" and sorted(p.name for p in tmp_path.iterdir()) == ["new", "s.npz"]
