"""Sweep runner: same seeds for every controller, failures recorded, resume, deterministic summary CSV."""

from __future__ import annotations

import io
from pathlib import Path
from typing import ClassVar

import numpy as np

from wbqp.control.runfile import load_run, save_run
from wbqp.experiment.analysis.metrics import run_metrics
from wbqp.experiment.analysis.summary import SUMMARY_COLUMNS, RunRecord, csv_text, summarize
from wbqp.experiment.batch.jobs import job_seed, plan_jobs, read_failure
from wbqp.experiment.batch.runner import Progress, run_sweep


class FakeExperiment:
    """Writes a small synthetic run whose noise comes from the job seed; 'bad' controller fails on goal 1."""

    calls: ClassVar[list[str]] = []

    def run_job(self, job, path: Path) -> str:
        FakeExperiment.calls.append(job.name)
        if job.controller == "bad" and job.goal == 1:
            raise RuntimeError("solver exploded")
        rng = np.random.default_rng(job.seed)
        T = 50
        t = np.arange(T) * 0.01
        q = np.zeros((T, 4))
        q[:, 0] = np.linspace(0, 0.1, T)
        ee = np.zeros((T, 7))
        ee[:, 0] = q[:, 0] + 0.3 + rng.normal(0, 0.001, T)
        ee[:, 6] = 1.0
        arrays = {"t": t, "q_true": q, "q_odom": q, "qd_cmd": np.gradient(q, 0.01, axis=0), "ee_true": ee,
                  "ee_believed": ee, "ee_ref": ee, "status": np.zeros(T, np.int8), "tick_us": rng.random(T),
                  "planned_path": np.column_stack([np.linspace(0.3, 0.4, T), np.zeros(T), np.zeros(T)]),
                  "goal": np.array([0.4, 0.0, 0.0])}
        save_run(path, arrays, {"controller": job.controller, "seed": job.seed})
        return f"ran {job.name}"


def _build() -> FakeExperiment:
    return FakeExperiment()


def _valid(p: Path) -> bool:
    try:
        load_run(p)
    except Exception:  # noqa: BLE001
        return False
    return True


def _records(runs: Path, jobs) -> list[RunRecord]:
    out = []
    for j in jobs:
        rec = RunRecord("fake", "bot", j.controller, j.primitive, j.goal + 1, j.trial, j.seed)
        reason = read_failure(runs / f"{j.name}.failed.json")
        if reason is not None:
            rec.failed, rec.reason = True, reason
        else:
            rec.metrics = run_metrics(load_run(runs / f"{j.name}.npz"))
        out.append(rec)
    return out


def test_seeds_do_not_depend_on_the_controller() -> None:
    jobs = plan_jobs(["a", "b"], [("p", 2), ("q", 1)], trials=2, seed=7)
    assert len(jobs) == 2 * 3 * 2
    by = {}
    for j in jobs:
        by.setdefault((j.primitive, j.goal, j.trial), set()).add(j.seed)
    assert all(len(s) == 1 for s in by.values())
    assert len({next(iter(s)) for s in by.values()}) == len(by)
    assert job_seed(7, 0, 0, 0) != job_seed(8, 0, 0, 0)


def test_failure_recorded_sweep_continues_and_resume_skips_finished(tmp_path: Path) -> None:
    jobs = plan_jobs(["good", "bad"], [("p", 2)], trials=2, seed=1)
    runs = tmp_path / "runs"
    FakeExperiment.calls = []
    stats = run_sweep(jobs[:5], runs, _build, (), workers=1, validate=_valid, stream=io.StringIO())
    assert stats.ran == 5 and stats.failed == 1
    assert "solver exploded" in read_failure(runs / "bad__p__g2__t00.failed.json")
    # "interrupted" after 5 jobs; a half-written file from the crash must not count as finished
    (runs / f"{jobs[5].name}.npz").write_bytes(b"garbage")
    FakeExperiment.calls = []
    stats = run_sweep(jobs, runs, _build, (), workers=1, validate=_valid, stream=io.StringIO())
    assert stats.skipped == 5 and stats.ran == 3
    assert FakeExperiment.calls == [j.name for j in jobs[5:]]


def test_parallel_sweep_gives_the_same_summary_bytes(tmp_path: Path) -> None:
    jobs = plan_jobs(["good", "bad"], [("p", 2)], trials=3, seed=5)
    texts = []
    for name, workers in (("one", 1), ("two", 2)):
        runs = tmp_path / name
        run_sweep(jobs, runs, _build, (), workers=workers, validate=_valid, stream=io.StringIO())
        texts.append(csv_text(summarize(_records(runs, jobs)), SUMMARY_COLUMNS))
    assert texts[0] == texts[1]
    lines = texts[0].splitlines()
    assert lines[0].startswith("experiment,robot,controller,primitive,goal,trials,failures,success_rate")
    bad_g1 = next(line for line in lines if line.startswith("fake,bot,bad,p,2,"))
    assert bad_g1.split(",")[5:8] == ["3", "3", "0"]  # 3 trials, 3 failures, success 0


def test_every_outcome_reaches_the_driver_with_what_run_job_returned(tmp_path: Path) -> None:
    jobs = plan_jobs(["good", "bad"], [("p", 2)], trials=2, seed=3)
    for workers in (1, 2):
        got = []
        run_sweep(jobs, tmp_path / f"w{workers}", _build, (), workers=workers, validate=_valid,
                  stream=io.StringIO(), on_outcome=got.append)
        assert sorted(o.job.name for o in got) == sorted(j.name for j in jobs)
        for o in got:
            failed = o.job.controller == "bad" and o.job.goal == 1
            assert o.ok is not failed
            assert o.result == (None if failed else f"ran {o.job.name}")


def test_progress_bar_reports_counts_and_failures() -> None:
    s = io.StringIO()
    bar = Progress(4, s)
    for ok in (True, False, True, True):
        bar.update(ok)
    text = s.getvalue()
    assert "4/4 runs" in text and "1 failed" in text
