"""Per-tick costs of the simulation side: FK + Jacobian, a 721-beam scan against 20 obstacles, a simulator step.

Each figure is the median and the 95th percentile of single calls [us], next to a named peer measured in the same
run:
  * FK + Jacobian through RobotModel (``update`` + cached placement and Jacobian) vs raw pinocchio calls;
  * the vectorised scan (in place) vs the same ray casting written as a Python loop over beams (numpy per beam);
  * a simulator step (lag + pseudo velocity + slip on, and all off) vs a bare Euler update ``q += qd dt``;
  * ground-truth distances against the same 20 obstacles (2D footprint clearance, 3D coal distances: every pair,
    and the per-group minima culled by bounding boxes) vs the FK + Jacobian of the same robot.

Run: ``python benchmarks/bench_sim.py [--repeat N]``.
"""

from __future__ import annotations

import argparse
import math
import time
from collections.abc import Callable

import numpy as np
import pinocchio as pin

from wbqp.robots import ScannerSpec, load_robot
from wbqp.sim.distances import CollisionDistances, FootprintClearance
from wbqp.sim.scanner import Scanner, ray_circles, ray_rectangles
from wbqp.sim.simulator import PseudoVelocity, SimConfig, Simulator, Slip
from wbqp.world.scene import Scene


def timed(fn: Callable[[], object], repeat: int) -> tuple[float, float]:
    """(median, p95) of ``repeat`` single calls [us], after a short warm-up."""
    for _ in range(min(50, repeat)):
        fn()
    t = np.empty(repeat)
    clock = time.perf_counter_ns
    for i in range(repeat):
        t0 = clock()
        fn()
        t[i] = clock() - t0
    return float(np.median(t)) / 1e3, float(np.percentile(t, 95)) / 1e3


def row(label: str, figures: tuple[float, float], peer: tuple[float, float] | None = None) -> None:
    ratio = f"   {figures[0] / peer[0]:.3g} x the peer" if peer else ""
    print(f"  {label:<58} median {figures[0]:9.2f} us   p95 {figures[1]:9.2f} us{ratio}")


def bench_kinematics(repeat: int) -> None:
    print("FK + Jacobian of the tool frame (world-aligned, 6 x nv)")
    rng = np.random.default_rng(0)
    for name in ("youbot", "hsr", "tiago"):
        robot = load_robot(name)
        q = robot.random_configuration(rng)
        fid = robot.frame_id(robot.tool_frame)
        model, data, qp = robot.pin_model, robot.pin_model.createData(), robot.to_pin(q).copy()

        def raw(model=model, data=data, qp=qp, fid=fid):
            pin.computeJointJacobians(model, data, qp)
            pin.updateFramePlacements(model, data)
            return data.oMf[fid], pin.getFrameJacobian(model, data, fid, pin.LOCAL_WORLD_ALIGNED)

        def wrapped(robot=robot, q=q, fid=fid):
            robot.update(q)
            return robot.frame_placement_cached(fid), robot.frame_jacobian_cached(fid)

        peer = timed(raw, repeat)
        row(f"{name} (nq {robot.nq}): raw pinocchio (peer)", peer)
        row(f"{name}: RobotModel.update + cached placement + Jacobian", timed(wrapped, repeat), peer)


def bench_scene(n_boxes: int = 10, n_cylinders: int = 10) -> Scene:
    """20 obstacles around the origin, all crossing a 0.18 m scan plane (rotated boxes and cylinders)."""
    rng = np.random.default_rng(1)
    obstacles = []
    for i in range(n_boxes):
        a, r = 2 * math.pi * i / n_boxes, rng.uniform(1.0, 6.0)
        obstacles.append({"type": "box", "center": [r * math.cos(a), r * math.sin(a), 0.5],
                          "size": rng.uniform(0.1, 1.0, 2).tolist() + [1.0], "yaw": float(rng.uniform(-3, 3))})
    for i in range(n_cylinders):
        a, r = 2 * math.pi * (i + 0.5) / n_cylinders, rng.uniform(1.0, 6.0)
        obstacles.append({"type": "cylinder", "center": [r * math.cos(a), r * math.sin(a), 0.5],
                          "radius": float(rng.uniform(0.05, 0.4)), "height": 1.0})
    return Scene.from_dict({"obstacles": obstacles})


def loop_scan(scanner: Scanner, x: float, y: float, yaw: float) -> np.ndarray:
    """The peer: the same ray casting, one beam at a time."""
    out = np.empty(scanner.spec.beams)
    for k, a in enumerate(scanner.angles):
        dx, dy = np.array([math.cos(yaw + a)]), np.array([math.sin(yaw + a)])
        t = np.inf
        if scanner.section.rect_names:
            t = min(t, float(ray_rectangles(x, y, dx, dy, scanner.section).min()))
        if scanner.section.circ_names:
            t = min(t, float(ray_circles(x, y, dx, dy, scanner.section).min()))
        out[k] = t if scanner.spec.range_min <= t <= scanner.spec.range_max else np.nan
    return out


def bench_scan(repeat: int) -> None:
    spec = ScannerSpec("laser", -2.1, 2.1, 721, 0.05, 10.0)
    scene = bench_scene()
    scanner = Scanner(spec, scene, 0.18)
    out = scanner.new_scan()
    print(f"Scan: {spec.beams} beams, {len(scene.obstacles)} obstacles "
          f"({len(scanner.section.rect_names)} rectangles, {len(scanner.section.circ_names)} circles in the plane)")
    vec = scanner.scan(0.1, -0.2, 0.3).ranges
    ref = loop_scan(scanner, 0.1, -0.2, 0.3)
    assert np.allclose(vec, ref, equal_nan=True, rtol=0, atol=1e-12), "the peer disagrees with the scanner"
    peer = timed(lambda: loop_scan(scanner, 0.1, -0.2, 0.3), max(repeat // 50, 20))
    row("Python loop over beams (peer)", peer)
    row("Scanner.scan, in place (out=)", timed(lambda: scanner.scan(0.1, -0.2, 0.3, out=out), repeat), peer)
    row("Scanner.scan, new Scan per call", timed(lambda: scanner.scan(0.1, -0.2, 0.3), repeat), peer)
    noisy = Scanner(ScannerSpec("laser", -2.1, 2.1, 721, 0.05, 10.0, noise=0.01, dropout=0.05), scene, 0.18)
    row("Scanner.scan with noise and dropout, in place", timed(lambda: noisy.scan(0.1, -0.2, 0.3, out=out),
                                                              repeat), peer)
    hsr = load_robot("hsr")
    print(f"  (HSR's own scanner: {hsr.scanner.beams} beams over +-{hsr.scanner.angle_max} rad)")


def bench_step(repeat: int) -> None:
    robot = load_robot("youbot")
    q0 = robot.neutral()
    cmd = np.array([0.1, 0.05, 0.2, 0.1, -0.1, 0.1, 0.05, 0.0])
    q, dt = q0.copy(), 0.01

    def euler():
        q[:] += cmd * dt

    print("Simulator step (youBot, nq 8)")
    peer = timed(euler, repeat)
    row("bare Euler q += qd dt (peer)", peer)
    plain = Simulator.for_robot(robot, SimConfig(), q0)
    row("Simulator.step, everything off", timed(lambda: plain.step(cmd), repeat), peer)
    full = Simulator.for_robot(robot, SimConfig(lag_base=0.1, lag_arm=0.05, pseudo_velocity=PseudoVelocity(2, 1e-3),
                                                slip=Slip((0.05,) * 3, (0.005,) * 3, 1)), q0)
    row("Simulator.step, lag + pseudo velocity + slip", timed(lambda: full.step(cmd), repeat), peer)


def bench_distances(repeat: int) -> None:
    scene = bench_scene()
    print(f"Ground-truth distances, {len(scene.obstacles)} obstacles")
    for name in ("youbot", "hsr", "tiago"):
        robot = load_robot(name)
        q = robot.neutral()
        peer = timed(lambda robot=robot, q=q: (robot.update(q), robot.frame_jacobian_cached(robot.tool_frame)),
                     repeat)
        row(f"{name}: FK + Jacobian (peer)", peer)
        clearance = FootprintClearance(robot.footprint, scene)
        row(f"{name}: footprint clearance ({robot.footprint.kind})", timed(lambda c=clearance: c(0.1, 0.2, 0.3),
                                                                          repeat), peer)
        coal_d = CollisionDistances(robot, scene)
        pairs = f"{len(coal_d.links)} shapes x {len(coal_d.obstacles)} obstacles"
        row(f"{name}: 3D distances, every pair by coal, {pairs}",
            timed(lambda d=coal_d, q=q: d.pair_distances(q), max(repeat // 20, 20)), peer)
        culled = timed(lambda d=coal_d, q=q: d.group_minima(q), max(repeat // 4, 50))
        row(f"{name}: 3D minima per group, box-culled ({coal_d.queries} coal queries)", culled, peer)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeat", type=int, default=2000, help="calls per figure (default 2000)")
    args = parser.parse_args()
    print(f"numpy {np.__version__}, pinocchio {pin.__version__}; {args.repeat} calls per figure")
    bench_kinematics(args.repeat)
    bench_scan(args.repeat)
    bench_step(args.repeat)
    bench_distances(args.repeat)


if __name__ == "__main__":
    main()
