"""Per-tick costs of the MuJoCo backend (wbqp.sim.physics) beside the kinematic simulator's, on a shipped scene.

Each figure is the median and the 95th percentile of single calls [us], next to its kinematic peer measured in the
same run:
  * a simulator step (items 1-6 of wbqp.sim.simulator, then dt / timestep engine steps and one ``mj_forward``) vs
    the kinematic step;
  * a base scan (``mj_multiRay`` over the spec's beams, then noise, window, dropout) vs wbqp's vectorised scan;
  * the ground truth of a tick (contacts with their forces and ``mj_geomDistance`` over every robot-scene geom
    pair) vs the kinematic ground truth (footprint clearance + coal distances of the arm shapes);
  * a bare ``mj_step`` of the same model, for reference.

Run: ``python benchmarks/bench_physics.py [--repeat N]`` (needs the mujoco extra).
"""

from __future__ import annotations

import argparse
import dataclasses
from pathlib import Path

import numpy as np
from bench_sim import (
    timed,  # the same timing loop as the kinematic peers (run as a script: its folder is on sys.path)
)

from wbqp.robots import load_robot
from wbqp.sim.distances import CollisionDistances, FootprintClearance
from wbqp.sim.physics import PhysicsScanner, PhysicsSimulator, PhysicsTruth
from wbqp.sim.scanner import RobotScanner
from wbqp.sim.simulator import PseudoVelocity, SimConfig, Simulator, Slip
from wbqp.world.scene import Scene

SCENES = Path(__file__).resolve().parents[1] / "experiments" / "scenes"
CASES = (("youbot", "youbot_whole_body.yaml"), ("hsr", "hsr_pick_place.yaml"))


def row(label: str, figures: tuple[float, float], peer: tuple[float, float] | None = None) -> None:
    ratio = f"   {figures[0] / peer[0]:.3g} x the kinematic peer" if peer else ""
    print(f"  {label:<52} median {figures[0]:9.2f} us   p95 {figures[1]:9.2f} us{ratio}")


def bench(name: str, scene_file: str, repeat: int) -> None:
    robot = load_robot(name)
    scene = Scene.from_yaml(SCENES / scene_file)
    cfg = SimConfig(pseudo_velocity=PseudoVelocity(2, 0.0005), slip=Slip((0.03,) * 3, (0.003,) * 3, 0))
    q0 = robot.neutral()
    kin = Simulator.for_robot(robot, cfg, q0)
    phy = PhysicsSimulator(robot, scene, dataclasses.replace(cfg, backend="mujoco"), q0)
    rng = np.random.default_rng(0)
    cmds = 0.05 * rng.standard_normal((64, robot.nq))
    k = [0]

    def step(sim):
        sim.step(cmds[k[0] % 64])
        k[0] += 1

    eng = phy.engine
    print(f"{name} in {scene_file}: {eng.model.ngeom} geoms ({len(eng.robot_geoms)} robot, {len(eng.scene_geoms)} "
          f"scene), {eng.substeps} engine steps of {eng.model.opt.timestep * 1e3:.1f} ms per tick")
    ks = timed(lambda: step(kin), repeat)
    row("simulator step, kinematic", ks)
    row("simulator step, MuJoCo", timed(lambda: step(phy), repeat), ks)
    import mujoco

    row("bare mj_step (one engine step)", timed(lambda: mujoco.mj_step(eng.model, eng.data), repeat))
    ours = RobotScanner(robot, scene)
    theirs = RobotScanner(robot, scene)
    theirs.scanner = PhysicsScanner(eng, ours.scanner.spec, ours.scanner.height)
    q = phy.q_true.copy()
    out_a, out_b = ours.scanner.new_scan(), theirs.scanner.new_scan()
    sk = timed(lambda: ours.scan(q, out=out_a), repeat)
    row(f"scan {ours.scanner.spec.beams} beams, wbqp", sk)
    row(f"scan {ours.scanner.spec.beams} beams, mj_multiRay", timed(lambda: theirs.scan(q, out=out_b), repeat), sk)
    foot, coll = FootprintClearance(robot.footprint, scene), CollisionDistances(robot, scene)
    gk = timed(lambda: (foot(q[0], q[1], q[2]), coll.pair_distances(q)), repeat)
    truth = PhysicsTruth(eng, 1)
    row("ground truth, footprint + coal", gk)
    row("ground truth, contacts + mj_geomDistance", timed(lambda: truth(q), repeat), gk)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--repeat", type=int, default=2000, help="calls per figure (default 2000)")
    args = parser.parse_args()
    for name, scene in CASES:
        bench(name, scene, args.repeat)


if __name__ == "__main__":
    main()
