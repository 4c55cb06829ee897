"""Learn + rollout time of wbqp.dmp against pydmps 0.2 on the same inputs (3 dofs, dt 0.001).

Prints, per n_bfs (50, 2000, 10000): the median time of pydmps and of wbqp (learn, rollout, total), the ratio,
and the largest difference between the two rolled-out positions. Run: ``python benchmarks/bench_dmp.py``.
"""

from __future__ import annotations

import argparse
import time

import numpy as np
import pydmps

from wbqp.dmp import DiscreteDMP


def demo(n: int = 200) -> np.ndarray:
    """A 3-dof demo (n, 3) sampled on [0, 1]."""
    s = np.linspace(0.0, 1.0, n)
    return np.stack((np.sin(5 * s), s**2, 0.3 * np.cos(3 * s) + 0.1 * np.sin(11 * s)), axis=1)


def time_pydmps(y: np.ndarray, n_bfs: int, dt: float) -> tuple[float, float, np.ndarray]:
    ref = pydmps.DMPs_discrete(n_dmps=y.shape[1], n_bfs=n_bfs, dt=dt)
    t0 = time.perf_counter()
    ref.imitate_path(y.T.copy())
    t1 = time.perf_counter()
    path, _, _ = ref.rollout()
    t2 = time.perf_counter()
    return t1 - t0, t2 - t1, path


def time_wbqp(y: np.ndarray, n_bfs: int, dt: float) -> tuple[float, float, np.ndarray]:
    dmp = DiscreteDMP(n_bfs=n_bfs, dt=dt)
    t0 = time.perf_counter()
    dmp.fit(y)
    t1 = time.perf_counter()
    path = dmp.rollout().y
    t2 = time.perf_counter()
    return t1 - t0, t2 - t1, path


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeats", type=int, default=3)
    parser.add_argument("--dt", type=float, default=0.001)
    args = parser.parse_args()
    y = demo()
    time_pydmps(y, 10, args.dt)  # warm-up: scipy.interpolate import, caches
    time_wbqp(y, 10, args.dt)
    print(f"learn + rollout, 3 dofs, dt {args.dt}, median of {args.repeats} (ms)")
    print(f"{'n_bfs':>6} | {'pydmps learn':>12} {'roll':>8} {'total':>8} | {'wbqp learn':>10} {'roll':>7} "
          f"{'total':>7} | {'ratio':>6} | max |y_wbqp - y_pydmps|")
    for n_bfs in (50, 2000, 10000):
        ref = [time_pydmps(y, n_bfs, args.dt) for _ in range(args.repeats)]
        ours = [time_wbqp(y, n_bfs, args.dt) for _ in range(args.repeats)]
        rl, rr = (np.median([r[i] for r in ref]) * 1e3 for i in (0, 1))
        ol, orr = (np.median([r[i] for r in ours]) * 1e3 for i in (0, 1))
        dev = float(np.abs(ref[0][2] - ours[0][2]).max())
        print(f"{n_bfs:>6} | {rl:>12.2f} {rr:>8.2f} {rl + rr:>8.2f} | {ol:>10.2f} {orr:>7.2f} {ol + orr:>7.2f} | "
              f"{(rl + rr) / (ol + orr):>5.1f}x | {dev:.2e}")


if __name__ == "__main__":
    main()
