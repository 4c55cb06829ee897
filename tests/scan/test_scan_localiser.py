"""Localisation (odometry + scan matching) on synthetic drives with the simulator's slip model and 1 cm laser noise.

Targets of issue 23: localisation error median <= 2 mm and 0.1 deg, p99 <= 10 mm; <= 5 mm median with an unmapped
box in view; a corridor reports the axis it cannot fix and is never confidently wrong; a frozen scan and a scan
the map does not explain are non-OK within 3 ticks.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from drive import UNMAPPED, drive, laser, localiser_for, room

from wbqp.scan.localiser import LocalisationStatus, OdometryNoise
from wbqp.world.scene import Scene

CORRIDOR = Scene.from_dict({"obstacles": [
    {"type": "box", "name": "left", "center": [0.0, 0.85, 0.5], "size": [60.0, 0.1, 1.0]},
    {"type": "box", "name": "right", "center": [0.0, -0.85, 0.5], "size": [60.0, 0.1, 1.0]}]})


@pytest.mark.parametrize("robot_name", ["youbot", "hsr"])
def test_localisation_accuracy_on_a_drive_round_the_room(robot_name):
    """75 s, 7.5 k ticks round the room with slip (multiplicative 0.05, additive 0.005 m/s, 0.01 rad/s). Measured:
    youBot median 0.39 mm, p99 1.2 mm, 0.009 deg; HSR 0.26 / 0.8 mm, 0.006 deg; odometry drifts 17 mm."""
    d = drive(robot_name)
    pos, yaw = d.errors()
    assert np.median(pos) <= 0.002 and np.percentile(pos, 99) <= 0.010
    assert math.degrees(np.median(yaw)) <= 0.1
    drift = np.hypot(*(d.odom[-1, :2] - d.truth[-1, :2]))
    assert drift > 0.01 and pos[-1] < drift / 5  # the map removes the drift odometry accumulates
    assert np.mean(d.status == LocalisationStatus.OK) > 0.99 and not np.any(d.status == LocalisationStatus.FAULT)


@pytest.mark.parametrize("robot_name", ["youbot", "hsr"])
def test_an_unmapped_box_in_view(robot_name):
    d = drive(robot_name, world=room([UNMAPPED]))
    pos, _ = d.errors()
    assert np.median(pos) <= 0.005 and np.percentile(pos, 99) <= 0.010


@pytest.mark.parametrize("robot_name", ["youbot", "hsr"])
def test_a_corridor_stays_on_odometry_along_its_axis_and_says_so(robot_name):
    d = drive(robot_name, world=CORRIDOR, map_scene=CORRIDOR, start=(-3.0, 0.1, 0.05),
              legs=((0.25, 0.0, 0.0, 20.0),), seed=3)
    e = d.estimate - d.truth
    std_x = np.sqrt(d.covariance[:, 0, 0])
    assert np.all(d.status == LocalisationStatus.DEGRADED)
    assert all("on odometry along x-y (+1.00, +0.00)" in r for r in d.reasons)
    assert all(g.shape == (1, 3) and abs(g[0, 0]) > 0.99 for g in d.degenerate)
    assert np.all(np.abs(e[:, 0]) <= 3.0 * std_x)  # never confidently wrong along the axis
    assert np.all(np.diff(std_x) >= 0.0) and std_x[-1] > std_x[0] + 0.001  # its uncertainty grows with travel
    assert np.abs(e[:, 1]).max() < 0.003 and math.degrees(np.abs(e[:, 2]).max()) < 0.1  # across: fixed


@pytest.mark.parametrize("robot_name", ["youbot", "hsr"])
def test_a_frozen_scan_is_a_fault_within_3_ticks(robot_name):
    """From tick 300 the driver repeats its last ranges with fresh stamps while the base drives on."""
    d = drive(robot_name, frozen_from=300, ticks=600)
    assert np.all(d.status[:300] == LocalisationStatus.OK)
    first = 300 + int(np.argmax(d.status[300:] != LocalisationStatus.OK))
    assert first <= 302 and np.all(d.status[first:] == LocalisationStatus.FAULT)
    assert any(r.startswith("frozen scan: ranges unchanged while odometry moved") for r in d.reasons)
    # the frozen scan is not used: the estimate follows odometry instead of being pulled back to tick 300
    pos, _ = d.errors()
    assert pos[-1] < 0.02 and np.hypot(*(d.estimate[-1, :2] - d.estimate[300, :2])) > 0.5


@pytest.mark.parametrize("robot_name", ["youbot", "hsr"])
def test_a_slip_jump_is_relocalised(robot_name):
    d = drive(robot_name, jump=(500, (0.06, -0.04, 0.03)), ticks=900)
    pos, yaw = d.errors()
    assert pos[499] < 0.003 and d.status[500] == LocalisationStatus.DEGRADED
    assert any(r.startswith("relocalised") for r in d.reasons)
    assert pos[501:].max() < 0.005 and math.degrees(yaw[501:].max()) < 0.1
    assert np.all(d.status[501:] != LocalisationStatus.FAULT)


@pytest.mark.parametrize("robot_name", ["youbot", "hsr"])
def test_a_scan_no_pose_near_the_prediction_explains_is_a_fault_within_3_ticks(robot_name):
    # the map is the room, the robot is in the corridor
    d = drive(robot_name, world=CORRIDOR, start=(-2.2, 0.0, 0.0), ticks=20)
    assert d.status[0] != LocalisationStatus.OK and np.all(d.status[1:] == LocalisationStatus.FAULT)
    assert any(r.startswith("no pose near the prediction explains 2 scans in a row") for r in d.reasons)


def _localiser(robot_name="youbot"):
    robot, spec = laser(robot_name)
    loc, rs = localiser_for(robot, spec, room())
    return loc, rs


def test_bad_input_never_raises():
    loc, rs = _localiser()
    a = rs.scanner.angles
    loc.reset((0.0, 0.0, 0.0))
    est = loc.update(0.0, (math.nan, 0.0, 0.0))
    assert est.status == LocalisationStatus.FAULT and "not finite" in est.reason
    assert loc.update(1.0, (0.0, 0.0, 0.0)).status == LocalisationStatus.DEGRADED  # no scan yet
    assert "time went backwards" in loc.update(0.5, (0.0, 0.0, 0.0)).reason
    est = loc.update(1.1, (0.0, 0.0, 0.0), np.ones(3), a)
    assert est.status == LocalisationStatus.FAULT and est.reason.startswith("bad scan")
    est = loc.update(1.15, (0.0, 0.0, 0.0), ["far"] * a.shape[0], a)
    assert est.status == LocalisationStatus.FAULT and est.reason.startswith("bad scan: not numbers")
    est = loc.update(1.2, (0.0, 0.0, 0.0), np.full(a.shape, np.inf), a)
    assert est.status == LocalisationStatus.DEGRADED and "too few points" in est.reason
    est = loc.update(1.3, (0.0, 0.0, 0.0), np.full(a.shape, np.nan), a)
    assert est.status == LocalisationStatus.DEGRADED
    assert np.all(np.isfinite(est.pose)) and np.all(np.isfinite(est.covariance))


def test_a_repeated_stamp_is_no_new_scan_and_a_gap_is_degraded():
    loc, rs = _localiser()
    q = rs.robot.neutral()
    q[:3] = (-2.2, -1.9, 0.0)
    scan = rs.scan(q)
    loc.reset(q[:3])
    assert loc.update(0.0, q[:3], scan.ranges, scan.angles, scan_stamp=0.0).status == LocalisationStatus.OK
    for k in range(1, 40):  # the base moves, the same scan message is seen again (same stamp): prediction only
        q[0] += 0.002
        est = loc.update(0.01 * k, q[:3], scan.ranges, scan.angles, scan_stamp=0.0)
        assert est.match is None and est.status == LocalisationStatus.OK
    est = loc.update(0.6, q[:3], scan.ranges, scan.angles, scan_stamp=0.0)
    assert est.status == LocalisationStatus.DEGRADED and est.reason.startswith("no new scan for 0.60 s")


def test_odometry_noise_grows_the_covariance_as_stated():
    loc, _ = _localiser()
    loc.reset((0.0, 0.0, 0.0), np.zeros((3, 3)))
    loc.update(0.0, (0.0, 0.0, 0.0))
    loc.update(0.01, (0.003, 0.0, 0.0))
    rel, vel = OdometryNoise().relative, OdometryNoise().velocity
    expected = np.diag([(rel[0] * 0.003) ** 2 + (vel[0] * 0.01) ** 2, (vel[1] * 0.01) ** 2, (vel[2] * 0.01) ** 2])
    assert np.allclose(loc.covariance, expected, rtol=1e-12, atol=0)
    assert np.allclose(loc.pose, [0.003, 0.0, 0.0])
    T = loc.map_from_odom((0.003, 0.0, 0.0))
    assert np.allclose(T, (0.0, 0.0, 0.0), atol=1e-15)


def test_the_prediction_is_the_stated_formula_over_many_ticks():
    """Odometry only, random increments and periods (the period changing too): the pose and covariance equal the
    module docstring's mu <- compose(mu, d), P <- F P F^T + G Q G^T computed with fresh arrays, to 1e-12
    relative."""
    from wbqp.scan.polar import between, compose

    loc, _ = _localiser()
    rng = np.random.default_rng(31)
    rel, vel = np.array(OdometryNoise().relative), np.array(OdometryNoise().velocity)
    mu, P = np.array([0.3, -0.2, 0.4]), np.diag([1e-4, 2e-4, 3e-5])
    loc.reset(mu, P)
    odom, t = np.array([1.0, 2.0, -0.5]), 0.0
    loc.update(t, odom)
    for k in range(200):
        dt = 0.01 if k < 120 else 0.02
        step = np.array([0.004, -0.002, 0.01]) * rng.normal(size=3)
        new = np.array(compose(odom, step))
        t += dt
        loc.update(t, new)
        d = between(odom, new)
        c, s = math.cos(mu[2]), math.sin(mu[2])
        F = np.array([[1.0, 0.0, -s * d[0] - c * d[1]], [0.0, 1.0, c * d[0] - s * d[1]], [0.0, 0.0, 1.0]])
        G = np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])
        P = F @ P @ F.T + G @ np.diag((rel * np.abs(d)) ** 2 + (vel * dt) ** 2) @ G.T
        mu = np.array(compose(mu, d))
        odom = new
    np.testing.assert_allclose(loc.pose, mu, rtol=1e-12, atol=1e-15)
    np.testing.assert_allclose(loc.covariance, P, rtol=1e-12, atol=0)
