"""``wbqp map``: the occupancy grid map a robot's base laser sees in a scene, written as a nav2 map_server YAML + PGM.

The scene is cut at the height of the robot's scanner (what its planar laser can see:
:class:`~wbqp.sim.scanner.RobotScanner` reads the mount from the robot model) and rasterised with each cell's
covered share (:func:`wbqp.world.raster.rasterise`), so the map's distance field puts walls where they are to a
fraction of a cell. The default resolution, 0.02 m, keeps the field within about 1 mm of the true distance beside
faces and round obstacles down to 0.1 m radius, and a few mm at convex corners (tests/world/test_distance.py); at
0.05 m a 0.1 m pillar and every corner are off by several mm. Only argparse at module level.
"""

from __future__ import annotations

import argparse
import math

#: default map resolution [m/cell] (module docstring)
RESOLUTION = 0.02


def _positive(text: str) -> float:
    """argparse type: a finite number > 0."""
    try:
        value = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected a number > 0, got {text!r}") from None
    if not (math.isfinite(value) and value > 0.0):
        raise argparse.ArgumentTypeError(f"expected a number > 0, got {text}")
    return value


def _non_negative(text: str) -> float:
    """argparse type: a finite number >= 0."""
    try:
        value = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected a number >= 0, got {text!r}") from None
    if not (math.isfinite(value) and value >= 0.0):
        raise argparse.ArgumentTypeError(f"expected a number >= 0, got {text}")
    return value


def register(sub: argparse._SubParsersAction) -> None:
    from wbqp.cli import add_json_flag

    p = sub.add_parser("map", help="rasterise a scene at a robot's scanner height into a nav2 map (YAML + PGM)")
    p.add_argument("scene", help="scene YAML (obstacles: boxes, cylinders, tables)")
    p.add_argument("--robot", required=True, help="youbot, hsr, tiago or a robot YAML path")
    p.add_argument("-o", "--output", required=True, metavar="MAP.yaml",
                   help="map YAML to write; the image is written beside it with the same name")
    p.add_argument("--resolution", type=_positive, default=RESOLUTION, metavar="M",
                   help=f"cell size [m] (default {RESOLUTION})")
    p.add_argument("--margin", type=_non_negative, default=0.5, metavar="M",
                   help="free space around the obstacles [m] (default 0.5)")
    p.add_argument("--mode", choices=("scale", "trinary"), default="scale",
                   help="scale keeps each cell's covered share (default); trinary only free/occupied (a cell "
                        "half covered or more is occupied)")
    add_json_flag(p)
    p.set_defaults(func=_map)


def _map(args: argparse.Namespace) -> int:
    from wbqp.cli import emit
    from wbqp.errors import InputError
    from wbqp.robots import load_robot
    from wbqp.sim.scanner import RobotScanner
    from wbqp.world.mapfile import map_summary, write_map
    from wbqp.world.raster import rasterise
    from wbqp.world.scene import Scene

    robot = load_robot(args.robot)
    scene = Scene.from_yaml(args.scene)
    scanner = RobotScanner(robot, scene).scanner
    if len(scanner.section) == 0:
        raise InputError(f"{args.scene}: no obstacle meets the plane of {robot.name}'s scanner at z = "
                         f"{scanner.height:.3f} m: the map would be empty")
    grid = rasterise(scanner.section, args.resolution, margin=args.margin)
    if args.mode == "trinary":
        grid = grid.thresholded()
    image = write_map(grid, args.output, mode=args.mode)
    counts = grid.counts()
    rows, cols = grid.shape
    data = {"map": str(args.output), "image": str(image), "robot": robot.name, "height": scanner.height,
            "resolution": grid.resolution, "origin": list(grid.origin), "cells": [cols, rows],
            "size": list(grid.size), **counts}
    emit(args, data, f"{args.output}: {map_summary(grid)}; {robot.name} scanner plane z = {scanner.height:.3f} m")
    return 0
