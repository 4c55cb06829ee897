"""Per-tick costs of the control side, next to named peers measured in the same run:

  * the baseline resolver (split + WDLS, one SVD) vs the QP resolver (``qp_youbot.yaml``) on the same inputs, and vs
    the FK + Jacobian alone (``RobotModel.update`` + cached Jacobian, which the baseline does inside);
  * ``wdls`` (the pure function) vs ``numpy.linalg.pinv`` of the same weighted 6 x 5 Jacobian;
  * one whole closed-loop tick of ``wbqp run`` (youBot whole-body parabola g5 without slip, in the walled scene of
    youbot_whole_body.yaml, after a warm-up run) minus the resolver: the loop's own overhead (scan, executor, two FK
    for the true/believed poses, ground-truth clearances, recording, simulator step).

Figures are medians and 95th percentiles of single calls [us]. Run: ``python benchmarks/bench_control.py``.
"""

from __future__ import annotations

import argparse
import time
from pathlib import Path

import numpy as np

from wbqp.control.baseline.wdls import wdls
from wbqp.control.interface import ResolverInput
from wbqp.control.registry import controller_path, load_controller
from wbqp.experiment.run import run_experiment
from wbqp.experiment.spec import load_experiment

EXP = Path(__file__).resolve().parents[1] / "experiments" / "youbot_whole_body_noslip.yaml"


def _timeit(fn, repeat: int) -> tuple[float, float]:
    t = np.empty(repeat)
    for k in range(repeat):
        t0 = time.perf_counter()
        fn()
        t[k] = time.perf_counter() - t0
    return float(np.median(t) * 1e6), float(np.percentile(t, 95) * 1e6)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeat", type=int, default=2000)
    args = parser.parse_args()
    exp = load_experiment(EXP)
    robot = exp.robot
    q = exp.q_start.copy()
    inp = ResolverInput(0.0, 0.01, q, np.zeros(robot.nq), np.array([0.03, 0.02, -0.01, 0, 0, 0]), np.zeros(3),
                        np.eye(3))
    rows = []
    for name in ("baseline", "qp"):
        res, _ = load_controller(controller_path(name, robot.name), robot)
        res.reset(q)
        rows.append((f"resolver {name}", *_timeit(lambda r=res: r.solve(inp), args.repeat)))
    fid = robot.frame_id(robot.tool_frame)
    rows.append(("FK + Jacobian (peer)", *_timeit(lambda: (robot.update(q), robot.frame_jacobian_cached(fid)),
                                                   args.repeat)))
    J = robot.frame_jacobian(q)[:, 3:]
    Wx, Wq = np.diag([1.0, 1, 1, 0, 0, 0]), np.eye(5)
    v = np.ones(6)
    rows.append(("wdls 6x5", *_timeit(lambda: wdls(J, v, Wx, Wq, 0.01), args.repeat)))
    rows.append(("numpy pinv 6x5 (peer)", *_timeit(lambda: np.linalg.pinv(Wx @ J @ Wq) @ v, args.repeat)))
    exp = exp.with_run(max_time=5.0)
    run_experiment(exp, "baseline_youbot_production", goal=4)  # warm-up: imports, planning caches
    t0 = time.perf_counter()
    res, arrays, _ = run_experiment(exp, "baseline_youbot_production", goal=4)
    wall = (time.perf_counter() - t0) / res.ticks * 1e6
    resolver = float(np.mean(arrays["tick_us"]))
    print(f"{'what':28s} {'median us':>10s} {'p95 us':>10s}")
    for name, med, p95 in rows:
        print(f"{name:28s} {med:10.1f} {p95:10.1f}")
    print(f"closed-loop tick (wbqp run, {res.ticks} ticks, incl. planning): {wall:.1f} us; resolver mean "
          f"{resolver:.1f} us; loop overhead {wall - resolver:.1f} us ({(wall - resolver) / resolver:.2f} x the resolver)")
    print(f"baseline / qp median ratio: {rows[0][1] / rows[1][1]:.2f}")


if __name__ == "__main__":
    main()
