"""ROS 2 latency at 100 Hz: ``wbqp ros sim`` (real time, the simulation rate of youbot_whole_body: dt 0.01 s) and
``wbqp ros controller`` (``sync: latest``, default timeout) as two processes on a private graph, one goal of
youbot_whole_body (parabola, goal 0), for each resolver.

Printed per resolver [us]: the controller's time from the joint-state callback's entry to its last command published
(median, p99, max over the run's ticks), the simulator's round trip from its joint-state publish to the stamped
command back (two DDS hops plus that), and the number of ticks. Needs the extra ``wbqp[ros]``.
Run: ``python benchmarks/bench_ros.py [--controllers baseline qp]``.
"""

from __future__ import annotations

import argparse
import json
import tempfile
import time
from pathlib import Path

import yaml

from wbqp.dmp.library import Library
from wbqp.experiment.plan import plan
from wbqp.experiment.spec import load_experiment
from wbqp.ros.probe import Probe, isolated_env, start, stop

EXP = Path(__file__).resolve().parents[1] / "experiments" / "youbot_whole_body.yaml"


def measure(controller: str, tmp: Path) -> dict:
    exp = load_experiment(EXP)
    pl = plan(exp, 0, 0)
    pl.dmp.name = "parabola"
    Library(tmp / "lib").add(pl.dmp)
    prim = exp.primitive(0)
    params = {"tool_frame": exp.robot.tool_frame, "executor": dict(exp.executor.data), "scene": str(exp.scene.file),
              "rollout": {"tau": prim.dmp.tau, "duration": prim.dmp.duration}}
    (tmp / "params.yaml").write_text(yaml.safe_dump(params))
    env = isolated_env()
    with open(tmp / f"{controller}.log", "w") as log:
        sim = start(["ros", "sim", "--experiment", str(EXP)], env, log)
        ctl = start(["ros", "controller", "--robot", "youbot", "--controller", controller, "--library",
                     str(tmp / "lib"), "--params", str(tmp / "params.yaml")], env, log)
        probe = Probe(env)
        try:
            if not probe.wait_for_controller(300):
                raise RuntimeError(f"the controller did not come up (see {tmp / f'{controller}.log'})")
            probe.send_goal(pl.goal)
            probe.spin_until(lambda: {"reached", "stopped"} & set(probe.states()), 300)
        finally:
            probe.close()
            _, out_c = stop(ctl)
            _, out_s = stop(sim)
    return {"controller": json.loads(out_c.splitlines()[-1]), "sim": json.loads(out_s.splitlines()[-1]),
            "stale": probe.states().count("stale")}


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--controllers", nargs="+", default=["baseline", "qp"])
    args = ap.parse_args()
    print(f"{'resolver':10s} {'ticks':>6s} {'in->out median':>15s} {'p99':>8s} {'max':>8s} "
          f"{'round trip median':>18s} {'p99':>8s} {'stale':>6s} outcome")
    for name in args.controllers:
        with tempfile.TemporaryDirectory() as tmp:
            t0 = time.monotonic()
            r = measure(name, Path(tmp))
        lat, rtt = r["controller"]["latency_us"], r["sim"]["round_trip_us"]
        print(f"{name:10s} {lat['n']:6d} {lat.get('median', float('nan')):15.0f} {lat.get('p99', float('nan')):8.0f} "
              f"{lat.get('max', float('nan')):8.0f} {rtt.get('median', float('nan')):18.0f} "
              f"{rtt.get('p99', float('nan')):8.0f} {r['stale']:6d} {r['controller']['outcomes']} "
              f"({time.monotonic() - t0:.0f} s)", flush=True)


if __name__ == "__main__":
    main()
