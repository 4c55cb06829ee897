"""The jobs of a sweep and what one job leaves: its name and noise seed, its run file or failure record, and
:func:`execute_job` (one job in this process). The local pool (:mod:`wbqp.experiment.batch.runner`) and the Ray
engine (:mod:`wbqp.experiment.batch.ray_engine`) both run jobs with it.
"""

from __future__ import annotations

import json
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from wbqp.io import write_json_atomic


@dataclass(frozen=True)
class Job:
    """One run of one controller on one (primitive, goal, trial); ``goal`` is the 0-based index (file names and
    tables number goals from 1, as the thesis does: g1..g5)."""

    controller: str
    primitive: str
    primitive_index: int
    goal: int
    trial: int
    seed: int

    @property
    def name(self) -> str:
        return f"{self.controller}__{self.primitive}__g{self.goal + 1}__t{self.trial:02d}"


def job_seed(seed: int, primitive_index: int, goal: int, trial: int) -> int:
    """Noise seed of a (primitive, goal, trial), the same for every controller (32-bit, from a SeedSequence)."""
    return int(np.random.SeedSequence([seed, primitive_index, goal, trial]).generate_state(1)[0])


def plan_jobs(controllers: Sequence[str], primitives: Sequence[tuple[str, int]], trials: int, seed: int,
              goals: Sequence[int] | None = None) -> list[Job]:
    """All jobs, ordered trial-major so that a partial sweep already covers every controller and goal.

    ``primitives``: (name, number of goals) in experiment order; ``goals``: restrict to these goal indices.
    """
    jobs = []
    for trial in range(trials):
        for p_index, (prim, n_goals) in enumerate(primitives):
            for g in range(n_goals):
                if goals is not None and g not in goals:
                    continue
                for c in controllers:
                    jobs.append(Job(c, prim, p_index, g, trial, job_seed(seed, p_index, g, trial)))
    return jobs


def run_path(runs_dir: Path, job: Job) -> Path:
    return runs_dir / f"{job.name}.npz"


def failure_path(runs_dir: Path, job: Job) -> Path:
    return runs_dir / f"{job.name}.failed.json"


def read_failure(path: Path, token: str = "") -> str | None:
    """The recorded reason of a failed job, or None when the file is absent, unreadable or was written for another
    configuration (its ``token`` differs)."""
    try:
        data = json.loads(path.read_text(encoding="utf-8"))
    except (OSError, ValueError):
        return None
    if not isinstance(data, dict) or data.get("token", "") != token:
        return None
    return str(data.get("reason", ""))


def is_finished(runs_dir: Path, job: Job, validate: Callable[[Path], bool], token: str = "") -> bool:
    """True when the job has a valid run file or a failure record of the same configuration ``token``."""
    p = run_path(runs_dir, job)
    if p.is_file() and validate(p):
        return True
    return read_failure(failure_path(runs_dir, job), token) is not None


@dataclass
class JobOutcome:
    """What one job did: ok or its failure's reason, its wall time [s], and what the experiment's ``run_job``
    returned (``result``; None for a failure): whatever the driver wants from the run without reading its file
    again (``wbqp compare``: the run's metrics and its arrays for the figures, computed where it ran)."""

    job: Job
    ok: bool
    reason: str
    seconds: float
    result: Any = None


def execute_job(exp: Any, job: Job, runs_dir: Path, token: str = "") -> JobOutcome:
    """Run one job with ``exp.run_job(job, path)`` (which writes the run file; what it returns is the outcome's
    ``result``); an exception becomes a failure record. Never raises except for KeyboardInterrupt/SystemExit."""
    t0 = time.perf_counter()
    try:
        result = exp.run_job(job, run_path(runs_dir, job))
        return JobOutcome(job, True, "", time.perf_counter() - t0, result)
    except Exception as exc:  # noqa: BLE001 - a failed run is data, the sweep goes on
        reason = f"{type(exc).__name__}: {exc}"
        write_json_atomic(failure_path(runs_dir, job),
                          {"job": job.name, "reason": reason, "seed": job.seed, "token": token})
        return JobOutcome(job, False, reason, time.perf_counter() - t0)
