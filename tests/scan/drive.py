"""A synthetic drive for the localisation tests: a youBot- or HSR-like base laser in the 6 x 5 m
room of ``wbqp bench --matcher`` (:data:`wbqp.bench.localisation.ROOM`: walls, a pillar, two boxes), the
simulator's slip model on the base, odometry from the commanded velocity.

The path (base-axis velocities from the start pose (-2.2, -1.9, 0)) goes round the room: 4.6 m forward, a quarter
turn, 3.7 m, a quarter turn, 4.9 m, a quarter turn, 3.4 m (75 s at 0.25 m/s and 0.5 rad/s), keeping the bases
0.2 m or more from every obstacle. The truth integrates the slipped velocity, odometry the commanded one, both with
:func:`wbqp.sim.simulator.integrate_base`; each tick the true pose is scanned (:class:`RobotScanner`, seeded
noise) and the localiser updated.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass, replace

import numpy as np

from wbqp.bench.localisation import ROOM, START  # the room and start of wbqp bench --matcher's drive
from wbqp.robots import load_robot
from wbqp.scan.localiser import LocalisationStatus, Localiser, OdometryNoise
from wbqp.scan.matcher import MatcherSettings, ScanMatcher
from wbqp.sim.scanner import RobotScanner
from wbqp.sim.simulator import integrate_base, slip_velocity
from wbqp.world.distance import DistanceField
from wbqp.world.raster import rasterise
from wbqp.world.scene import Scene

#: a box the map does not have, in view of the first and second legs
UNMAPPED = {"type": "box", "name": "unmapped", "center": [0.3, -0.9, 0.3], "size": [0.45, 0.35, 0.6], "yaw": 0.2}

#: (vx [m/s], vy [m/s], wz [rad/s], duration [s]) in base axes
LEGS = ((0.25, 0.0, 0.0, 18.4), (0.0, 0.0, 0.5, math.pi), (0.25, 0.0, 0.0, 14.8), (0.0, 0.0, 0.5, math.pi),
        (0.25, 0.0, 0.0, 19.6), (0.0, 0.0, 0.5, math.pi), (0.25, 0.0, 0.0, 13.6))


def room(extra: list[dict] | None = None) -> Scene:
    return Scene.from_dict({"obstacles": ROOM + (extra or [])})


@dataclass
class Drive:
    """What one drive recorded, per tick: ``truth``, ``odom``, ``estimate`` (n, 3), ``std`` (n, 3) the estimate's
    standard deviations, ``status`` (n,) ints, ``reasons`` (the distinct status reasons), ``degenerate`` (list of
    (k, 3) arrays), ``covariance`` (n, 3, 3), ``match_time`` [s] of the scans matched."""

    truth: np.ndarray
    odom: np.ndarray
    estimate: np.ndarray
    covariance: np.ndarray
    status: np.ndarray
    reasons: list[str]
    degenerate: list[np.ndarray]
    match_time: np.ndarray

    def errors(self, skip: int = 0) -> tuple[np.ndarray, np.ndarray]:
        """(position error [m], |yaw error| [rad]) per tick from tick ``skip`` on."""
        e = self.estimate[skip:] - self.truth[skip:]
        yaw = np.abs((e[:, 2] + math.pi) % (2 * math.pi) - math.pi)
        return np.hypot(e[:, 0], e[:, 1]), yaw


def laser(robot_name: str, noise: float = 0.01):
    robot = load_robot(robot_name)
    return robot, replace(robot.scanner, noise=noise)


def localiser_for(robot, spec, map_scene: Scene, resolution: float = 0.02,
                  settings: MatcherSettings | None = None) -> tuple[Localiser, RobotScanner]:
    """A localiser on the map of ``map_scene`` rasterised at the scanner's height, and the scanner of the robot
    over the empty scene (for its offset and height)."""
    rs = RobotScanner(robot, map_scene, spec=spec)
    field = DistanceField(rasterise(rs.scanner.section, resolution))
    matcher = ScanMatcher(field, spec.range_min, spec.range_max, settings)
    return Localiser(matcher, rs.offset, noise=OdometryNoise()), rs


def drive(robot_name: str, *, world: Scene | None = None, map_scene: Scene | None = None, seed: int = 0,
          dt: float = 0.01, slip: tuple[tuple[float, float, float], tuple[float, float, float]] = (
              (0.05, 0.05, 0.05), (0.005, 0.005, 0.01)), legs=LEGS, start=START, jump: tuple[int, tuple] | None = None,
          frozen_from: int | None = None, ticks: int | None = None, resolution: float = 0.02,
          settings: MatcherSettings | None = None, noise: float = 0.01) -> Drive:
    """Run the drive (module docstring). ``jump`` = (tick, (dx, dy, dyaw)): the true pose jumps by that much in
    the world at that tick (odometry does not see it). ``frozen_from``: from that tick on the scan keeps its last
    ranges (fresh stamps). ``ticks`` cuts the drive short."""
    robot, spec = laser(robot_name, noise)
    world = world if world is not None else room()
    map_scene = map_scene if map_scene is not None else room()
    loc, _ = localiser_for(robot, spec, map_scene, resolution, settings)
    rs = RobotScanner(robot, world, spec=spec, seed=seed)
    rng = np.random.default_rng(seed + 1000)
    q = robot.neutral()
    q[:3] = start
    odom = np.array(start, dtype=float)
    loc.reset(start)
    cmds = [(vx, vy, wz) for vx, vy, wz, dur in legs for _ in range(round(dur / dt))]
    if ticks is not None:
        cmds = cmds[:ticks]
    n = len(cmds)
    out = {k: np.zeros((n, 3)) for k in ("truth", "odom", "estimate")}
    cov = np.zeros((n, 3, 3))
    status = np.zeros(n, dtype=int)
    reasons: list[str] = []
    degenerate = []
    times = []
    scan = rs.scanner.new_scan()
    frozen = None
    for k, (vx, vy, wz) in enumerate(cmds):
        noise6 = rng.standard_normal(6)
        sx, sy, sw = slip_velocity(vx, vy, wz, noise6, slip[0], slip[1])
        integrate_base(q, sx, sy, sw, dt)
        integrate_base(odom, vx, vy, wz, dt)
        if jump is not None and k == jump[0]:
            q[:3] += jump[1]
        rs.scan(q, out=scan)
        if frozen_from is not None and k >= frozen_from:
            if frozen is None:
                frozen = scan.ranges.copy()
            ranges = frozen
        else:
            ranges = scan.ranges
        t0 = time.perf_counter()
        est = loc.update((k + 1) * dt, odom, ranges, scan.angles, scan_stamp=(k + 1) * dt)
        if est.match is not None:
            times.append(time.perf_counter() - t0)
        out["truth"][k] = q[:3]
        out["odom"][k] = odom
        out["estimate"][k] = est.pose
        cov[k] = est.covariance
        status[k] = int(est.status)
        if est.reason and est.reason not in reasons:
            reasons.append(est.reason)
        degenerate.append(est.degenerate)
    return Drive(out["truth"], out["odom"], out["estimate"], cov, status, reasons, degenerate, np.array(times))


def summary(d: Drive, skip: int = 0) -> str:
    pos, yaw = d.errors(skip)
    counts = {s.name: int(np.sum(d.status[skip:] == s)) for s in LocalisationStatus}
    return (f"pos mm median {1000 * np.median(pos):.2f} p99 {1000 * np.percentile(pos, 99):.2f} max "
            f"{1000 * pos.max():.2f}; yaw deg median {math.degrees(np.median(yaw)):.3f} p99 "
            f"{math.degrees(np.percentile(yaw, 99)):.3f}; {counts}")


def seen_free(points_w: np.ndarray, pose: tuple[float, float, float], angles: np.ndarray, ranges: np.ndarray,
              margin: float = 0.02, free_range: float | None = None) -> np.ndarray:
    """The point memory's free-space test before issue 23, the reference of the grid's clearing and of the edge
    kernels (tests/scan/test_scan_obstacle_grid.py, test_scan_edges.py). Mask (k,) of the world points (k, 2) that the scan saw to be empty: the beam nearest to the point's bearing
    from the scanner (within half a beam spacing; pose (x, y, yaw) in the same frame, ``angles`` evenly spaced in
    the scanner frame) passed through the point, by more than ``margin`` [m] beyond its projection on the beam.

    A beam passed through the point when it returned a hit farther along it. With ``free_range`` [m] (range_max),
    a +inf beam (REP 117: no return within range_max) passed through every point nearer than ``free_range`` too;
    without it +inf proves nothing. A NaN beam (invalid) and a -inf beam (blocked at the window) never clear
    anything, and points beyond the field of view are never free."""
    b = angles.shape[0]
    if b < 2 or points_w.shape[0] == 0:
        return np.zeros(points_w.shape[0], bool)
    x, y, yaw = pose
    rel = points_w - (x, y)
    inc = (angles[-1] - angles[0]) / (b - 1)
    a = np.arctan2(rel[:, 1], rel[:, 0]) - (yaw + angles[0])
    a = np.mod(a + 0.5 * inc, 2.0 * math.pi) - 0.5 * inc  # bearing from the first beam, in [-inc/2, 2 pi - inc/2)
    idx = np.rint(a / inc)
    inside = idx <= b - 1
    along = np.hypot(rel[:, 0], rel[:, 1]) * np.cos(a - idx * inc)
    r = ranges[np.minimum(idx, b - 1).astype(np.intp)]
    if free_range is None:  # only hits count
        r = np.where(np.isfinite(r), r, np.nan)
    else:  # +inf: free up to range_max
        r = np.where(r == np.inf, free_range, r)
    with np.errstate(invalid="ignore"):
        return inside & (r > along + margin)
