"""HTML export of a 30 s run per robot: file size, export time, and the animation's size against meshcat's own
``Animation`` (one dict per key, float64) for the same tracks.

Each run: 30 s at dt 0.01 (3001 ticks), the base driving 3 m along x with a 0.3 m sideways wave and a yaw wave,
every arm joint on a sine inside its limits, a scan every 10 ticks (the loop's default) from the robot's own
scanner in a scene of a wall, a table and a cylinder. Run: ``python benchmarks/bench_viz.py [--seconds 30]``.
"""

from __future__ import annotations

import argparse
import tempfile
import time
from pathlib import Path

import numpy as np
import pinocchio as pin

from wbqp.control.runfile import save_run
from wbqp.robots import load_robot
from wbqp.sim.scanner import RobotScanner
from wbqp.viz import write_html
from wbqp.viz.drawing import Animation
from wbqp.world.scene import Scene

SCENE = {"obstacles": [
    {"type": "box", "center": [1.5, 1.2, 0.5], "size": [3.0, 0.1, 1.0], "name": "wall"},
    {"type": "table", "center": [2.5, -1.0], "size": [0.8, 0.6], "height": 0.72, "leg_radius": 0.03},
    {"type": "cylinder", "center": [0.8, -0.9, 0.4], "radius": 0.15, "height": 0.8}]}


def make_run(robot_name: str, seconds: float, path: Path) -> Path:
    robot = load_robot(robot_name)
    dt = 0.01
    t = np.arange(0.0, seconds + 1e-9, dt)
    s = t / seconds
    q = np.tile(robot.neutral(), (t.size, 1))
    q[:, 0] = 3.0 * s
    q[:, 1] = 0.3 * np.sin(2 * np.pi * s)
    q[:, 2] = 0.4 * np.sin(2 * np.pi * s)
    lo = np.where(np.isfinite(robot.q_lower[3:]), robot.q_lower[3:], -np.pi)
    hi = np.where(np.isfinite(robot.q_upper[3:]), robot.q_upper[3:], np.pi)
    mid, amp = (lo + hi) / 2, 0.3 * (hi - lo) / 2
    q[:, 3:] = mid + amp * np.sin(2 * np.pi * 3 * s[:, None] + np.arange(robot.n_arm))
    ee = np.array([pin.SE3ToXYZQUAT(robot.frame_placement(qk, robot.tool_frame)) for qk in q])
    arrays = {"t": t, "q_true": q, "q_odom": q, "qd_cmd": np.gradient(q, dt, axis=0), "ee_true": ee,
              "ee_believed": ee, "ee_ref": ee, "status": np.zeros(t.size, np.int8), "tick_us": np.zeros(t.size),
              "path_planned": ee[:, :3], "goal": ee[-1, :3]}
    if robot.scanner is not None:
        scanner = RobotScanner(robot, Scene.from_dict(SCENE))
        rows = range(0, t.size, 10)
        arrays["scan_t"] = t[::10]
        arrays["scan_points"] = np.stack([scanner.scan(q[k]).points_world[:, :2] for k in rows]).astype(np.float32)
    meta = {"robot": robot_name, "experiment": "bench_viz", "controller": "synthetic", "scene": SCENE}
    return save_run(path, arrays, meta)


def animation_sizes(robot_name: str, seconds: float, fps: float = 20.0) -> tuple[int, int]:
    """Bytes of the robot's joint-node animation: wbqp's typed-array tracks vs meshcat's per-key Animation."""
    import umsgpack
    from meshcat.animation import Animation as MeshcatAnimation
    from meshcat.animation import AnimationClip, AnimationTrack
    from meshcat.path import Path as MPath

    robot = load_robot(robot_name)
    joints = sorted({g.parentJoint for g in robot.visual_model.geometryObjects})
    frames = int(seconds * fps) + 1
    rng = np.random.default_rng(0)
    pos = rng.normal(size=(len(joints), frames, 3))
    quat = rng.normal(size=(len(joints), frames, 4))
    ours = Animation()
    theirs = MeshcatAnimation()
    times = np.arange(frames) / fps
    for j in range(len(joints)):
        path = f"/meshcat/robot/j{joints[j]}"
        ours.track(path, "position", "vector3", times, pos[j])
        ours.track(path, "quaternion", "quaternion", times, quat[j])
        clip = AnimationClip(fps=fps)
        clip.tracks["position"] = AnimationTrack("position", "vector3", list(range(frames)), pos[j].tolist())
        clip.tracks["quaternion"] = AnimationTrack("quaternion", "quaternion", list(range(frames)), quat[j].tolist())
        theirs.clips[MPath(tuple(path.split("/")[1:]))] = clip
    return len(umsgpack.packb(ours.lower())), len(umsgpack.packb(theirs.lower()))


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--seconds", type=float, default=30.0)
    args = parser.parse_args()
    with tempfile.TemporaryDirectory() as tmp:
        write_html([make_run("youbot", 1.0, Path(tmp) / "warm.npz")], Path(tmp) / "warm.html")  # imports
        print(f"{'robot':8} {'ticks':>6} {'scans':>6} {'HTML MB':>8} {'export s':>9} {'anim kB':>8} "
              f"{'meshcat anim kB':>16} {'ratio':>6}")
        for name in ("youbot", "hsr", "tiago"):
            run = make_run(name, args.seconds, Path(tmp) / f"{name}.npz")
            t0 = time.perf_counter()
            info = write_html([run], Path(tmp) / f"{name}.html")
            dt = time.perf_counter() - t0
            ours, theirs = animation_sizes(name, args.seconds)
            with np.load(run) as npz:
                scans = npz["scan_t"].size if "scan_t" in npz.files else 0
                ticks = npz["t"].size
            print(f"{name:8} {ticks:6d} {scans:6d} {info['bytes'] / 1e6:8.2f} {dt:9.2f} {ours / 1e3:8.0f} "
                  f"{theirs / 1e3:16.0f} {theirs / ours:6.1f}")


if __name__ == "__main__":
    main()
