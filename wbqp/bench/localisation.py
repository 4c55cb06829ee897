"""``wbqp bench --matcher``: the scan matcher and the localiser per scan, against small_gicp's ICP, on the scans of
a seeded drive round a mapped room (issue 23).

**The drive.** A 6 x 5 m room (four walls, a pillar, two boxes; :data:`ROOM`) rasterised at the robot's scanner
height (:func:`wbqp.world.raster.rasterise`, 0.02 m, ``wbqp map``'s default) gives the map and its distance field.
The base drives laps round it (:data:`LEGS`: 4.6 m, a quarter turn, 3.7 m, a quarter turn, 4.9 m, a quarter turn,
3.7 m, a quarter turn, 0.3 m at 0.25 m/s and 0.5 rad/s: 81.4 s, back to the start :data:`START` on the commanded
path), its centre 0.43 m or more from every obstacle, with the simulator's slip (multiplicative 0.05, additive 0.005 m/s,
0.005 m/s, 0.01 rad/s; :func:`wbqp.sim.simulator.slip_velocity`); odometry integrates the commanded velocity, the
truth the slipped one (:func:`wbqp.sim.simulator.integrate_base`, three steps between scans). The robot's own base
laser (:class:`wbqp.sim.RobotScanner`: its beams and range window, laser noise sigma 1 cm) scans at the true pose
at :data:`SCAN_RATE` (3000 scans: 75 s, most of a lap). Everything is drawn from ``seed``: the same seed gives
the same scans (:func:`drive_scans`).

**Per scan, timed, interleaved** (the order rotates by one each scan), warm (every kernel compiled and each
method run once before the first timed scan):

- ``wbqp-matcher``: :meth:`ScanMatcher.match` from the odometry prediction (the localiser's estimate of the last
  scan moved by the odometry increment since), its correlative search when the refinement explains too little;
- ``wbqp-localiser``: :meth:`Localiser.update` (predict, match, gate, fuse) on its own matcher;
- ``small_gicp-icp``: small_gicp's point-to-point ICP (``registration_type="ICP"``, one thread) of the scan's
  points as z = 0 points to the map's surface as points (:func:`map_points`: the field's zero level every quarter
  cell, its KdTree built once, like the distance field), from the same prediction, correspondences within 5 cm,
  at most 30 iterations, converged below 1e-5 m and 1e-5 rad (the matcher's tolerance). Its time is the
  ``align`` call with the point cloud's construction; the scan's points are given (the matcher's time includes
  turning the ranges into points). Skipped, with a line saying so, when small_gicp is not installed.

Figures per method: median, p90, p99 [us]; the pose error against the truth (median and p99 [mm], median yaw
[deg]); for the matcher and the localiser the share of scans that ran the correlative search; the matcher's
mean Gauss-Newton steps a scan.
"""

from __future__ import annotations

import dataclasses
import math
import time
from collections.abc import Iterator
from typing import NamedTuple, TextIO

import numpy as np

from wbqp.errors import InputError

#: the room (:func:`wbqp.world.Scene.from_dict` obstacles): 6 x 5 m inside, walls 1 m high, a pillar, two boxes
ROOM = [
    {"type": "box", "name": "wall_n", "center": [0.0, 2.55, 0.5], "size": [6.2, 0.1, 1.0]},
    {"type": "box", "name": "wall_s", "center": [0.0, -2.55, 0.5], "size": [6.2, 0.1, 1.0]},
    {"type": "box", "name": "wall_e", "center": [3.05, 0.0, 0.5], "size": [0.1, 5.0, 1.0]},
    {"type": "box", "name": "wall_w", "center": [-3.05, 0.0, 0.5], "size": [0.1, 5.0, 1.0]},
    {"type": "cylinder", "name": "pillar", "center": [0.9, 1.1, 0.5], "radius": 0.12, "height": 1.0},
    {"type": "box", "name": "box_a", "center": [1.6, -1.2, 0.3], "size": [0.5, 0.4, 0.6], "yaw": 0.35},
    {"type": "box", "name": "box_b", "center": [-1.7, 1.0, 0.3], "size": [0.4, 0.6, 0.6], "yaw": -0.5},
]
#: the base's start pose (x [m], y [m], yaw [rad]) in the room
START = (-2.2, -1.9, 0.0)
#: one lap of the drive: (vx [m/s], vy [m/s], wz [rad/s], duration [s]) in base axes
LEGS = ((0.25, 0.0, 0.0, 18.4), (0.0, 0.0, 0.5, math.pi), (0.25, 0.0, 0.0, 14.8), (0.0, 0.0, 0.5, math.pi),
        (0.25, 0.0, 0.0, 19.6), (0.0, 0.0, 0.5, math.pi), (0.25, 0.0, 0.0, 14.8), (0.0, 0.0, 0.5, math.pi),
        (0.25, 0.0, 0.0, 1.2))
#: scans per second [Hz] (a Hokuyo UST's rate)
SCAN_RATE = 40.0
#: base integration steps between two scans
SUBSTEPS = 3
#: the simulator's slip: (multiplicative (1), additive [m/s, m/s, rad/s]) per base axis
SLIP = ((0.05, 0.05, 0.05), (0.005, 0.005, 0.01))
#: laser range noise sigma [m]
LASER_NOISE = 0.01
#: map resolution [m]
RESOLUTION = 0.02
#: small_gicp's ICP settings (module docstring)
ICP = {"registration_type": "ICP", "max_correspondence_distance": 0.05, "max_iterations": 30,
       "rotation_epsilon": 1e-5, "translation_epsilon": 1e-5, "num_threads": 1}
METHODS = ("wbqp-matcher", "wbqp-localiser", "small_gicp-icp")


class DriveScan(NamedTuple):
    """One scan of the drive: ``stamp`` [s], the base's ``truth`` and ``odom`` poses (3,) [m, m, rad] at it, the
    ``ranges`` (beams,) [m] (REP 117 values)."""

    stamp: float
    truth: np.ndarray
    odom: np.ndarray
    ranges: np.ndarray


def room():
    """The room of the drive as a :class:`~wbqp.world.Scene`."""
    from wbqp.world import Scene

    return Scene.from_dict({"obstacles": ROOM})


def laser_robot(robot_name: str):
    """(robot, its scanner spec with the laser noise of the benchmark); InputError for a robot without a base
    laser."""
    from wbqp.robots import load_robot

    robot = load_robot(robot_name)
    if robot.scanner is None:
        raise InputError(f"bench --matcher: robot {robot.name!r} has no base laser (no 'scanner' in its YAML)")
    return robot, dataclasses.replace(robot.scanner, noise=LASER_NOISE)


def lap_duration() -> float:
    """One lap's length [s]."""
    return sum(leg[3] for leg in LEGS)


def drive_scans(robot, spec, scans: int, seed: int = 0) -> Iterator[DriveScan]:
    """The ``scans`` scans of the drive (module docstring), in order; the ranges array is new for every scan."""
    from wbqp.sim import RobotScanner
    from wbqp.sim.simulator import integrate_base, slip_velocity

    rs = RobotScanner(robot, room(), spec=spec, seed=seed)
    rng = np.random.default_rng(seed + 1000)
    ends = np.cumsum([leg[3] for leg in LEGS])
    lap = float(ends[-1])
    h = 1.0 / (SCAN_RATE * SUBSTEPS)
    q = robot.neutral()
    q[:3] = START
    odom = np.array(START, dtype=float)
    scan = rs.scanner.new_scan()
    for i in range(scans):
        for m in range(SUBSTEPS):
            t = ((i * SUBSTEPS + m + 0.5) * h) % lap
            vx, vy, wz, _ = LEGS[min(int(np.searchsorted(ends, t)), len(LEGS) - 1)]
            sx, sy, sw = slip_velocity(vx, vy, wz, rng.standard_normal(6), SLIP[0], SLIP[1])
            integrate_base(q, sx, sy, sw, h)
            integrate_base(odom, vx, vy, wz, h)
        rs.scan(q, out=scan)
        yield DriveScan((i + 1) / SCAN_RATE, q[:3].copy(), odom.copy(), scan.ranges.copy())


def map_points(field) -> np.ndarray:
    """The map's surface as points (n, 2) for ICP: a lattice of a quarter cell projected onto the field's zero
    level, p - D(p) grad D(p), where |D| < res / 4 (a point every 5 mm along a surface of a 2 cm map)."""
    g = field.grid
    res = g.resolution
    rows, cols = g.shape
    u, v = np.meshgrid((np.arange(cols * 4) + 0.5) * res / 4, (np.arange(rows * 4) + 0.5) * res / 4)
    p = g.from_map(np.column_stack((u.ravel(), v.ravel())))
    look = field.lookup(p)
    near = np.abs(look[:, 0]) < res / 4
    return p[near] - look[near, :1] * look[near, 1:]


def _se3(pose) -> np.ndarray:
    T = np.eye(4)
    c, s = math.cos(pose[2]), math.sin(pose[2])
    T[:2, :2] = [[c, -s], [s, c]]
    T[0, 3], T[1, 3] = pose[0], pose[1]
    return T


def _icp(field):
    """small_gicp's ICP as ``align(points (n, 2), prediction) -> pose (3,)`` on ``field``'s map (module docstring),
    or None when small_gicp is not installed."""
    try:
        import small_gicp
    except ImportError:
        return None
    target = map_points(field)
    cloud = small_gicp.PointCloud(np.column_stack((target, np.zeros(len(target)))))
    tree = small_gicp.KdTree(cloud, num_threads=1)

    def align(points: np.ndarray, prediction) -> np.ndarray:
        source = small_gicp.PointCloud(np.column_stack((points, np.zeros(len(points)))))
        T = small_gicp.align(cloud, source, tree, _se3(prediction), **ICP).T_target_source
        return np.array([T[0, 3], T[1, 3], math.atan2(T[1, 0], T[0, 0])])

    return align


def run_matcher_bench(robot_name: str, scans: int, seed: int = 0, progress: TextIO | None = None) -> dict:
    """Record and time the drive's scans (module docstring); returns the JSON-ready result."""
    from wbqp.bench.runner import _machine, _progress
    from wbqp.jit import describe
    from wbqp.scan.localiser import Localiser
    from wbqp.scan.matcher import ScanMatcher
    from wbqp.scan.polar import between, compose
    from wbqp.sim import RobotScanner
    from wbqp.world import DistanceField, rasterise

    robot, spec = laser_robot(robot_name)
    rs = RobotScanner(robot, room(), spec=spec)
    angles, offset = rs.scanner.angles.copy(), rs.offset
    field = DistanceField(rasterise(rs.scanner.section, RESOLUTION))
    matcher = ScanMatcher(field, spec.range_min, spec.range_max)
    loc = Localiser(ScanMatcher(field, spec.range_min, spec.range_max), offset)
    icp = _icp(field)

    # warm: every kernel compiled (numba) and each method run once, on a scan of the start pose
    q = robot.neutral()
    q[:3] = START
    warm = rs.scan(q).ranges
    for search in (False, True):
        matcher.match(warm, angles, offset, START, search=search)
    matcher.evaluate(warm, angles, offset, START)
    loc.reset(START)
    loc.update(0.0, START, warm, angles, scan_stamp=0.0)
    if icp is not None:
        icp(matcher.points(warm, angles, offset).copy(), START)
    loc.reset(START)

    names = [m for m in METHODS if icp is not None or m != "small_gicp-icp"]
    times = {m: np.zeros(scans) for m in names}
    errors = {m: np.zeros((scans, 3)) for m in names}
    searched = {"wbqp-matcher": 0, "wbqp-localiser": 0}
    iterations = 0
    prediction_error = np.zeros(scans)
    clock = time.perf_counter
    last_odom, last_pose = START, START
    points = 0
    bar = _progress(scans, progress, "scans")
    for k, s in enumerate(drive_scans(robot, spec, scans, seed)):
        if bar:
            bar.update()
        pred = compose(last_pose, between(last_odom, s.odom))
        prediction_error[k] = math.hypot(pred[0] - s.truth[0], pred[1] - s.truth[1])
        pts = matcher.points(s.ranges, angles, offset).copy()  # for ICP (not timed)
        points += pts.shape[0]
        order = names[k % len(names):] + names[:k % len(names)]
        for name in order:
            if name == "wbqp-matcher":
                t0 = clock()
                m = matcher.match(s.ranges, angles, offset, pred)
                t1 = clock()
                pose = m.pose
                searched[name] += m.searched
                iterations += m.iterations
            elif name == "wbqp-localiser":
                t0 = clock()
                est = loc.update(s.stamp, s.odom, s.ranges, angles, scan_stamp=s.stamp)
                t1 = clock()
                pose = est.pose
                searched[name] += est.match is not None and est.match.searched
            else:
                t0 = clock()
                pose = icp(pts, pred)
                t1 = clock()
            times[name][k] = t1 - t0
            errors[name][k] = pose - s.truth
        last_odom, last_pose = s.odom, est.pose

    results = []
    for name in names:
        us = times[name] * 1e6
        e = errors[name]
        pos = np.hypot(e[:, 0], e[:, 1]) * 1e3
        yaw = np.degrees(np.abs((e[:, 2] + math.pi) % (2 * math.pi) - math.pi))
        r = {"method": name, "median_us": float(np.median(us)), "p90_us": float(np.percentile(us, 90)),
             "p99_us": float(np.percentile(us, 99)), "err_median_mm": float(np.median(pos)),
             "err_p99_mm": float(np.percentile(pos, 99)), "yaw_err_median_deg": float(np.median(yaw))}
        if name in searched:
            r["searched_share"] = searched[name] / scans
        results.append(r)
    return {"machine": _machine(), "robot": robot.name, "scans": scans, "seed": seed, "beams": int(angles.shape[0]),
            "points_mean": points / scans, "scan_rate_hz": SCAN_RATE, "duration_s": scans / SCAN_RATE,
            "laps": scans / SCAN_RATE / lap_duration(), "laser_noise_m": LASER_NOISE, "map_resolution_m": RESOLUTION,
            "prediction_error_median_mm": float(np.median(prediction_error) * 1e3),
            "matcher_iterations_mean": iterations / scans, "jit": describe(),
            "small_gicp": icp is not None, "results": results}


def format_matcher_bench(data: dict) -> str:
    """The table of :func:`run_matcher_bench` and the ratio against small_gicp."""
    lines = [(f"wbqp bench --matcher: {data['robot']}, {data['scans']} scans of {data['beams']} beams "
              f"({data['points_mean']:.0f} points on average, noise {1000 * data['laser_noise_m']:.0f} mm) at "
              f"{data['scan_rate_hz']:.0f} Hz along a {data['duration_s']:.1f} s drive ({data['laps']:.2f} laps) round "
              f"a 6 x 5 m room with slip, map {data['map_resolution_m']} m, seed {data['seed']}; {data['machine']['cpu']} "
              f"(load {data['machine']['load_1min']:.1f}); {data['jit']}"),
             (f"odometry prediction off by {data['prediction_error_median_mm']:.2f} mm median; the matcher took "
              f"{data['matcher_iterations_mean']:.1f} Gauss-Newton steps a scan on average"),
             (f"{'method':16s} {'median us':>10s} {'p90 us':>9s} {'p99 us':>9s} {'err median mm':>14s} "
              f"{'err p99 mm':>11s} {'yaw err deg':>12s} {'searched':>9s}")]
    for r in data["results"]:
        share = f"{100 * r['searched_share']:8.1f}%" if "searched_share" in r else f"{'-':>9s}"
        lines.append(f"{r['method']:16s} {r['median_us']:10.1f} {r['p90_us']:9.1f} {r['p99_us']:9.1f} "
                     f"{r['err_median_mm']:14.2f} {r['err_p99_mm']:11.2f} {r['yaw_err_median_deg']:12.4f} {share}")
    by = {r["method"]: r for r in data["results"]}
    w = by["wbqp-matcher"]["median_us"]
    if "small_gicp-icp" in by:
        lines.append(f"small_gicp ICP / wbqp matcher time: {by['small_gicp-icp']['median_us'] / w:.2f}")
    else:
        lines.append("small_gicp: not installed (pip install small_gicp), its ICP skipped")
    lines.append(f"wbqp matcher median per scan: {w:.1f} us (target <= 500)")
    return "\n".join(lines)
