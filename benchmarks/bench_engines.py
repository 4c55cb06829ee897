"""Throughput of `wbqp compare` on the local engine (a process pool of 2) and on the Ray engine (a local Ray
instance of 2 CPUs), on a fixed slice of the youBot whole-body experiment (both controllers, one primitive, every
goal, 1 trial, slip on), and Ray's overhead.

    python benchmarks/bench_engines.py [--primitive parabola] [--trials 1] [--cpus 2]

Prints runs/s of each engine (Ray's with and without the instance's start-up, which a sweep pays once), Ray's
overhead against the pool, whether the summaries and run tables are byte-identical, and the load average before
and after. Measures wall time: the figures are only meaningful on an otherwise idle machine.
"""

from __future__ import annotations

import argparse
import os
import tempfile
import time
from pathlib import Path

from wbqp.experiment.batch.ray_engine import ray_session
from wbqp.experiment.compare import CompareOptions, compare

EXPERIMENT = Path(__file__).resolve().parents[1] / "experiments" / "youbot_whole_body.yaml"


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--primitive", default="parabola")
    ap.add_argument("--trials", type=int, default=1)
    ap.add_argument("--cpus", type=int, default=2)
    args = ap.parse_args()
    base = CompareOptions(trials=args.trials, primitives=(args.primitive,), workers=args.cpus, figures=False,
                          progress=False)
    print(f"load average before: {' '.join(f'{x:.1f}' for x in os.getloadavg())}")
    with tempfile.TemporaryDirectory() as tmp:
        t0 = time.perf_counter()
        local = compare(EXPERIMENT, Path(tmp) / "local", base)
        local_wall = time.perf_counter() - t0
        t0 = time.perf_counter()
        with ray_session(None, args.cpus):
            t_init = time.perf_counter() - t0
            t1 = time.perf_counter()
            on_ray = compare(EXPERIMENT, Path(tmp) / "ray", CompareOptions(**{**base.__dict__, "engine": "ray"}))
            ray_wall = time.perf_counter() - t1
        ray_total = time.perf_counter() - t0
        same = all((Path(tmp) / "local" / f).read_bytes() == (Path(tmp) / "ray" / f).read_bytes()
                   for f in ("summary.csv", "runs.csv"))
    n = local.stats.ran
    r_local, r_ray, r_ray_total = n / local_wall, on_ray.stats.ran / ray_wall, on_ray.stats.ran / ray_total
    print(f"local pool of {args.cpus}: {n} runs in {local_wall:.1f} s = {r_local:.3f} runs/s")
    print(f"ray, {args.cpus} CPUs: {on_ray.stats.ran} runs in {ray_wall:.1f} s = {r_ray:.3f} runs/s "
          f"(+ {t_init:.1f} s ray.init: {r_ray_total:.3f} runs/s)")
    print(f"ray overhead vs the pool: {100 * (r_local / r_ray - 1):+.1f} % (with ray.init: "
          f"{100 * (r_local / r_ray_total - 1):+.1f} %); summary.csv and runs.csv identical: {same}")
    print(f"load average after: {' '.join(f'{x:.1f}' for x in os.getloadavg())}")


if __name__ == "__main__":
    main()
