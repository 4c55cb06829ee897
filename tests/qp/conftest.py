"""Shared fixtures of the QP tests: robots, random resolver inputs with active constraints, a closed loop."""

from __future__ import annotations

import numpy as np
import pytest
import yaml

from wbqp.control.interface import ResolverInput
from wbqp.control.qp import default_config_path
from wbqp.robots import load_robot
from wbqp.world.footprint import footprint_distance


@pytest.fixture(scope="session")
def robots():
    return {name: load_robot(name) for name in ("youbot", "hsr")}


def _ring_points(robot, q, rng, k=30, d_lo=0.07, d_hi=0.45):
    """k world points around the base at footprint distances in [d_lo, d_hi] (outside the safety distance)."""
    pts = []
    while len(pts) < k:
        ang = rng.uniform(-np.pi, np.pi, 4 * k)
        rad = rng.uniform(0.1, 0.9, 4 * k)
        pb = np.c_[np.cos(ang), np.sin(ang)] * rad[:, None]
        d, _, _ = footprint_distance(pb, robot.footprint)
        pts.extend(pb[(d > d_lo) & (d < d_hi)])
    pb = np.array(pts[:k])
    pb = pb[np.argsort(np.arctan2(pb[:, 1], pb[:, 0]))]  # in beam order, as a scan gives them
    c, s = np.cos(q[2]), np.sin(q[2])
    return q[:2] + pb @ np.array([[c, s], [-s, c]])


def random_input(robot, rng, *, points=True, speed=0.3, margin=0.0, dt=0.01) -> ResolverInput:
    """A random state within the limits (``margin`` inside them), a random twist of about ``speed`` and, with
    ``points``, scanner points around the base outside the safety distance: velocity, position and obstacle
    constraints are active in most draws. Independent states: call ``resolver.reset(q)`` before each (the obstacle
    rows remember past scans in the odom frame)."""
    q = robot.random_configuration(rng, margin=margin)
    twist = np.r_[rng.standard_normal(3) * speed, rng.standard_normal(3) * speed]
    x, _ = robot.frame_pose(q)
    pts = _ring_points(robot, q, rng) if points else np.zeros((0, 2))
    return ResolverInput(0.0, dt, q, np.zeros(robot.nv), twist, x + 0.05, np.eye(3), obstacle_points=pts)


@pytest.fixture(scope="session")
def make_input():
    return random_input


def random_state_config(robot_name: str, backend: str | None = None) -> dict:
    """The shipped configuration for independent random states: no obstacle memory (decay 0: the current scan
    only), no extrapolation past the view and no arm rows against the scan (the random points are not a scan of a surface; these only make sense in closed
    loop)."""
    data = yaml.safe_load(default_config_path(robot_name).read_text())
    data["constraints"]["base_obstacles"].update(decay=0.0, extrapolate=0.0)
    if data["constraints"].get("arm_obstacles", {}).get("source") == "scan":  # prisms of these points: a cage
        del data["constraints"]["arm_obstacles"]
    if backend is not None:
        data["backend"] = backend
    return data


@pytest.fixture(scope="session")
def state_config():
    return random_state_config
