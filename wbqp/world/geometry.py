"""Geometry of the world that more than one layer needs: the signed distance of points to rotated rectangles (the
2-D footprint and obstacle cross-sections) and the scene's primitives as coal shapes in a pinocchio GeometryModel
(the ground truth of :mod:`wbqp.sim.distances` and the arm rows of :mod:`wbqp.tasks.arm_obstacle_damper`)."""

from __future__ import annotations

from typing import Any

import numpy as np

from wbqp.world.scene import Cylinder, Scene


def point_rectangle_sdf(px: np.ndarray, py: np.ndarray, cx: np.ndarray, cy: np.ndarray, hx: np.ndarray,
                        hy: np.ndarray, yaw: np.ndarray) -> np.ndarray:
    """Signed distance from points (px, py) to rotated rectangles (centre (cx, cy), half sizes (hx, hy), yaw), all
    broadcast together: with p' = R(-yaw)(p - c) and d = |p'| - h, sdf = |max(d, 0)| + min(max(d_x, d_y), 0)."""
    rx, ry = px - cx, py - cy
    c, s = np.cos(yaw), np.sin(yaw)
    dx = np.abs(c * rx + s * ry) - hx
    dy = np.abs(c * ry - s * rx) - hy
    return np.hypot(np.maximum(dx, 0.0), np.maximum(dy, 0.0)) + np.minimum(np.maximum(dx, dy), 0.0)


_COAL_SETTLED = [False]


def settle_coal() -> None:
    """One fixed GJK distance query (two boxes), once per process, before wbqp's first own coal query.

    Measured with coal 3.0 / pinocchio 3.8: the first GJK-based distance query of a process fixes some state inside
    coal, and every later query's result depends on it at the solver's tolerance (up to 2e-11 m here, for the same
    shapes at the same placements). Which query came first then decided the bytes of a run: the HSR's QP run of
    hsr_table_abort ended 2 mm apart, and its goal error printed 151.753 or 151.754 mm, depending on whether a
    baseline run (ground truth first) or a QP run (arm rows first) had started the worker process. With this query
    made first, a run's results no longer depend on what ran before it in the process (tested in a fresh
    interpreter each way). Called by :func:`add_scene_geometry`, which every coal user of wbqp goes through (the
    ground truth and the arm rows)."""
    if _COAL_SETTLED[0]:
        return
    import coal

    box = coal.Box(0.2, 0.2, 0.2)
    coal.distance(box, coal.Transform3s(np.eye(3), np.array([0.5, 0.1, 0.05])), box, coal.Transform3s(),
                  coal.DistanceRequest(), coal.DistanceResult())
    _COAL_SETTLED[0] = True


def add_scene_geometry(geom_model: Any, scene: Scene | None) -> list[str]:
    """Append every primitive of ``scene`` to the pinocchio GeometryModel as a coal shape fixed to the world (Box,
    Cylinder; named ``scene/<name>``); returns the primitives' names in that order (none for None). Settles coal
    first (:func:`settle_coal`)."""
    import coal
    import pinocchio as pin

    settle_coal()
    prims = scene.primitives() if scene is not None else ()
    for prim in prims:
        if isinstance(prim, Cylinder):
            shape, yaw = coal.Cylinder(prim.radius, prim.height), 0.0
        else:
            shape, yaw = coal.Box(*prim.size), prim.yaw
        placement = pin.SE3(pin.rpy.rpyToMatrix(0.0, 0.0, yaw), np.array(prim.center, dtype=float))
        geom_model.addGeometryObject(pin.GeometryObject(f"scene/{prim.name}", 0, 0, placement, shape))
    return [p.name for p in prims]
