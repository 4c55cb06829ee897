"""Sweep throughput of `wbqp compare` (runs per second) with 1 and 2 worker processes, on a fixed slice of the
youBot whole-body experiment (both controllers, every primitive and goal, 1 trial, slip on), and the time the
README's main command would take at that rate.

    python benchmarks/bench_experiment.py [--trials 1]

Prints runs/s for 1 and 2 workers, the parallel speed-up (the peer: the same sweep on 1 worker) and whether the
two summaries are byte-identical. Measures wall time, so run it on an otherwise idle machine.
"""

from __future__ import annotations

import argparse
import tempfile
import time
from pathlib import Path

from wbqp.experiment.compare import CompareOptions, compare
from wbqp.experiment.spec import load_experiment

EXPERIMENT = Path(__file__).resolve().parents[1] / "experiments" / "youbot_whole_body.yaml"


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--trials", type=int, default=1)
    args = ap.parse_args()
    rates, texts = {}, {}
    with tempfile.TemporaryDirectory() as tmp:
        for workers in (1, 2):
            out = Path(tmp) / f"w{workers}"
            t0 = time.perf_counter()
            res = compare(EXPERIMENT, out, CompareOptions(trials=args.trials, workers=workers, figures=False,
                                                          progress=False))
            wall = time.perf_counter() - t0
            rates[workers] = res.stats.ran / wall
            texts[workers] = (out / "summary.csv").read_bytes()
            print(f"workers {workers}: {res.stats.ran} runs in {wall:.1f} s = {rates[workers]:.2f} runs/s "
                  f"(sweep only: {res.stats.runs_per_second:.2f} runs/s)")
    exp = load_experiment(EXPERIMENT)
    full = sum(p.goals.shape[0] for p in exp.primitives) * len(exp.controllers) * \
        exp.compare.trials
    print(f"speed-up 2 vs 1 workers: {rates[2] / rates[1]:.2f}x; summaries identical: {texts[1] == texts[2]}")
    print(f"main command ({full} runs, default trials) at the 2-worker rate: {full / rates[2]:.0f} s")


if __name__ == "__main__":
    main()
