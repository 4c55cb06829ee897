"""The base laser's health check under REP 117 (issue 27; issue 26 item 8): open space is a usable scan, a blind
laser (every beam NaN, or every beam -inf: the scanner inside or against an obstacle) is a fault that says which,
and a surface seen near on many beams that vanishes from them at once (a laser failing to +inf or to range_max) is
an implausible scan until it is seen again. Driven by hand, tick by tick (``ScanMonitor.check``)."""

from __future__ import annotations

import math

import numpy as np
import pytest

from wbqp.control.interface import (
    SCAN_BLOCKED,
    SCAN_IMPLAUSIBLE,
    SCAN_INVALID,
    ResolverInput,
    ScanMonitor,
)
from wbqp.robots import load_robot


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
