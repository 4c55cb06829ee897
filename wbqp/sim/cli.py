"""``wbqp scan``: one simulated base-laser scan of a scene from a robot configuration."""

from __future__ import annotations

import argparse
import math

from wbqp.cli import add_json_flag, emit, quantity_arg, seed_arg


def register(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser("scan", help="simulate the robot's base laser scan of a scene at a configuration q")
    p.add_argument("scene", help="scene YAML (obstacles: boxes, cylinders, tables)")
    p.add_argument("--robot", required=True, help="youbot, hsr, tiago or a robot YAML path")
    p.add_argument("--q", nargs="+", type=quantity_arg("joint_position"), required=True, metavar="Q",
                   help="full configuration q = [x, y, yaw, arm joints...]")
    p.add_argument("--seed", type=seed_arg, default=0, help="seed of the scanner's noise and dropout (default 0)")
    add_json_flag(p)
    p.set_defaults(func=_scan)



def _scan(args: argparse.Namespace) -> int:
    import numpy as np

    from wbqp.robots import load_robot
    from wbqp.sim.scanner import RobotScanner
    from wbqp.world.scene import Scene

    robot = load_robot(args.robot)
    q = robot.check_q(args.q, "--q")
    scene = Scene.from_yaml(args.scene)
    scanner = RobotScanner(robot, scene, seed=args.seed)
    scan = scanner.scan(q)
    r = scan.ranges
    data = {"frame": robot.scanner.frame, "angles": scan.angles.tolist(), "ranges": [json_range(x) for x in r]}
    hits, free, near = scan.valid, r == np.inf, r == -np.inf
    invalid = int(np.count_nonzero(np.isnan(r)))
    counts = f"{int(hits.sum())} returns, {int(free.sum())} no return within {robot.scanner.range_max:g} m"
    if near.any():
        counts += f", {int(near.sum())} nearer than range_min {robot.scanner.range_min:g} m"
    if invalid:
        counts += f", {invalid} invalid"
    x, y, _ = scanner.pose(q)
    inside = scanner.scanner.section.containing(x, y)
    if inside:
        names = ", ".join(f"'{n}'" for n in inside)
        nearest = f"the scanner is inside the obstacle {names}: every beam reads 0 (-inf, blind)"
    elif near.all():
        nearest = "every beam is nearer than range_min: the scanner is against an obstacle (blind)"
    elif hits.any():
        k = int(np.argmin(np.where(hits, r, np.inf)))
        nearest = f"nearest {r[k]:.4f} m at {scan.angles[k]:+.4f} rad"
    else:
        nearest = "no return"
    data["inside"] = list(inside)
    emit(args, data, f"{robot.name} scanner {robot.scanner.frame}: {r.size} beams, {counts}; {nearest}")
    return 0


def json_range(r: float) -> float | str:
    """A range for JSON (REP 117, which JSON cannot spell as numbers): the number, or "inf" (no return within
    range_max), "-inf" (nearer than range_min) or "nan" (invalid); ``float()`` reads all four back."""
    if math.isfinite(r):
        return float(r)
    return "nan" if math.isnan(r) else ("inf" if r > 0 else "-inf")
