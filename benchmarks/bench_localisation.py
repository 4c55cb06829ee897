"""Per-scan and per-tick costs of the map, localisation and obstacle-grid kernels (issue 23), with and without the JIT.

Inputs are recorded resolver states (``wbqp bench --save-states`` files, or recorded here from a seeded run):
``hsr_pick_place`` with ``qp_hsr`` (721-beam laser) and ``youbot_whole_body`` with ``qp_youbot`` (150 beams). The
experiment's scene is rasterised at the scanner's height (``wbqp map``'s default 0.02 m) and each tick's scan:

* **matcher**: :meth:`ScanMatcher.match` from the tick's believed base pose (odometry), one call per scan;
* **localiser**: :meth:`Localiser.update` (predict + match + fuse) per tick;
* **obstacle grid**: :meth:`ObstacleGrid.update` + :meth:`ObstacleGrid.sector_points` (d_i 0.3 m, 8 sectors, the
  shipped base-damper settings) per tick: the memory and the reduction the HSR's base-obstacle phase will use.

Figures: median and p99 [us] of single calls after the first; the first call (**cold start**) separately, in a
fresh process: with an empty cache folder (numba compiles) and again with the cache it left (numba loads). Without
the JIT (``WBQP_JIT=0``, the Python reference) only the first ``--ticks-reference`` ticks are timed (it is slow).
Run: ``python benchmarks/bench_localisation.py [--states-hsr F] [--states-youbot F]``.
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
CASES = {"hsr": ("experiments/hsr_pick_place.yaml", "qp_hsr"),
         "youbot": ("experiments/youbot_whole_body.yaml", "qp_youbot")}


def _states(robot_name: str, path: str | None, ticks: int):
    """(experiment, recorded states) of the case (module docstring), loaded or recorded (seed 0)."""
    from wbqp.bench.states import load_states, record_states
    from wbqp.control.registry import controller_path
    from wbqp.experiment.spec import load_experiment

    exp_path, config = CASES[robot_name]
    exp = load_experiment(ROOT / exp_path)
    if path:
        return exp, load_states(path, exp.robot).head(ticks)
    return exp, record_states(exp, controller_path(config, exp.robot.name), ticks=ticks)


def measure(robot_name: str, states_path: str | None, ticks: int) -> dict:
    """Time the three parts on the case's states (module docstring); returns the figures [us] and the first
    calls' times."""
    from wbqp import jit
    from wbqp.scan.localiser import Localiser
    from wbqp.scan.matcher import ScanMatcher
    from wbqp.scan.obstacle_grid import ObstacleGrid
    from wbqp.sim.scanner import RobotScanner
    from wbqp.world.distance import DistanceField
    from wbqp.world.raster import rasterise

    exp, states = _states(robot_name, states_path, ticks)
    robot = exp.robot
    spec = robot.scanner
    rs = RobotScanner(robot, exp.scene)
    first = {}
    t0 = time.perf_counter()
    field = DistanceField(rasterise(rs.scanner.section, 0.02))
    first["distance field"] = time.perf_counter() - t0
    matcher = ScanMatcher(field, spec.range_min, spec.range_max)
    grid = ObstacleGrid(robot.footprint, rs.scanner.angles, rs.offset, spec.range_min, spec.range_max)
    loc = Localiser(matcher, rs.offset)
    ins = states.inputs
    loc.reset(ins[0].q[:3])
    out = {"match": [], "localiser": [], "grid": []}
    for k, inp in enumerate(ins):
        q, ranges, angles = inp.q, inp.scan_ranges, inp.scan_angles
        t0 = time.perf_counter()
        matcher.match(ranges, angles, rs.offset, q[:3])
        t1 = time.perf_counter()
        loc.update(inp.t, q[:3], ranges, angles, scan_stamp=inp.t)
        t2 = time.perf_counter()
        grid.update(inp.t, q[:3], ranges)
        grid.sector_points(q[:3], 0.3, 8)
        t3 = time.perf_counter()
        for key, dt in (("match", t1 - t0), ("localiser", t2 - t1), ("grid", t3 - t2)):
            if k == 0:
                first[key] = dt
            else:
                out[key].append(dt)
    figures = {key: (float(np.median(v) * 1e6), float(np.percentile(v, 99) * 1e6)) for key, v in out.items()}
    return {"figures": figures, "first": {k: v * 1e6 for k, v in first.items()}, "ticks": len(ins),
            "jit": jit.describe(), "points": grid.count}


def _child(robot_name: str, states: str | None, ticks: int, env: dict[str, str]) -> dict:
    code = (f"import json, sys; sys.path.insert(0, {str(Path(__file__).parent)!r}); import bench_localisation as b; "
            f"print(json.dumps(b.measure({robot_name!r}, {states!r}, {ticks})))")
    res = subprocess.run([sys.executable, "-c", code], env=env, capture_output=True, text=True, check=True)
    return json.loads(res.stdout.strip().splitlines()[-1])


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--states-hsr", default=None, help="states file of hsr_pick_place (default: record)")
    parser.add_argument("--states-youbot", default=None, help="states file of youbot_whole_body (default: record)")
    parser.add_argument("--ticks", type=int, default=1500, help="ticks timed with the JIT (default 1500)")
    parser.add_argument("--ticks-reference", type=int, default=60, help="ticks timed without it (default 60)")
    args = parser.parse_args()
    states = {"hsr": args.states_hsr, "youbot": args.states_youbot}
    with tempfile.TemporaryDirectory() as tmp:
        if not any(states.values()):  # record once, share with the child processes
            for name in CASES:
                _, st = _states(name, None, args.ticks)
                states[name] = str(Path(tmp) / f"{name}.npz")
                st.save(states[name])
        for name in CASES:
            cache = str(Path(tmp) / f"cache_{name}")
            env = dict(os.environ, NUMBA_CACHE_DIR=cache)
            compiled = _child(name, states[name], args.ticks, env)
            loaded = _child(name, states[name], 5, env)
            reference = _child(name, states[name], args.ticks_reference, dict(os.environ, WBQP_JIT="0"))
            print(f"{name} ({CASES[name][0]}, {compiled['ticks']} ticks; {compiled['points']} grid points at the "
                  f"end; {compiled['jit']})")
            for key, label in (("match", "matcher per scan"), ("localiser", "localiser update per tick"),
                               ("grid", "obstacle grid update + sector query per tick")):
                jm, jp = compiled["figures"][key]
                rm, rp = reference["figures"][key]
                print(f"  {label:<46} JIT median {jm:8.1f} us  p99 {jp:8.1f} us   | Python reference median "
                      f"{rm:10.1f} us  p99 {rp:10.1f} us")
            for key, label in (("distance field", "distance field build"), ("match", "first match"),
                               ("grid", "first grid update + query")):
                print(f"  cold start, {label:<30} compile {compiled['first'][key] / 1e3:8.1f} ms   cache load "
                      f"{loaded['first'][key] / 1e3:8.1f} ms   Python {reference['first'][key] / 1e3:8.1f} ms")


if __name__ == "__main__":
    main()
