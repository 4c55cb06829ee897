"""The sweep: every controller x primitive x goal x trial of an experiment, in parallel processes, resumable.

- **Same references, same noise**: a job's seed depends on (sweep seed, primitive index, goal, trial) only, never on
  the controller, so every controller sees the same reference and the same slip/sensor noise
  (:func:`wbqp.experiment.batch.jobs.job_seed`:
  ``SeedSequence([seed, primitive, goal, trial]).generate_state(1)[0]``).
- **Resume**: a job is finished when ``runs/<name>.npz`` is a valid run file (``load_run`` accepts it) or
  ``runs/<name>.failed.json`` records its failure; finished jobs are never redone. Files are written atomically, so an
  interrupted sweep leaves no half-written run.
- **Failures**: an exception in a run is written to ``runs/<name>.failed.json`` with its reason and never aborts the
  sweep; a run with non-finite states is kept as a run file and counted as a failed trial by the metrics.
- **Parallelism**: ``multiprocessing`` with the ``fork`` start method where it exists (the workers inherit the
  loaded modules), else ``spawn``; each worker builds the experiment once (initializer) and then runs jobs.
- **Interrupts**: Ctrl-C stops the sweep in the parent only (the workers ignore SIGINT and are terminated); a worker
  whose parent was killed exits quietly within :data:`ORPHAN_CHECK_S`.
- **Engines**: ``local`` (the pool above) or ``ray`` (Ray tasks, :mod:`wbqp.experiment.batch.ray_engine`): the
  same jobs, the same files.
- **Progress**: a bar on stderr (``[#####.....] 37/120 runs  3.2 runs/s  eta 26 s``).
"""

from __future__ import annotations

import multiprocessing as mp
import os
import signal
import sys
import threading
import time
from collections.abc import Callable, Sequence
from concurrent.futures import ProcessPoolExecutor
from dataclasses import dataclass
from pathlib import Path
from typing import Any, TextIO

from wbqp.experiment.batch.jobs import Job, JobOutcome, execute_job, is_finished

# Worker-process state: the experiment built once per process by the pool initializer.
_WORKER: dict[str, Any] = {}


#: how often [s] a worker checks that the sweep's process still exists
ORPHAN_CHECK_S = 0.2


def _init_worker(build: Callable[..., Any], build_args: tuple, runs_dir: str, token: str) -> None:
    """Pool initializer: Ctrl-C is the parent's (it stops the pool; a worker's KeyboardInterrupt traceback would
    only add noise), a worker whose parent died exits quietly at once (else it would run the queued jobs and print
    a BrokenPipeError traceback for each result it cannot send), then the experiment is built once."""
    _ignore_interrupt()
    parent = os.getppid()
    threading.Thread(target=_exit_when_orphaned, args=(parent,), daemon=True, name="wbqp-orphan-check").start()
    _WORKER["parent"] = parent
    _WORKER["exp"] = build(*build_args)
    _WORKER["runs_dir"] = Path(runs_dir)
    _WORKER["token"] = token


def _ignore_interrupt() -> None:
    signal.signal(signal.SIGINT, signal.SIG_IGN)  # Ctrl-C is the parent's: it stops the pool


def _call(task: tuple[Callable[..., Any], tuple]) -> None:
    fn, args = task
    fn(*args)


def call_in_processes(tasks: Sequence[tuple[Callable[..., Any], tuple]], workers: int = 1,
                      before_fork: Callable[[], Any] | None = None) -> None:
    """Call each (function, its arguments) of ``tasks`` for its effect (a file it writes): in up to ``workers``
    forked processes when there are several and the platform forks, as the sweep's pool does, after
    ``before_fork()`` (what the processes should inherit, e.g. an import), else here in turn. An error of a call is
    raised here, as it would be if called here, and a process that dies is an error (``BrokenProcessPool``), never
    a wait. Not for a Ray driver: its threads' locks would stay held in a fork."""
    if workers > 1 and len(tasks) > 1 and "fork" in mp.get_all_start_methods():
        if before_fork is not None:
            before_fork()
        with ProcessPoolExecutor(min(workers, len(tasks)), mp_context=mp.get_context("fork"),
                                 initializer=_ignore_interrupt) as pool:
            for _ in pool.map(_call, tasks):
                pass
        return
    for task in tasks:
        _call(task)


def _exit_when_orphaned(parent: int) -> None:
    while os.getppid() == parent:
        time.sleep(ORPHAN_CHECK_S)
    os._exit(0)  # nobody reads the results any more; a resume redoes the job


def _worker_run(job: Job) -> JobOutcome:
    out = execute_job(_WORKER["exp"], job, _WORKER["runs_dir"], _WORKER["token"])
    if os.getppid() != _WORKER["parent"]:
        os._exit(0)
    return out


class Progress:
    """A one-line progress bar on a text stream (redrawn in place on a terminal, every 10 % otherwise)."""

    def __init__(self, total: int, stream: TextIO | None = None, width: int = 30, label: str = "runs"):
        self.total, self.done, self.failed = total, 0, 0
        self.stream = stream if stream is not None else sys.stderr
        self.width, self.label = width, label
        self.t0 = time.perf_counter()
        self.tty = bool(getattr(self.stream, "isatty", lambda: False)())
        self._last_decile = -1

    def update(self, ok: bool = True) -> None:
        self.done += 1
        self.failed += 0 if ok else 1
        decile = 10 * self.done // max(self.total, 1)
        if self.tty or decile != self._last_decile or self.done == self.total:
            self._last_decile = decile
            self._draw()

    def _draw(self) -> None:
        elapsed = time.perf_counter() - self.t0
        rate = self.done / elapsed if elapsed > 0 else 0.0
        eta = (self.total - self.done) / rate if rate > 0 else 0.0
        filled = self.width * self.done // max(self.total, 1)
        bar = "#" * filled + "." * (self.width - filled)
        fail = f"  {self.failed} failed" if self.failed else ""
        line = f"[{bar}] {self.done}/{self.total} {self.label}  {rate:.1f} {self.label}/s  eta {eta:.0f} s{fail}"
        self.stream.write(("\r" + line) if self.tty else (line + "\n"))
        if self.tty and self.done == self.total:
            self.stream.write("\n")
        self.stream.flush()


@dataclass
class SweepStats:
    """What a sweep did: jobs planned, skipped (already finished), run now, failed now; wall time [s]."""

    planned: int
    skipped: int
    ran: int
    failed: int
    seconds: float

    @property
    def runs_per_second(self) -> float:
        return self.ran / self.seconds if self.seconds > 0 else float("nan")


def run_sweep(jobs: Sequence[Job], runs_dir: Path, build: Callable[..., Any], build_args: tuple,
              workers: int = 1, validate: Callable[[Path], bool] | None = None, token: str = "",
              progress: bool = True, stream: TextIO | None = None, engine: str = "local",
              address: str | None = None, on_outcome: Callable[[JobOutcome], None] | None = None) -> SweepStats:
    """Run every unfinished job; ``build(*build_args)`` makes the experiment object in each process (it must be
    importable at module level for spawn); ``validate(path)`` says whether a run file is complete and belongs to
    this configuration; ``token`` identifies the configuration in failure records; ``on_outcome(outcome)`` is
    called in this process for every job run now, as it finishes.

    ``engine="ray"`` runs the jobs as Ray tasks instead (:mod:`wbqp.experiment.batch.ray_engine`: ``build(folder,
    *build_args)`` in each Ray worker, ``address`` the cluster or None for a local instance of ``workers`` CPUs).
    """
    runs_dir.mkdir(parents=True, exist_ok=True)
    check = validate if validate is not None else (lambda p: p.is_file())
    todo = [j for j in jobs if not is_finished(runs_dir, j, check, token)]
    bar = Progress(len(todo), stream) if progress and todo else None
    t0 = time.perf_counter()
    failed = 0

    def done(out: JobOutcome) -> None:
        nonlocal failed
        failed += not out.ok
        if bar:
            bar.update(out.ok)
        if on_outcome is not None:
            on_outcome(out)

    if engine == "ray" and todo:
        from wbqp.experiment.batch.ray_engine import run_jobs

        run_jobs(todo, runs_dir, build, build_args, token, address, workers, done)
    elif workers <= 1 or len(todo) <= 1:
        exp = build(*build_args) if todo else None
        for job in todo:
            done(execute_job(exp, job, runs_dir, token))
    else:
        method = "fork" if "fork" in mp.get_all_start_methods() else "spawn"
        ctx = mp.get_context(method)
        with ctx.Pool(workers, initializer=_init_worker, initargs=(build, build_args, str(runs_dir), token)) as pool:
            for out in pool.imap_unordered(_worker_run, todo, chunksize=1):
                done(out)
    return SweepStats(len(jobs), len(jobs) - len(todo), len(todo), failed, time.perf_counter() - t0)
