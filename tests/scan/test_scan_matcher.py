"""The scan-to-map matcher: against small_gicp's point-to-point ICP, REP 117 input, robustness and its quality."""

from __future__ import annotations

import math

import numpy as np
import pytest
import small_gicp
from drive import laser, localiser_for, room

from wbqp.bench.localisation import map_points  # the map as points for ICP, as the bench does
from wbqp.errors import InputError
from wbqp.jit import reference
from wbqp.scan.matcher import (
    MatcherSettings,
    correlative_scores,
    gauss_newton_terms,
    refine_pose,
)
from wbqp.sim.scanner import RobotScanner
from wbqp.world.distance import DistanceField
from wbqp.world.scene import Scene


def _matcher(robot_name: str, scene: Scene | None = None, settings: MatcherSettings | None = None):
    robot, spec = laser(robot_name)
    loc, rs = localiser_for(robot, spec, scene if scene is not None else room(), settings=settings)
    return robot, spec, loc.matcher, rs


def _free_poses(field: DistanceField, rng: np.random.Generator, n: int, clearance: float = 0.45) -> list:
    poses = []
    while len(poses) < n:
        p = rng.uniform([-2.5, -2.0, -math.pi], [2.5, 2.0, math.pi])
        if field.distance(p[None, :2])[0] > clearance:
            poses.append(p)
    return poses


def _se3(pose: np.ndarray) -> np.ndarray:
    T = np.eye(4)
    c, s = math.cos(pose[2]), math.sin(pose[2])
    T[:2, :2] = [[c, -s], [s, c]]
    T[:2, 3] = pose[:2]
    return T


@pytest.mark.parametrize("robot_name", ["youbot", "hsr"])
def test_matcher_agrees_with_small_gicp_icp(robot_name):
    """20 recorded scans (sigma 1 cm) at random free poses of the room, predictions 1 cm / 0.6 deg off: the
    matcher's pose and small_gicp's point-to-point ICP (a planar scan as z = 0 points, the map as points on the
    field's zero level) agree within 3 mm and 0.1 deg on every scan, and the matcher is no less accurate
    (measured: youBot |matcher - ICP| median 0.9 mm, max 2.2 mm; HSR 0.2 / 0.7 mm)."""
    _, _, matcher, rs = _matcher(robot_name)
    target = map_points(matcher.field)
    target3 = np.column_stack((target, np.zeros(len(target))))
    rng = np.random.default_rng(2)
    scans = RobotScanner(rs.robot, room(), spec=rs.scanner.spec, seed=5)
    q = rs.robot.neutral()
    ours, icp = [], []
    for pose in _free_poses(matcher.field, rng, 20):
        q[:3] = pose
        scan = scans.scan(q)
        pred = pose + rng.normal(0.0, [0.01, 0.01, 0.01])
        m = matcher.match(scan.ranges, scan.angles, rs.offset, pred)
        assert m.ok and m.inlier_share > 0.95
        pts = matcher.points(scan.ranges, scan.angles, rs.offset)
        res = small_gicp.align(target3, np.column_stack((pts, np.zeros(len(pts)))), _se3(pred),
                               registration_type="ICP", downsampling_resolution=1e-4,
                               max_correspondence_distance=0.05, max_iterations=200, rotation_epsilon=1e-7,
                               translation_epsilon=1e-7, num_threads=1)
        T = res.T_target_source
        ours.append(m.pose - pose)
        icp.append(np.array([T[0, 3], T[1, 3], math.atan2(T[1, 0], T[0, 0])]) - pose)
    ours, icp = np.array(ours), np.array(icp)
    gap = ours - icp
    assert np.hypot(gap[:, 0], gap[:, 1]).max() < 0.003
    assert np.degrees(np.abs(gap[:, 2])).max() < 0.1
    assert np.median(np.hypot(ours[:, 0], ours[:, 1])) <= np.median(np.hypot(icp[:, 0], icp[:, 1])) + 5e-4


def test_points_are_the_finite_ranges_in_the_window():
    _, spec, matcher, _ = _matcher("youbot")
    angles = np.linspace(-1.0, 1.0, 8)
    ranges = np.array([1.0, np.inf, -np.inf, np.nan, 0.01, 9.0, spec.range_min, spec.range_max])
    offset = (0.2, -0.1, 0.3)
    pts = matcher.points(ranges, angles, offset)
    keep = [0, 6, 7]
    r, a = ranges[keep], angles[keep] + offset[2]
    assert np.allclose(pts, np.column_stack((0.2 + r * np.cos(a), -0.1 + r * np.sin(a))), atol=1e-12)


def test_unmapped_obstacles_do_not_pull_the_match():
    # a box and a person-sized cylinder the map does not have, close in front of the robot (a third of the beams)
    extra = [{"type": "box", "name": "crate", "center": [-0.9, -1.3, 0.3], "size": [0.4, 0.4, 0.6], "yaw": 0.4},
             {"type": "cylinder", "name": "person", "center": [-1.1, -2.1, 0.9], "radius": 0.2, "height": 1.8}]
    robot, spec, matcher, rs = _matcher("youbot")
    scans = RobotScanner(robot, room(extra), spec=spec, seed=3)
    q = robot.neutral()
    q[:3] = (-1.9, -1.8, 0.0)
    errors = []
    for k in range(20):
        scan = scans.scan(q)
        m = matcher.match(scan.ranges, scan.angles, rs.offset, q[:3] + (0.01, -0.01, 0.01 * (k % 3 - 1)))
        assert m.ok and m.inlier_share < 0.8  # the unmapped points are outliers, not fitted
        errors.append(math.hypot(*(m.pose[:2] - q[:2])))
    assert np.median(errors) < 0.003


def test_bad_and_thin_data_give_a_result_that_says_so():
    _, _, matcher, rs = _matcher("hsr")
    angles = rs.scanner.angles
    none = matcher.match(np.full(angles.shape, np.inf), angles, rs.offset, (0.0, 0.0, 0.0))
    assert not none.ok and none.reason.startswith("too few points: 0 <") and none.points == 0
    assert np.array_equal(none.pose, [0.0, 0.0, 0.0])
    shapes = matcher.match(np.ones(5), angles, rs.offset, (0.0, 0.0, 0.0))
    assert not shapes.ok and "one shape" in shapes.reason
    nan_pose = matcher.match(np.ones(angles.shape), angles, rs.offset, (0.0, math.nan, 0.0))
    assert not nan_pose.ok and "finite" in nan_pose.reason


def test_a_scan_the_map_does_not_explain_is_not_ok():
    corridor = Scene.from_dict({"obstacles": [
        {"type": "box", "name": "a", "center": [0.0, 0.6, 0.5], "size": [8.0, 0.1, 1.0]},
        {"type": "box", "name": "b", "center": [0.0, -0.6, 0.5], "size": [8.0, 0.1, 1.0]}]})
    robot, spec, matcher, rs = _matcher("hsr")
    q = robot.neutral()
    q[:3] = (0.0, 0.0, 0.3)
    scan = RobotScanner(robot, corridor, spec=spec, seed=0).scan(q)
    m = matcher.match(scan.ranges, scan.angles, rs.offset, q[:3])
    assert not m.ok and m.searched and m.reason.startswith("scan not explained")


@pytest.mark.parametrize("robot_name", ["youbot", "hsr"])
def test_a_slip_jump_is_recovered(robot_name):
    # the refinement's wide first stage (0.3 m) pulls in from a 0.26 m, 7 deg jump by itself
    robot, spec, matcher, rs = _matcher(robot_name)
    scans = RobotScanner(robot, room(), spec=spec, seed=1)
    q = robot.neutral()
    q[:3] = (-0.6, -1.0, 0.4)
    scan = scans.scan(q)
    m = matcher.match(scan.ranges, scan.angles, rs.offset, q[:3] + (0.2, -0.17, 0.12))
    assert m.ok and math.hypot(*(m.pose[:2] - q[:2])) < 0.003 and abs(m.pose[2] - q[2]) < math.radians(0.1)


@pytest.mark.parametrize("robot_name", ["youbot", "hsr"])
def test_the_correlative_search_reseeds_beyond_the_refinements_reach(robot_name):
    """With a first stage as narrow as the second (0.05 m), a pose 0.32 m and 8 deg off is beyond the refinement:
    alone it ends at a wrong pose (youBot: 13 % inliers; HSR: 54 %, 67 mm off); the search over its window finds
    the right one. The youBot's refinement explains too little, so the search runs by itself."""
    narrow = MatcherSettings(coarse_truncation=0.05)
    robot, spec, matcher, rs = _matcher(robot_name, settings=narrow)
    scan = RobotScanner(robot, room(), spec=spec, seed=1).scan(np.r_[-0.6, -1.0, 0.4, robot.neutral()[3:]])
    truth = np.array([-0.6, -1.0, 0.4])
    pred = truth + (0.25, 0.2, 0.14)
    alone = matcher.match(scan.ranges, scan.angles, rs.offset, pred, search=False)
    assert math.hypot(*(alone.pose[:2] - truth[:2])) > 0.05
    m = matcher.match(scan.ranges, scan.angles, rs.offset, pred, search=True if robot_name == "hsr" else None)
    assert m.ok and m.searched and m.inlier_share > 0.95
    assert math.hypot(*(m.pose[:2] - truth[:2])) < 0.003 and abs(m.pose[2] - truth[2]) < math.radians(0.1)


def test_a_thin_walls_far_side_never_attracts_the_match():
    """Facing a 0.1 m wall from 0.5 m with the prediction 0.1 m too far back, the scan fits the wall's outer face
    (a zero level too) unless points must face the scanner."""
    robot, spec, matcher, rs = _matcher("youbot")
    scans = RobotScanner(robot, room(), spec=spec, seed=4)
    q = robot.neutral()
    for pose in ((-2.2, -1.9, -math.pi / 2), (2.3, 0.4, 0.0)):
        q[:3] = pose
        scan = scans.scan(q)
        c, s = math.cos(pose[2]), math.sin(pose[2])
        pred = q[:3] + (0.1 * c, 0.1 * s, 0.0)  # 0.1 m further along the view: the points beyond the wall
        m = matcher.match(scan.ranges, scan.angles, rs.offset, pred)
        assert math.hypot(*(m.pose[:2] - q[:2])) < 0.005


def test_a_corridor_reports_the_axis_it_cannot_fix():
    corridor = Scene.from_dict({"obstacles": [
        {"type": "box", "name": "a", "center": [0.0, 0.8, 0.5], "size": [60.0, 0.1, 1.0]},
        {"type": "box", "name": "b", "center": [0.0, -0.8, 0.5], "size": [60.0, 0.1, 1.0]}]})
    robot, spec, matcher, rs = _matcher("hsr", corridor)
    q = robot.neutral()
    q[:3] = (1.0, 0.1, 0.2)
    scan = RobotScanner(robot, corridor, spec=spec, seed=0).scan(q)
    pred = q[:3] + (0.03, -0.01, 0.01)
    m = matcher.match(scan.ranges, scan.angles, rs.offset, pred)
    assert m.ok and m.degenerate.shape == (1, 3)
    assert abs(m.degenerate[0, 0]) > 0.999  # along x
    assert abs(m.pose[0] - pred[0]) < 1e-9  # x stays the prediction
    assert abs(m.pose[1] - q[1]) < 0.002 and abs(m.pose[2] - q[2]) < math.radians(0.1)
    assert np.allclose(m.information @ m.degenerate[0], 0.0, atol=1e-6 * np.abs(m.information).max())


def test_covariance_matches_the_spread_of_repeated_scans():
    robot, spec, matcher, rs = _matcher("youbot")
    scans = RobotScanner(robot, room(), spec=spec, seed=7)
    q = robot.neutral()
    q[:3] = (0.3, -0.5, 0.7)
    poses, covs = [], []
    for _ in range(200):
        scan = scans.scan(q)
        m = matcher.match(scan.ranges, scan.angles, rs.offset, q[:3])
        poses.append(m.pose)
        covs.append(m.covariance)
    spread = np.std(np.array(poses), axis=0)
    stated = np.sqrt(np.diag(np.mean(covs, axis=0)))
    assert np.all(spread < 1.5 * stated) and np.all(spread > 0.5 * stated)


@pytest.mark.parametrize("bad", [{"huber": 0.0}, {"truncation": 0.5}, {"min_inlier_share": 1.5},
                                 {"search_radius": -1.0}, {"max_iterations": 0}])
def test_bad_settings_are_refused(bad):
    with pytest.raises(InputError):
        MatcherSettings(**bad)


def test_jit_and_reference_agree():
    _, spec, matcher, rs = _matcher("youbot")
    scan = RobotScanner(rs.robot, room(), spec=spec, seed=2).scan(np.r_[0.4, -0.3, 0.9, rs.robot.neutral()[3:]])
    pts = matcher.points(scan.ranges, scan.angles, rs.offset).copy()
    args = (*matcher.field.arrays, pts, rs.offset[0], rs.offset[1])
    H1, g1, H2, g2 = np.zeros((3, 3)), np.zeros(3), np.zeros((3, 3)), np.zeros(3)
    st = matcher.settings
    a = gauss_newton_terms(*args, 0.41, -0.29, 0.91, st.huber, 0.3, st.length, H1, g1)
    b = reference(gauss_newton_terms)(*args, 0.41, -0.29, 0.91, st.huber, 0.3, st.length, H2, g2)
    assert a[0] == b[0] and math.isclose(a[1], b[1], rel_tol=1e-12)
    assert np.allclose(H1, H2, rtol=1e-12, atol=0) and np.allclose(g1, g2, rtol=1e-12, atol=1e-15)
    poses = [np.array([0.41, -0.29, 0.91]), np.array([0.41, -0.29, 0.91])]
    work = [(np.zeros((3, 3)), np.zeros(3), np.zeros(3), np.zeros((3, 3))) for _ in range(2)]
    out = []
    for fn, pose, w in zip((refine_pose, reference(refine_pose)), poses, work):
        out.append(fn(*args, pose, st.huber, st.truncation, st.coarse_truncation, st.tolerance, st.coarse_tolerance,
                      st.max_step, st.length, 0.25, st.max_iterations, *w))
    assert out[0][:2] == out[1][:2] and np.allclose(poses[0], poses[1], rtol=0, atol=1e-10)
    scores = [np.zeros((3, 5, 5)), np.zeros((3, 5, 5))]
    for fn, s in zip((correlative_scores, reference(correlative_scores)), scores):
        fn(*args, 0.4, -0.3, 0.9, 0.02, 0.02, 0.05, s)
    assert np.allclose(scores[0], scores[1], rtol=1e-12, atol=1e-12)
