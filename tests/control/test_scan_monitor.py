"""The base laser's health check under REP 117 (issue 27; issue 26 item 8): open space is a usable scan, a blind
laser (every beam NaN, or every beam -inf: the scanner inside or against an obstacle) is a fault that says which,
and a surface seen near on many beams that vanishes from them at once (a laser failing to +inf or to range_max) is
an implausible scan until it is seen again; a scan whose ranges stay bit for bit the same while the believed base
moves (a driver republishing its last ranges with fresh stamps, issue 23) is frozen, and neither a robot standing
still with a noiseless laser nor a noisy live scan is. Driven by hand, tick by tick (``ScanMonitor.check``)."""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest

from wbqp.control.interface import ResolverInput
from wbqp.errors import InputError
from wbqp.robots import load_robot
from wbqp.scan.monitor import (
    FROZEN_MOTION,
    SCAN_BLOCKED,
    SCAN_FROZEN,
    SCAN_IMPLAUSIBLE,
    SCAN_INVALID,
    FrozenScan,
    ScanMonitor,
)


@pytest.fixture(scope="module")
def youbot():
    return load_robot("youbot")


def _inp(robot, ranges: np.ndarray, t: float = 0.0) -> ResolverInput:
    return ResolverInput(t, 0.01, robot.neutral(), np.zeros(robot.nv), np.zeros(6), np.zeros(3), np.eye(3),
                         scan_angles=robot.scanner.angles(), scan_ranges=ranges, scan_time=t)


def _wall(robot, distance: float) -> np.ndarray:
    """The ranges of a wall ``distance`` ahead of the scanner, +inf beyond range_max (as the scanner gives them)."""
    a = robot.scanner.angles()
    with np.errstate(divide="ignore"):
        r = distance / np.cos(a)
    return np.where((np.cos(a) > 0) & (r <= robot.scanner.range_max), r, np.inf)


def test_open_space_is_usable_and_a_blind_scan_says_why(youbot):
    n = youbot.scanner.beams
    m = ScanMonitor(youbot.scanner)
    assert m.check(_inp(youbot, np.full(n, np.inf))) == "" and m.started  # nothing within range: free space
    assert ScanMonitor(youbot.scanner).check(_inp(youbot, np.full(n, np.nan))) == SCAN_INVALID
    blocked = ScanMonitor(youbot.scanner).check(_inp(youbot, np.full(n, -np.inf)))  # range 0 on every beam
    assert blocked == SCAN_BLOCKED and "inside or against an obstacle" in blocked
    legacy = np.full(n, youbot.scanner.range_max + 1.0)  # a finite code beyond the window: invalid, not free
    assert ScanMonitor(youbot.scanner).check(_inp(youbot, legacy)) == SCAN_INVALID
    few = _wall(youbot, 1.0)
    few[: n // 2] = np.nan  # half the beams invalid: still usable (more than max_invalid = 95 % needed)
    assert ScanMonitor(youbot.scanner).check(_inp(youbot, few)) == ""


@pytest.mark.parametrize("failure", ["inf", "range_max", "half"])
def test_a_near_wall_vanishing_at_once_is_implausible_until_seen_again(youbot, failure):
    m = ScanMonitor(youbot.scanner)
    wall = _wall(youbot, 0.15)
    assert m.check(_inp(youbot, wall)) == ""
    bad = {"inf": np.full_like(wall, np.inf), "range_max": np.full_like(wall, youbot.scanner.range_max),
           "half": np.where(np.arange(wall.shape[0]) % 2 == 0, np.inf, wall)}[failure]
    for k in range(1, 50):  # the fault lasts while the laser keeps failing: the reference stays the last good scan
        assert m.check(_inp(youbot, bad, 0.01 * k)) == SCAN_IMPLAUSIBLE
    assert m.check(_inp(youbot, wall, 0.5)) == ""  # the wall is seen again


def test_an_edge_sweeping_past_or_a_wall_left_slowly_is_plausible(youbot):
    """The base driving past the end of a wall: a few beams a tick flip from near to +inf; the base backing away
    from a wall at 0.1 m/s: the ranges grow by a millimetre a tick."""
    m = ScanMonitor(youbot.scanner)
    wall = _wall(youbot, 0.3)
    assert m.check(_inp(youbot, wall)) == ""
    for k in range(1, 60):
        r = wall.copy()
        r[: 2 * k] = np.inf  # two more beams a tick lose the wall
        assert m.check(_inp(youbot, r, 0.01 * k)) == "", k
    m = ScanMonitor(youbot.scanner)
    for k in range(300):
        assert m.check(_inp(youbot, _wall(youbot, 0.15 + 0.001 * k), 0.01 * k)) == "", k


def test_reset_forgets_the_reference(youbot):
    m = ScanMonitor(youbot.scanner)
    assert m.check(_inp(youbot, _wall(youbot, 0.15))) == ""
    m.reset()
    assert not m.started
    assert m.check(_inp(youbot, np.full(youbot.scanner.beams, math.inf))) == ""  # a new run: open space


# -- frozen scans (issue 23): a driver republishing its last ranges with fresh stamps -------------------------------
ROOM = {"obstacles": [{"type": "box", "name": "wall", "center": [0.8, 0.0, 0.5], "size": [0.1, 4.0, 1.0]},
                      {"type": "box", "name": "side", "center": [0.0, 1.2, 0.5], "size": [4.0, 0.1, 1.0]},
                      {"type": "cylinder", "name": "pillar", "center": [0.4, -0.6, 0.5], "radius": 0.1,
                       "height": 1.0}]}


def _drive(robot, poses, *, noise: float = 0.0, freeze: int | None = None, every: int = 1) -> list[str]:
    """The monitor's verdict at each base pose of ``poses`` (k, 3), a tick of 0.01 s each, the laser scanning the
    room every ``every`` ticks (a message repeated with its own stamp between) with range noise ``noise`` [m]
    (seeded), its ranges frozen from tick ``freeze`` on with fresh stamps."""
    from wbqp.sim import RobotScanner
    from wbqp.world import Scene

    spec = dataclasses.replace(robot.scanner, noise=noise)
    laser = RobotScanner(robot, Scene.from_dict(ROOM), spec=spec, seed=7)
    m = ScanMonitor(robot.scanner)
    q = robot.neutral()
    ranges, stamp, out = None, 0.0, []
    for k, pose in enumerate(poses):
        q[:3] = pose
        t = 0.01 * k
        if k % every == 0:
            stamp = t
            if freeze is None or k < freeze or ranges is None:
                ranges = laser.scan(q).ranges.copy()
        inp = _inp(robot, ranges, t)
        inp.q, inp.scan_time = q, stamp
        out.append(m.check(inp))
    return out


def _line(n: int, step: float = 0.001, turn: float = 0.0) -> np.ndarray:
    """n base poses from the origin along x, ``step`` [m] and ``turn`` [rad] a tick."""
    k = np.arange(n)
    return np.column_stack((step * k, 0.02 * np.sin(0.01 * k), turn * k))


def test_a_frozen_restamped_scan_is_a_fault_within_3_ticks_until_the_ranges_change(youbot):
    """0.5 mm a tick, frozen from tick 100: the base has moved more than FROZEN_MOTION (0.2 mm) past the last live
    scan at tick 100."""
    verdicts = _drive(youbot, _line(200, step=0.0005), freeze=100)
    assert verdicts[:100] == [""] * 100
    first = verdicts.index(SCAN_FROZEN)
    assert 100 <= first <= 102 and verdicts[first:] == [SCAN_FROZEN] * (200 - first), verdicts[95:110]
    m = ScanMonitor(youbot.scanner)  # the fault lasts while the ranges stay the same, and ends when they change
    q = youbot.neutral()
    wall = _wall(youbot, 0.5)
    for k in range(5):
        q[0] = 0.001 * k
        inp = _inp(youbot, wall, 0.01 * k)
        inp.q = q
        assert m.check(inp) == ("" if k < 1 else SCAN_FROZEN), k  # 1 mm a tick: frozen at the first repeat
    inp = _inp(youbot, _wall(youbot, 0.496), 0.05)
    inp.q = q
    assert m.check(inp) == ""


def test_a_turn_with_a_frozen_scan_is_a_fault(youbot):
    verdicts = _drive(youbot, _line(120, step=0.0, turn=0.001), freeze=100)  # turning on the spot, 1 mrad a tick
    assert verdicts[:100] == [""] * 100 and SCAN_FROZEN in verdicts[100:104], verdicts[98:106]


def test_a_robot_standing_still_with_a_noiseless_scan_is_no_fault(youbot):
    """A simulated laser without noise repeats its ranges bit for bit while the base stands: a live scan (the rule
    needs motion), and a frozen one there is not detectable."""
    still = np.zeros((300, 3))
    assert _drive(youbot, still) == [""] * 300
    assert _drive(youbot, still, freeze=100) == [""] * 300  # frozen on a robot standing still: not detectable


@pytest.mark.parametrize("noise", [0.0, 0.005])
def test_a_live_scan_of_a_moving_base_is_no_fault(youbot, noise):
    """Driving and turning, standing still between, noiseless or with the Gazebo model's 5 mm: never a fault; nor a
    message repeated with its own stamp while the base moves (a laser at a quarter of the control rate)."""
    poses = np.vstack([_line(150, step=0.001, turn=0.0005), np.tile(_line(150, 0.001, 0.0005)[-1], (100, 1)),
                       _line(150, step=-0.0008)])
    assert _drive(youbot, poses, noise=noise) == [""] * poses.shape[0]
    assert _drive(youbot, poses, noise=noise, every=4) == [""] * poses.shape[0]


def test_open_space_and_unstamped_scans_are_not_judged_frozen(youbot):
    """Every beam +inf reads the same from anywhere (no hit: nothing says it should change), and an unstamped scan
    (NaN) cannot be told from the message before it."""
    m = ScanMonitor(youbot.scanner)
    q = youbot.neutral()
    wall = _wall(youbot, 0.5)
    for k in range(20):
        q[0] = 0.002 * k
        inp = _inp(youbot, np.full(youbot.scanner.beams, np.inf), 0.01 * k)
        inp.q = q
        assert m.check(inp) == "", k
        unstamped = _inp(youbot, wall, 0.01 * k)
        unstamped.q, unstamped.scan_time = q, math.nan
        assert ScanMonitor(youbot.scanner).check(unstamped) == ""


def test_a_hit_on_the_robot_itself_is_no_hit_for_the_frozen_rule():
    """Open space seen past the robot's own cable (a hit inside the footprint on one beam, every other beam +inf)
    reads the same from anywhere: no frozen scan while the base moves. The same beam hitting a wall outside the
    footprint is one (issue 23; tests/scenes/test_own_points.py's phantom hit, the HSR travelling in the open)."""
    from wbqp.scan.beams import own_intervals

    hsr = load_robot("hsr")
    inside = own_intervals(hsr)
    k = int(np.argmin(np.abs(hsr.scanner.angles() - math.radians(80.0))))
    assert inside[0][k] < 0.1 < inside[1][k]  # 0.1 m along that beam is inside the footprint
    for r_k, frozen in ((0.1, False), (2.0, True)):
        ranges = np.full(hsr.scanner.beams, np.inf)
        ranges[k] = r_k
        m = ScanMonitor(hsr.scanner, inside=inside)
        q = hsr.neutral()
        faults = []
        for tick in range(20):
            q[0] = 0.002 * tick
            inp = _inp(hsr, ranges.copy(), 0.01 * tick)
            inp.q = q
            faults.append(m.check(inp))
        assert (SCAN_FROZEN in faults) == frozen, (r_k, faults)


def test_the_frozen_rule_compares_bit_for_bit_with_nan_beams_equal():
    rule = FrozenScan(beams=4)
    m, rad = FROZEN_MOTION
    r = np.array([0.5, np.nan, np.inf, -np.inf])
    assert not rule.repeated(r)  # the first scan
    rule.move(0.6 * m, 0.0)
    assert rule.repeated(r.copy()) and not rule.moved
    rule.move(0.6 * m, 0.0)
    assert rule.repeated(r.copy()) and rule.moved  # 1.2 FROZEN_MOTION since the ranges last changed
    changed = r.copy()
    changed[0] = np.nextafter(0.5, 1.0)  # one beam, one ulp
    assert not rule.repeated(changed) and not rule.moved  # a new reference, the motion from 0
    rule.move(0.0, 1.5 * rad)
    assert rule.repeated(changed) and rule.moved  # 1.5 FROZEN_MOTION of turn
    nan_swapped = changed.copy()
    nan_swapped[[1, 2]] = nan_swapped[[2, 1]]
    assert not rule.repeated(nan_swapped)
    with pytest.raises(InputError, match="frozen_motion"):
        FrozenScan((0.001, 0.0))


def test_the_localiser_uses_the_monitors_rule():
    """One definition: the localiser's frozen scans are the monitor's (the same threshold by default)."""
    import inspect

    from wbqp.scan.localiser import Localiser

    assert inspect.signature(Localiser).parameters["frozen_motion"].default == FROZEN_MOTION


@pytest.mark.parametrize("noise", [0.0, 0.005])
def test_a_noiseless_laser_driving_along_a_corridor_repeats_its_ranges(youbot, noise):
    """A documented limit of the rule (it needs the ranges to change with the motion): a laser without noise
    translating exactly along the only surfaces it sees (two long walls, their ends beyond range_max) repeats its
    ranges bit for bit, and the monitor calls that frozen; with the Gazebo model's 5 mm of noise, as on a real
    laser, it never does."""
    from wbqp.sim import RobotScanner
    from wbqp.world import Scene

    walls = Scene.from_dict({"obstacles": [
        {"type": "box", "name": "left", "center": [0.0, 0.6, 0.5], "size": [40.0, 0.1, 1.0]},
        {"type": "box", "name": "right", "center": [0.0, -0.6, 0.5], "size": [40.0, 0.1, 1.0]}]})
    laser = RobotScanner(youbot, walls, spec=dataclasses.replace(youbot.scanner, noise=noise), seed=3)
    m = ScanMonitor(youbot.scanner)
    q = youbot.neutral()
    q[:3] = 0.0
    verdicts = []
    for k in range(50):
        q[0] = 0.001 * k
        inp = _inp(youbot, laser.scan(q).ranges.copy(), 0.01 * k)
        inp.q = q
        verdicts.append(m.check(inp))
    assert verdicts == ([""] + [SCAN_FROZEN] * 49 if noise == 0.0 else [""] * 50), verdicts[:5]
