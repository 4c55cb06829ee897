"""Issue 12 part B: bad input never touches an existing output; outputs are replaced only when complete; a killed
write's temporary file does not survive a resume; Ctrl-C and a killed parent leave no worker traceback; the output
that misled (dmp roll, the report, robot info, bench --help, --json errors, robot fk --q NAME, the figures)."""

from __future__ import annotations

import hashlib
import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest
import yaml

from wbqp.cli import main

ROOT = Path(__file__).resolve().parents[2]
ARM_ONLY = ROOT / "experiments" / "youbot_arm_only.yaml"
WBQP = [sys.executable, "-c", "import sys; from wbqp.cli import main; sys.exit(main())"]


def short_experiment(folder: Path, compare: dict | None = None, max_time: float = 2.0) -> Path:
    """youbot_arm_only with runs cut to ``max_time`` seconds and an optional ``compare`` section."""
    data = yaml.safe_load(ARM_ONLY.read_text())
    data["run"]["max_time"] = max_time
    if compare is not None:
        data["compare"] = compare
    path = folder / "short.yaml"
    path.write_text(yaml.safe_dump(data, sort_keys=False))
    return path


def digest(folder: Path) -> dict[str, str]:
    """Every file below ``folder`` -> its sha256."""
    return {str(p.relative_to(folder)): hashlib.sha256(p.read_bytes()).hexdigest()
            for p in sorted(folder.rglob("*")) if p.is_file()}


NOTES = "compare.notes"
BAD_INPUTS = [
    # (name, compare section of the experiment, extra CLI arguments, exit code, words in the message)
    ("notes not a mapping", {"notes": ["a", "b"]}, [], 2, [NOTES, "a mapping primitive"]),
    ("notes of an unknown primitive", {"notes": {"nope": {1: "x"}}}, [], 2,
     ["compare.notes.nope", "a primitive of the experiment (parabola1)"]),
    ("notes of goal 9 of 5", {"notes": {"parabola1": {9: "x"}}}, [], 2,
     ["compare.notes.parabola1.9", "a goal number from 1 to 5"]),
    ("notes with a text key", {"notes": {"parabola1": {"g1": "x"}}}, [], 2, ["compare.notes.parabola1.g1"]),
    ("note that is not text", {"notes": {"parabola1": {1: [1, 2]}}}, [], 2, ["a note (text)"]),
    ("variants not a mapping", {"variants": "parabola1"}, [], 2, ["compare.variants", "a mapping"]),
    ("variant of an unknown primitive", {"variants": {"parabola1": "nope"}}, [], 2,
     ["compare.variants.parabola1", "primitive names of the experiment", "'nope'"]),
    ("unknown primitive name", None, ["--primitives", "nope"], 2, ["--primitives", "no primitive 'nope'",
                                                                   "a name or a number from 1"]),
    ("primitive number 0", None, ["--primitives", "0"], 2, ["--primitives", "a number from 1 (1 parabola1)"]),
    ("goal number 0", None, ["--goals", "0"], 2, ["goals are numbered from 1"]),
]


@pytest.mark.parametrize(("name", "section", "extra", "code", "words"), BAD_INPUTS, ids=[c[0] for c in BAD_INPUTS])
def test_compare_bad_input_leaves_the_previous_outputs_untouched(tmp_path, capsys, name, section, extra, code,
                                                                 words):
    exp = short_experiment(tmp_path, section)
    out = tmp_path / "out"
    (out / "runs").mkdir(parents=True)
    for f in ("summary.csv", "runs.csv", "timing.csv", "report.md", "runs/baseline__parabola1__g1__t00.npz"):
        (out / f).write_text(f"previous {f}\n")
    before = digest(out)
    rc = main(["compare", str(exp), "--out", str(out), "--controllers", "baseline", "--quiet", *extra])
    err = capsys.readouterr().err
    assert rc == code
    assert err.startswith("wbqp: error: ") and err.count("\n") == 1, err
    for w in words:
        assert w in err, (w, err)
    assert digest(out) == before  # same files, same bytes, no temporary file left


RUN_BAD_INPUTS = [
    (["--goal", "0"], ["--goal", "goals numbered from 1 to 5, got 0"]),
    (["--goal", "6"], ["--goal", "goals numbered from 1 to 5, got 6"]),
    (["--primitive", "2"], ["--primitive", "no primitive '2'", "(1 parabola1)"]),
    (["--primitive", "parabola"], ["--primitive", "no primitive 'parabola'"]),
    (["--seed", "-1"], ["--seed"]),
]


@pytest.mark.parametrize(("extra", "words"), RUN_BAD_INPUTS, ids=[" ".join(c[0]) for c in RUN_BAD_INPUTS])
def test_run_bad_input_leaves_the_previous_run_file_untouched(tmp_path, capsys, extra, words):
    out = tmp_path / "run.npz"
    out.write_bytes(b"previous run")
    before = digest(tmp_path)
    try:
        rc = main(["run", str(ARM_ONLY), "-o", str(out), *extra])
    except SystemExit as exc:  # an argparse usage error (--seed -1)
        rc = exc.code
    assert rc == 2
    err = capsys.readouterr().err
    assert err.startswith("wbqp: error: ") and err.count("\n") == 1, err
    for w in words:
        assert w in err, (w, err)
    assert digest(tmp_path) == before


def test_json_errors_are_a_json_object_on_stdout(capsys):
    assert main(["robot", "fk", "youbot", "--q", "abc", "--json"]) == 2
    out, err = capsys.readouterr()
    data = json.loads(out)
    assert data["status"] == 2 and data["kind"] == "error" and "configuration name" in data["error"]
    assert err == f"wbqp: error: {data['error']}\n"
    with pytest.raises(SystemExit) as info:  # an argparse usage error too
        main(["robot", "fk", "youbot", "--frame", "--json"])
    assert info.value.code == 2
    data = json.loads(capsys.readouterr().out)
    assert data["status"] == 2 and "argument --frame: expected one argument" in data["error"]


def test_staged_outputs_replace_the_targets_only_when_all_are_complete(tmp_path):
    from wbqp.io import StagedOutputs

    (tmp_path / "a.csv").write_text("old a\n")
    (tmp_path / "b.png").write_bytes(b"old b")
    with pytest.raises(RuntimeError), StagedOutputs(tmp_path) as out:
        out.write_text("a.csv", "new a\n")
        out.path("b.png").write_bytes(b"half")
        raise RuntimeError("the figure failed")
    assert (tmp_path / "a.csv").read_text() == "old a\n" and (tmp_path / "b.png").read_bytes() == b"old b"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["a.csv", "b.png"]
    with StagedOutputs(tmp_path) as out:
        out.write_text("a.csv", "new a\n")
        out.path("b.png").write_bytes(b"new b")
        assert (tmp_path / "a.csv").read_text() == "old a\n"  # nothing replaced before the commit
        out.commit()
    assert (tmp_path / "a.csv").read_text() == "new a\n" and (tmp_path / "b.png").read_bytes() == b"new b"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["a.csv", "b.png"]


def test_remove_stale_temps_removes_only_what_a_killed_write_leaves(tmp_path):
    from wbqp.io import atomic_path, remove_stale_temps

    with pytest.raises(KeyError), atomic_path(tmp_path / "paths_parabola.png", suffix=".png") as tmp:
        real = tmp.name  # the name a write killed at this point (SIGKILL: no cleanup) would leave behind
        raise KeyError
    stale = [real, ".summary.csv.k1ll3d_0.tmp.csv", ".run.npz.abcdefgh.tmp.npz"]
    keep = ["paths_parabola.png", ".hidden", "notes.tmp.txt", ".x.short.tmp"]
    for name in stale + keep:
        (tmp_path / name).write_bytes(b"")
    assert remove_stale_temps(tmp_path) == sorted(stale)
    assert sorted(p.name for p in tmp_path.iterdir()) == sorted(keep)
    assert remove_stale_temps(tmp_path / "missing") == []


def test_compare_keeps_the_old_outputs_when_a_figure_fails_and_a_resume_removes_killed_temps(tmp_path,
                                                                                          monkeypatch):
    from wbqp.experiment.analysis import figures
    from wbqp.experiment.compare import CompareOptions, compare

    exp = short_experiment(tmp_path)
    out = tmp_path / "out"
    opts = CompareOptions(trials=1, controllers=("baseline",), primitives=("1",), goals=(2,), progress=False)
    first = compare(exp, out, opts)
    assert [(r.primitive, r.goal) for r in first.records] == [("parabola1", 2)]  # numbered from 1, as in run
    assert np.isfinite(first.records[0].metrics["plan_end_err_mm"])
    before = digest(out)
    stale = [out / ".errors.png.k1ll3d00.tmp.png", out / "runs" / ".baseline__parabola1__g2__t00.npz.abcdefgh.tmp.npz"]
    for p in stale:
        p.write_bytes(b"")  # what a kill during a figure / run-file write leaves

    def broken(*args, **kwargs):
        raise RuntimeError("figure writer killed")

    monkeypatch.setattr(figures, "errors_figure", broken)
    with pytest.raises(RuntimeError, match="figure writer killed"):
        compare(exp, out, opts)
    assert digest(out) == before  # the reused run, the old CSVs, report and figures; the stale temps are gone
    monkeypatch.undo()
    again = compare(exp, out, opts)
    assert again.stats.skipped == 1 and again.stats.ran == 0
    assert digest(out)["summary.csv"] == before["summary.csv"] and not list(out.rglob(".*.tmp*"))


def _start_sweep(tmp_path: Path) -> tuple[subprocess.Popen, Path]:
    """``wbqp compare --workers 2`` on 120 short runs, in its own session; returns once the first run file exists.
    (120: on a quiet machine 12 runs finished within the test's 1 s between its signals, and the sweep ended
    before it was interrupted; the tests interrupt it long before its end.)"""
    exp = short_experiment(tmp_path)
    out = tmp_path / "out"
    env = {**os.environ, "PYTHONUNBUFFERED": "1"}
    proc = subprocess.Popen([*WBQP, "compare", str(exp), "--out", str(out), "--workers", "2", "--trials", "40",
                             "--controllers", "baseline", "--goals", "1,2,3", "--no-figures"],
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, env=env,
                            start_new_session=True)
    deadline = time.monotonic() + 600
    while not list((out / "runs").glob("*.npz")) and proc.poll() is None and time.monotonic() < deadline:
        time.sleep(0.2)
    assert proc.poll() is None, proc.communicate()
    return proc, out


def _children(pid: int) -> list[int]:
    out = []
    for stat in Path("/proc").glob("[0-9]*/stat"):
        try:
            fields = stat.read_text().rsplit(")", 1)[1].split()
        except OSError:
            continue
        if int(fields[1]) == pid:
            out.append(int(stat.parent.name))
    return out


@pytest.mark.skipif(not Path("/proc/self/stat").is_file(), reason="finds the workers through /proc")
def test_ctrl_c_on_a_parallel_compare_prints_only_interrupted(tmp_path):
    proc, _ = _start_sweep(tmp_path)
    # Ctrl-C sends SIGINT to the whole foreground process group, in no fixed order: the workers first here (they
    # used to die with a KeyboardInterrupt traceback each), then the whole group
    workers = _children(proc.pid)
    assert len(workers) >= 2
    for pid in workers:
        os.kill(pid, signal.SIGINT)
    time.sleep(1.0)
    os.killpg(proc.pid, signal.SIGINT)
    _, err = proc.communicate(timeout=300)
    assert proc.returncode == 130, err
    assert "Traceback" not in err and "KeyboardInterrupt" not in err, err
    assert err.rstrip("\n").splitlines()[-1] == "wbqp: interrupted", err


def test_workers_of_a_killed_compare_exit_quietly(tmp_path):
    proc, out = _start_sweep(tmp_path)
    os.kill(proc.pid, signal.SIGKILL)
    _, err = proc.communicate(timeout=300)  # returns when every worker holding the stderr pipe has exited
    assert "Traceback" not in err and "BrokenPipeError" not in err, err
    assert len(list((out / "runs").glob("*.npz"))) < 12  # they stopped instead of running the queued jobs


def _demo(path: Path) -> Path:
    """A reach that goes up 6 cm and comes back down: zero goal separation in z (the classic DMP's weak spot)."""
    s = np.linspace(0.0, 1.0, 201)
    pos = np.column_stack([0.5 + 0.25 * s, 0.3 * s, 0.11 + 0.06 * np.sin(np.pi * s)])
    path.write_text(yaml.safe_dump({"frame": "base_link", "dt": 0.01, "positions": pos.round(6).tolist()}))
    return path


@pytest.mark.parametrize(("formulation", "goal", "warned"), [
    ("classic", ["0.75", "0.3", "0.21"], True),     # z separation 0.1 m vs 1e-4 m in the demo: z runs away
    ("classic", ["0.7", "0.35", "0.12"], True),     # 0.01 m: the 6 cm bump becomes 6 m high
    ("classic", ["0.75", "0.3", "0.11"], False),    # the demo's own goal
    ("classic", ["0.7", "0.35", "0.11"], False),
    ("robust", ["0.75", "0.3", "0.21"], False),
])
def test_dmp_roll_warns_when_the_rollout_leaves_the_demo_scale(tmp_path, capsys, formulation, goal, warned):
    prim = tmp_path / "prim.yaml"
    assert main(["dmp", "learn", str(_demo(tmp_path / "demo.yaml")), "-o", str(prim), "--formulation",
                 formulation]) == 0
    capsys.readouterr()
    assert main(["dmp", "roll", str(prim), "-o", str(tmp_path / "roll.csv"), "--goal", *goal, "--json"]) == 0
    out, err = capsys.readouterr()
    data = json.loads(out)
    assert bool(data["warnings"]) == warned and ("wbqp: warning:" in err) == warned, err
    if warned:
        assert "--formulation robust" in err and "--formulation robust" in data["warnings"][0]
        assert "dof2: g - y0" in err and "from the goal" in err


def test_report_blames_the_plan_when_the_plan_misses_the_goal():
    from wbqp.experiment.analysis.report import failure_causes
    from wbqp.experiment.analysis.summary import RunRecord

    def rec(plan_end: float) -> RunRecord:
        r = RunRecord("e", "youbot", "qp", "p", 1, 0, 0)
        r.metrics = {"success": 0.0, "finite": 1.0, "collision_ticks": 0.0, "finished": 1.0, "goal_err_mm": 141.0,
                     "plan_end_err_mm": plan_end}
        return r

    assert failure_causes([rec(140.04)], 10.0) == [
        ("1x the plan ends 140.0 mm from the goal (beyond the 10 mm tolerance: the reference misses the goal, not "
         "the controller)")]
    assert failure_causes([rec(0.2)], 10.0) == ["1x goal missed (true error > 10 mm)"]


def test_table_has_no_spread_for_one_trial():
    from wbqp.experiment.analysis.report import _pm

    assert _pm({"trials": 1, "goal_err_mm": 3.21, "goal_err_mm_std": 0.0}, "goal_err_mm") == "3.2"
    assert _pm({"trials": 3, "goal_err_mm": 3.21, "goal_err_mm_std": 0.5}, "goal_err_mm") == "3.2 ± 0.5"


def test_robot_info_has_units_and_no_infinite_limits(capsys):
    assert main(["robot", "info", "hsr"]) == 0
    text = capsys.readouterr().out
    assert "inf" not in text.replace("info", "")
    assert "base_x                   unbounded (m)" in text and "base_yaw                 unbounded (rad)" in text
    assert "arm_lift_joint           [0, 0.69] m  v_max 0.2 m/s" in text  # prismatic
    assert "arm_flex_joint           [-2.62, 0] rad" in text and "rad/s" in text
    assert main(["robot", "info", "youbot", "--json"]) == 0
    data = json.loads(capsys.readouterr().out)
    assert [j["unit"] for j in data["joints"]] == ["m", "m", "rad"] + ["rad"] * 5


def test_robot_fk_takes_a_configuration_name(capsys):
    from wbqp.robots import load_robot

    assert main(["robot", "fk", "youbot", "--q", "home", "--json"]) == 0
    data = json.loads(capsys.readouterr().out)
    robot = load_robot("youbot")
    q = robot.named_configuration("home")
    np.testing.assert_allclose(data["q"], q, atol=0)
    np.testing.assert_allclose(data["position"], robot.frame_placement(q, robot.tool_frame).translation, atol=1e-12)


def test_bench_help_is_plain_text_and_bench_shows_progress(capfd):
    with pytest.raises(SystemExit):
        main(["bench", "--help"])
    text = capfd.readouterr().out
    for markup in ("``", ":mod:", ":func:", ":class:"):
        assert markup not in text
    assert "--quiet" in text and "progress" in text
    assert main(["bench", "--steps", "10"]) == 0
    assert "10/10 ticks" in capfd.readouterr().err
    assert main(["bench", "--steps", "10", "--quiet"]) == 0
    assert "ticks" not in capfd.readouterr().err
