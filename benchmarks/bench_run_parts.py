"""Where one closed-loop run of `wbqp compare` spends its time: CPU seconds per run and microseconds per tick of each
part of the loop (the resolver, the ground truth, the laser, the executor, the simulator, the record) and of what a
sweep worker does around it (the plan, the run file, its read-back), on runs of the youBot whole-body experiment.

    python benchmarks/bench_run_parts.py [--controller baseline|qp] [--runs 7]

Each part is timed by wrapping its function with the thread's CPU clock (``time.thread_time``: robust against
other processes on the machine; each wrapped call adds about 1 us). The runs are every third job of trial 0, after
one warm-up run (the kernels loaded, the caches warm). "loop, rest" is the loop's own work: the run minus its parts.
"""

from __future__ import annotations

import argparse
import collections
import tempfile
import time
from collections.abc import Callable
from pathlib import Path
from typing import Any

from wbqp.control import loop, runfile
from wbqp.experiment import compare, run
from wbqp.experiment.batch.jobs import plan_jobs
from wbqp.experiment.spec import load_experiment
from wbqp.robots import model
from wbqp.sim import distances, scanner, simulator

EXPERIMENT = Path(__file__).resolve().parents[1] / "experiments" / "youbot_whole_body.yaml"

#: (object, attribute, label): the parts inside the loop
LOOP_PARTS = [
    (loop, "safe_solve", "resolver (with the input checks)"),
    (distances.CollisionDistances, "group_minima", "ground truth: coal groups"),
    (distances.FootprintClearance, "min_distance", "ground truth: footprint"),
    (scanner.RobotScanner, "scan", "laser scan"),
    (loop, "safe_command", "executor"),
    (simulator.Simulator, "step", "simulator step"),
    (loop.BelievedHits, "__call__", "believed hits"),
    (loop.Recorder, "tick", "recorder"),
    (loop, "pose7", "tool poses"),
    (loop.StallWatch, "stalled", "stall watch"),
    (model.RobotModel, "frame_placement", "tool forward kinematics"),
]
#: the parts around the loop, once per run
RUN_PARTS = [
    (run, "plan", "plan"),
    (run, "seeded_simulation", "simulator set-up"),
    (run, "ground_truth", "ground truth set-up"),
    (compare, "arm_s_min", "s_min of every tick (after the run)"),
    (runfile, "save_run", "run file"),
    (compare, "read_summary", "run file read back, metrics"),
]


def _wrap(obj: Any, name: str, label: str, acc: dict[str, float], calls: collections.Counter) -> None:
    fn: Callable[..., Any] = getattr(obj, name)

    def timed(*args: Any, **kwargs: Any) -> Any:
        t0 = time.thread_time()
        try:
            return fn(*args, **kwargs)
        finally:
            acc[label] += time.thread_time() - t0
            calls[label] += 1

    setattr(obj, name, timed)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--controller", default="qp", choices=("baseline", "qp"))
    ap.add_argument("--runs", type=int, default=7)
    args = ap.parse_args()
    acc: dict[str, float] = collections.defaultdict(float)
    calls: collections.Counter = collections.Counter()
    for obj, name, label in [*LOOP_PARTS, *RUN_PARTS, (run, "run_loop", "loop"),
                             (compare.SweepExperiment, "run_job", "run (worker's job)")]:
        _wrap(obj, name, label, acc, calls)
    exp = load_experiment(EXPERIMENT)
    files = compare.controller_files(exp, exp.controllers)
    worker = compare.SweepExperiment(str(EXPERIMENT), False, "bench", files)
    jobs = [j for j in plan_jobs(list(files), [(p.name, p.goals.shape[0]) for p in exp.primitives], 1, 0)
            if j.controller == args.controller][::3][:args.runs]
    with tempfile.TemporaryDirectory() as tmp:
        worker.run_job(jobs[0], Path(tmp) / "warm.npz")
        acc.clear()
        calls.clear()
        ticks = 0
        for job in jobs:
            path = Path(tmp) / f"{job.name}.npz"
            worker.run_job(job, path)
            ticks += runfile.load_run(path)["t"].shape[0]
    n = len(jobs)
    parts = [label for _, _, label in LOOP_PARTS]
    rest = acc["loop"] - sum(acc[p] for p in parts)  # the loop's own forward kinematics is a part
    rows = [*((p, acc[p]) for p in parts), ("loop, rest", rest), ("loop", acc["loop"]),
            *((label, acc[label]) for _, _, label in RUN_PARTS), ("run (worker's job)", acc["run (worker's job)"])]
    print(f"{args.controller}: {n} runs, {ticks} ticks ({ticks / n:.0f} per run), CPU time")
    print(f"{'part':40s} {'s/run':>8s} {'us/tick':>8s} {'calls/run':>10s}")
    for label, seconds in rows:
        print(f"{label:40s} {seconds / n:8.3f} {1e6 * seconds / ticks:8.1f} {calls[label] / n:10.0f}")
    outside = acc["run (worker's job)"] - acc[parts[0]]
    print(f"outside the resolver: {outside / n:.3f} s/run, {1e6 * outside / ticks:.1f} us/tick")


if __name__ == "__main__":
    main()
