"""Fixtures of the viewer tests: synthetic run files written with the real run-file writer."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

SCENE = {"obstacles": [{"type": "box", "center": [1.0, 0.9, 0.4], "size": [0.6, 0.2, 0.8], "name": "wall"},
                       {"type": "cylinder", "center": [1.6, -0.8, 0.3], "radius": 0.15, "height": 0.6}]}


def synthetic_arrays(robot_name: str = "youbot", duration: float = 4.0, dt: float = 0.01, dx: float = 2.0,
                     y: float = 0.0, scans: bool = True) -> tuple[dict[str, np.ndarray], dict]:
    """A run of ``robot_name`` driving ``dx`` metres along x in ``duration`` seconds with a slowly moving arm:
    every key of docs/runfile.md, computed with the robot's forward kinematics (no controller)."""
    import pinocchio as pin

    from wbqp.robots import load_robot

    robot = load_robot(robot_name)
    t = np.arange(0.0, duration + 1e-9, dt)
    s = t / duration
    q = np.tile(robot.neutral(), (t.size, 1))
    q[:, 0] = dx * s
    q[:, 1] = y
    q[:, 3] = q[0, 3] + 0.4 * np.sin(np.pi * s)
    ee = np.empty((t.size, 7))
    for k in range(t.size):
        M = robot.frame_placement(q[k], robot.tool_frame)
        ee[k] = pin.SE3ToXYZQUAT(M)
    arrays = {"t": t, "q_true": q, "q_odom": q + np.array([0.0, 0.02, 0.0] + [0.0] * (robot.nq - 3)) * s[:, None],
              "qd_cmd": np.gradient(q, dt, axis=0), "ee_true": ee, "ee_believed": ee.copy(), "ee_ref": ee.copy(),
              "status": np.zeros(t.size, dtype=np.int8), "tick_us": np.full(t.size, 40.0)}
    if scans:
        st = t[::10]
        ang = np.linspace(-1.5, 1.5, 40)
        pts = np.stack([np.column_stack([q[k, 0] + 1.2 * np.cos(ang), q[k, 1] + 1.2 * np.sin(ang)])
                        for k in range(0, t.size, 10)]).astype(np.float32)
        pts[:, ::7] = np.nan
        arrays["scan_t"], arrays["scan_points"] = st, pts
    meta = {"robot": robot_name, "experiment": "viz_test", "controller": "baseline", "seed": 0, "trial": 0,
            "scene": SCENE}
    return arrays, meta


def write_synthetic_run(path: Path, **kwargs) -> Path:
    from wbqp.control.runfile import save_run

    arrays, meta = synthetic_arrays(**kwargs)
    return save_run(path, arrays, meta)


@pytest.fixture(scope="session")
def make_run():
    """The run-file factory :func:`write_synthetic_run` (path, **synthetic_arrays options) -> path."""
    return write_synthetic_run


@pytest.fixture(scope="session")
def youbot_run(tmp_path_factory) -> Path:
    return write_synthetic_run(tmp_path_factory.mktemp("runs") / "youbot.npz")
