"""``wbqp scan``: one simulated base-laser scan of a scene from a robot configuration."""

from __future__ import annotations

import argparse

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
    from wbqp.sim.scene import Scene

    robot = load_robot(args.robot)
    q = robot.check_q(args.q, "--q")
    scene = Scene.from_yaml(args.scene)
    scan = RobotScanner(robot, scene, seed=args.seed).scan(q)
    ranges = [None if np.isnan(r) else float(r) for r in scan.ranges]
    data = {"frame": robot.scanner.frame, "angles": scan.angles.tolist(), "ranges": ranges}
    hits = scan.valid
    if hits.any():
        k = int(np.nanargmin(scan.ranges))
        nearest = f"nearest {scan.ranges[k]:.4f} m at {scan.angles[k]:+.4f} rad"
    else:
        nearest = "no return"
    emit(args, data, f"{robot.name} scanner {robot.scanner.frame}: {scan.ranges.size} beams, "
                     f"{int(hits.sum())} returns, {nearest}")
    return 0
