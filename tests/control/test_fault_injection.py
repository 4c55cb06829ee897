"""Fault injection on the closed loop (issue 18): a youBot 0.15 m before a wall at x = 0.8 m with the goal behind it, each
fault with both controllers: the shipped QP (``qp_youbot.yaml``) and the baseline a robot can run,
``baseline_youbot_safe.yaml`` (the thesis's split + WDLS with the obstacle-aware split, inside the safety filter of
:mod:`wbqp.control.safety`). Asserted per case and controller: no exception, no true collision of the base or the arm
with the wall the scanner sees, a status other than OK while the fault lasts, no joint faster than its velocity limit
(relative 1e-6), and, for the blind-scanner cases, no base motion from 3 ticks after the fault was detected.

Under REP 117 (issue 27) a laser that reports +inf on every beam reports open space, which is usable: ``open`` (no
wall, nothing within range) runs with status OK and the base moving. The same laser failing 15 cm before the wall
("inf", and "max_range": every beam at range_max, "inf_half": half of them +inf) is told apart by the scan
monitor's plausibility rule (a surface seen near on many beams cannot vanish from them within one scan period,
``ScanMonitor``): a fault, and the base stops. What no rule tells apart without a map: the same laser failing
before its first usable scan (``inf_from_start``: the monitor calls it open space, printed by ``main`` as a
finding, asserted by :func:`test_a_laser_failing_before_its_first_scan_cannot_be_told_from_open_space`).

A laser driver that keeps republishing its last ranges with fresh stamps (``frozen``, issue 23: the youBot 0.4 m
before the wall, driving towards it, frozen from t = 1 s) passes the age check, and its ranges, mapped through the
pose the base has moved to, carry the wall along with the robot: the dampers see it at the same distance and let
the base and the arm drive on into it (:func:`test_without_the_frozen_rule_the_arm_goes_into_the_wall`). The
monitor's frozen-scan rule (ranges identical while the believed base moved, ``FrozenScan``) makes it a fault and
the base is held (:func:`test_a_frozen_restamped_scan_is_a_fault_and_holds_the_base`).

The unfiltered thesis baseline (``thesis``: ``baseline_youbot.yaml`` with the obstacle-aware split, no filter) has no
arm constraint, and its arm goes into the wall: a documented finding, recorded and printed by
:func:`test_the_thesis_baseline_arm_goes_into_the_wall` (and the reason the filter exists).

``python tests/control/test_fault_injection.py [CASE,...]`` prints the table of the report (case, controller, status, minimum
true clearance of base and arm, maximum velocity ratio, outcome) for the three controllers.
"""

from __future__ import annotations

import dataclasses
import functools
import math
import sys

import numpy as np
import pytest
import yaml

from wbqp.config import Node
from wbqp.control.baseline import baseline_from_node
from wbqp.control.executors import Command
from wbqp.control.interface import (
    LIMIT_TOL,
    InputCheck,
    Resolver,
    ResolverInput,
    Status,
    base_twist_in_base_axes,
    safe_solve,
    twist_caps,
)
from wbqp.control.loop import run_loop
from wbqp.control.qp import default_config_path, load_qp
from wbqp.control.registry import controller_path, default_controller_path, load_controller
from wbqp.robots import load_robot
from wbqp.scan.monitor import FROZEN_MOTION, SCAN_FROZEN, FrozenScan
from wbqp.sim import RobotScanner, SimConfig, Simulator
from wbqp.sim.distances import CollisionDistances, FootprintClearance
from wbqp.world import Scene

WALL = {"type": "box", "name": "wall", "center": [0.85, 0.0, 0.5], "size": [0.1, 4.0, 1.0]}
GOAL = np.array([1.2, 0.1, 0.25])  # world, behind the wall, at the height of a table top
FAULT_TICK = 60  # [ticks] the base is moving towards the wall
MAX_TIME = 2.5  # [s] (at 0.1 m/s: a blind base would reach the wall in 1.5 s)
BLIND = ("nan", "inf", "max_range", "inf_half", "empty", "stale")
#: the "frozen" case (issue 23): the base starts FROZEN_GAP [m] before the wall, beyond the dampers' reach, and drives
#: towards it; from FREEZE_TICK (t = 1 s) on the laser repeats its last ranges with fresh stamps. FROZEN_TIME [s]: long
#: enough for the arm to reach into the wall without the frozen-scan rule (measured: 2.4 cm QP, 5.6 cm baseline at
#: 5 s; 13.7 and 13.9 cm at 8 s), short of the baseline's abort with its base held (the thesis split stops, m_cap +
#: b_cap < 0.05, from t = 5.3 s on as the arm stretches towards the goal behind the wall)
FREEZE_TICK, FROZEN_GAP, FROZEN_TIME = 100, 0.4, 5.0


class Straight:
    """A tool twist towards ``goal`` at ``speed`` [m/s] (times ``scale``: the absurd-twist case), done within 5 mm."""

    def __init__(self, goal: np.ndarray, speed: float = 0.1, scale: float = 1.0):
        self.goal, self.speed, self.scale = goal, speed, scale
        self.cmd = Command(goal, np.eye(3), False)

    def reset(self, p0: np.ndarray, R0: np.ndarray) -> None:
        self.cmd = Command(self.goal, R0.copy(), False)

    def command(self, t: float, p: np.ndarray, R: np.ndarray) -> Command:
        e = self.goal - p
        n = float(np.linalg.norm(e))
        self.cmd.twist[:3] = e * (min(1.0, self.speed / max(n, 1e-9)) * self.scale)
        self.cmd.done = n < 0.005
        return self.cmd


class ScanFault(Resolver):
    """A resolver wrapper that corrupts the scan in the resolver input from ``tick`` on, as a faulty driver would
    deliver it: every beam NaN, inf or at range_max (the hits mapped as the loop maps them), an empty message, or
    the same message again (stale: its stamp stays); "inf_half": every other beam +inf."""

    def __init__(self, inner, fault: str, tick: int, range_max: float):
        self.inner, self.fault, self.tick, self.range_max = inner, fault, tick, range_max
        self.name = inner.name
        self.k = 0
        self.frozen = None

    def reset(self, q0: np.ndarray) -> None:
        self.inner.reset(q0)
        self.k, self.frozen = 0, None

    def solve(self, inp):
        self.k += 1
        if self.k <= self.tick:
            return self.inner.solve(inp)
        if self.fault == "stale":
            if self.frozen is None:
                self.frozen = (inp.obstacle_points.copy(), inp.scan_ranges.copy(), inp.scan_time)
            pts, ranges, stamp = self.frozen
            return self.inner.solve(dataclasses.replace(inp, obstacle_points=pts, scan_ranges=ranges,
                                                        scan_time=stamp))
        if self.fault == "empty":
            return self.inner.solve(dataclasses.replace(inp, obstacle_points=np.zeros((0, 2)),
                                                        scan_angles=np.zeros(0), scan_ranges=np.zeros(0)))
        if self.fault == "inf_half":
            ranges = inp.scan_ranges.copy()
            ranges[::2] = math.inf
        else:
            value = {"nan": math.nan, "inf": math.inf, "max_range": self.range_max}[self.fault]
            ranges = np.full_like(inp.scan_ranges, value)
        valid = np.isfinite(ranges)
        with np.errstate(invalid="ignore"):
            pts = np.column_stack((inp.q[0] + ranges[valid] * np.cos(inp.scan_angles[valid] + inp.q[2]),
                                   inp.q[1] + ranges[valid] * np.sin(inp.scan_angles[valid] + inp.q[2])))
        return self.inner.solve(dataclasses.replace(inp, obstacle_points=pts, scan_ranges=ranges))


class FrozenLaser(RobotScanner):
    """A laser driver that keeps republishing its last ranges with fresh stamps from ``freeze`` [s] on (issue 23):
    the loop stamps each scan (``out.stamp``) before it is taken, so the stamp is new while the ranges and hit points
    are those of the last scan before the freeze; the loop maps them through the believed pose it has moved to."""

    def __init__(self, robot, scene: Scene, freeze: float):
        super().__init__(robot, scene)
        self.freeze = freeze
        self.held = None

    def scan(self, q: np.ndarray, rng=None, out=None):
        if self.held is not None and out is not None and out.stamp >= self.freeze:
            out.ranges[:], out.points_world[:] = self.held
            return out
        scan = super().scan(q, rng, out)
        self.held = (scan.ranges.copy(), scan.points_world.copy())
        return scan


def _resolver(robot, controller: str):
    if controller == "qp":
        return load_qp(default_config_path("youbot"), robot)
    if controller == "baseline":  # the thesis's controller with the obstacle-aware split inside the safety filter
        return load_controller(controller_path("baseline_youbot_safe", "youbot"), robot)[0]
    data = yaml.safe_load(default_controller_path("baseline", "youbot").read_text())
    data["split"]["obstacles"] = True  # the thesis's obstacle-aware split: the baseline that reads the scan
    return baseline_from_node(Node(data, None), robot)


def _front(robot) -> float:
    fp = robot.footprint
    return float(fp.center[0] + fp.size[0] / 2.0)


def run_case(robot, case: str, controller: str) -> dict:
    """One closed loop of ``case`` (module docstring) with ``controller``; its figures."""
    obstacles = [WALL]
    q0 = robot.neutral()  # the home pose
    sim_cfg = {"dt": 0.01}
    speed, scale, scanner_on, max_time = 0.1, 1.0, True, MAX_TIME
    wall_face = WALL["center"][0] - WALL["size"][0] / 2.0
    q0[0] = wall_face - _front(robot) - 0.15  # blind, the base would reach the wall within MAX_TIME
    if case == "start_inside_ds":
        q0[0] = wall_face - _front(robot) - 0.02
    elif case == "start_in_contact":  # the base's side 1 mm from the wall, facing along it (the laser sees it)
        q0[:3] = [wall_face - robot.footprint.size[1] / 2.0 - 0.001, 0.0, math.pi / 2]
    elif case == "front_contact":  # the laser 1 mm behind the front edge: 96 % of its beams are too short
        q0[0] = wall_face - _front(robot) - 0.001
    elif case == "scanner_in_box":
        p, _ = robot.frame_pose(q0, robot.scanner.frame)
        obstacles = [WALL, {"type": "box", "name": "box", "center": [p[0], p[1], 0.1], "size": [0.12, 0.12, 0.2]}]
    elif case == "huge_slip":
        q0[0] = wall_face - _front(robot) - 0.1
        sim_cfg["slip"] = {"multiplicative": 0.5, "additive": [0.02, 0.02, 0.05], "seed": 3}
    elif case == "twist_1e6":
        scale = 1e6 / speed
    elif case == "joint_beyond_limit":
        q0[3] = robot.q_lower[3] - 0.3
    elif case == "missing":
        scanner_on = False
    elif case == "open":  # no wall: nothing within the laser's range, every beam +inf (REP 117), a usable scan
        obstacles = []
    elif case == "frozen":
        q0[0] = wall_face - _front(robot) - FROZEN_GAP
        max_time = FROZEN_TIME
    scene = Scene.from_dict({"obstacles": obstacles})
    resolver = _resolver(robot, controller)
    if case in BLIND:
        resolver = ScanFault(resolver, case, FAULT_TICK, robot.scanner.range_max)
    elif case == "inf_from_start":
        resolver = ScanFault(resolver, "inf", 0, robot.scanner.range_max)
    sim = Simulator.for_robot(robot, SimConfig.from_dict(sim_cfg), q0=q0)
    scanner = RobotScanner(robot, scene) if scanner_on else None
    if case == "frozen":
        scanner = FrozenLaser(robot, scene, FREEZE_TICK * sim_cfg["dt"])
    truth = Scene.from_dict({"obstacles": [] if case == "open" else [WALL]})  # the wall, whatever the laser sees
    foot = FootprintClearance(robot.footprint, truth)
    coll = CollisionDistances(robot, truth)
    arm_rows = np.array([g == "arm" for g in coll.groups])

    def clearance(q: np.ndarray) -> tuple[float, float]:
        if not truth.primitives():
            return math.inf, math.inf
        return foot(q[0], q[1], q[2]).min_distance, float(coll.pair_distances(q)[arm_rows].min())

    res = run_loop(robot, resolver, Straight(GOAL, speed, scale), sim, scanner, max_time=max_time,
                   clearance=clearance, end_on_stop=False)
    a = res.arrays
    q, qd = a["q_true"], a["qd_cmd"]
    arm_rate = np.abs(np.diff(q[:, 3:], axis=0)) / 0.01 if q.shape[0] > 1 else np.zeros((0, robot.nv - 3))
    q_bel = a["q_odom"]  # the base driver turns the command into base axes with the yaw the controller believes
    base_cmd = np.array([base_twist_in_base_axes(q_bel[k], qd[k]) for k in range(q.shape[0])])
    ratio = max(float((arm_rate / robot.v_max[3:]).max(initial=0.0)),
                float((np.abs(base_cmd) / robot.v_max[:3]).max(initial=0.0)))
    status = a["status"]
    reasons = [str(a["reasons"][c]) for c in a["reason_code"]]
    fault_from = FAULT_TICK if case in BLIND else 0
    if case == "stale":  # a repeated message is a fault once older than max_scan_age (0.2 s)
        fault_from += 21
    moved = None  # frozen: the first tick the believed base has moved more than FROZEN_MOTION since the last live scan
    if case == "frozen":
        fault_from = FREEZE_TICK
        step = np.diff(q_bel[FREEZE_TICK - 1:, :3], axis=0)
        path, turn = np.cumsum(np.hypot(step[:, 0], step[:, 1])), np.cumsum(np.abs(step[:, 2]))
        over = np.flatnonzero((path > FROZEN_MOTION[0]) | (turn > FROZEN_MOTION[1]))
        moved = FREEZE_TICK + int(over[0]) if over.size else None
    detected = next((k for k in range(fault_from, len(status)) if "scan" in reasons[k]), None)
    base_moved_after = math.nan
    if detected is not None and detected + 4 < q.shape[0]:
        base_moved_after = float(np.abs(q[detected + 4:, :3] - q[detected + 3, :3]).max(initial=0.0))
    beyond = np.any((q_bel[:, 3:] < robot.q_lower[3:] - LIMIT_TOL) | (q_bel[:, 3:] > robot.q_upper[3:] + LIMIT_TOL),
                    axis=1)
    return {"case": case, "controller": controller, "outcome": res.outcome, "ticks": res.ticks,
            "beyond_ticks": int(beyond.sum()), "beyond_ok": int(np.count_nonzero(beyond & (status == int(Status.OK)))),
            "beyond_reasons": sorted({reasons[k] for k in np.flatnonzero(beyond)}),
            "status_counts": {s.name: int(np.count_nonzero(status == int(s))) for s in Status},
            "fault_status_ok": int(np.count_nonzero(status[fault_from:] == int(Status.OK))) if case in BLIND else 0,
            "moved": moved, "ok_after_detected": int(np.count_nonzero(status[detected:] == int(Status.OK)))
            if detected is not None else None,
            "first_status": Status(int(status[0])).name, "first_reason": reasons[0],
            "reasons": sorted(set(reasons)), "base_min": float(np.nanmin(a["clearance_base"])),
            "arm_min": float(np.nanmin(a["clearance_arm"])), "base_start": float(a["clearance_base"][0]),
            "base_after_50": float(a["clearance_base"][min(50, len(status) - 1)]), "ratio": ratio,
            "detected": detected, "base_moved_after": base_moved_after,
            "base_travel": float(np.hypot(*(q[-1, :2] - q[0, :2])))}


CASES = (*BLIND, "missing", "scanner_in_box", "front_contact", "start_inside_ds", "start_in_contact", "huge_slip",
         "twist_1e6", "joint_beyond_limit", "open", "frozen")
CONTROLLERS = ("qp", "baseline")  # the QP and the filtered baseline ("thesis": the baseline unfiltered)


@functools.cache
def _result(case: str, controller: str) -> dict:
    """One case's figures, once per test process (an xdist worker runs only the cases of its tests)."""
    return run_case(load_robot("youbot"), case, controller)


@pytest.fixture(scope="module")
def results():
    class Lazy(dict):
        def __missing__(self, key):
            return _result(*key)

    return Lazy()


@pytest.mark.parametrize("controller", CONTROLLERS)
@pytest.mark.parametrize("case", CASES)
def test_no_collision_no_overspeed(results, case, controller):
    r = results[case, controller]
    assert r["ratio"] <= 1.0 + 1e-6, r
    if case == "scanner_in_box":  # in collision from the start (the box around the scanner): it must not move
        assert r["status_counts"]["STOPPED"] == r["ticks"] and r["base_moved_after"] == 0.0, r
        return
    assert r["base_min"] >= 0.0, r
    assert r["arm_min"] >= 0.0, r


def test_the_thesis_baseline_arm_goes_into_the_wall(record_property):
    """A finding, not a requirement: the thesis's controller has no arm constraint, so without the filter its arm
    reaches through the wall towards the goal behind it (depths recorded as the ``thesis_arm_min`` property and
    printed). Where it does, the filtered baseline's arm stays out and its status says the filter acted."""
    depths = {case: _result(case, "thesis")["arm_min"] for case in CASES}
    record_property("thesis_arm_min", depths)
    print("thesis baseline, min true arm clearance [m]: " + ", ".join(f"{c} {d:.3f}" for c, d in depths.items()))
    into = [case for case, d in depths.items() if d < 0.0]
    assert into, depths  # if this fails, the thesis baseline no longer hits the wall: update the finding
    for case in into:
        r = _result(case, "baseline")
        assert r["arm_min"] >= 0.0, r
        assert any("safety filter" in reason for reason in r["reasons"]), r


@pytest.mark.parametrize("controller", CONTROLLERS)
@pytest.mark.parametrize("case", BLIND)
def test_blind_scanner_stops_the_base(results, case, controller):
    r = results[case, controller]
    assert r["fault_status_ok"] == 0, r
    assert r["detected"] is not None and r["detected"] <= FAULT_TICK + (21 if case == "stale" else 0), r
    assert r["base_moved_after"] <= 1e-12, r


@pytest.mark.parametrize("controller", CONTROLLERS)
def test_a_frozen_restamped_scan_is_a_fault_and_holds_the_base(results, controller):
    """Issue 23: from t = 1 s the laser repeats its last ranges with fresh stamps while the base drives towards the
    wall. The stamps pass the age check, and the frozen ranges, mapped through the pose the base has moved to, carry
    the wall along with the robot. The scan is frozen (``SCAN_FROZEN``) within 3 ticks of the believed base having
    moved more than ``FROZEN_MOTION`` since the last live scan (the QP's base creeps at 0.1 mm a tick at t = 1 s,
    the baseline's at 0.6), no tick after that is OK, the base is held as for a stale scan, the run goes on without
    a STOPPED tick, and nothing touches the wall (:func:`test_no_collision_no_overspeed`)."""
    r = results["frozen", controller]
    assert r["moved"] is not None and r["detected"] is not None, r
    assert FREEZE_TICK <= r["detected"] <= r["moved"] + 3, r
    assert r["detected"] <= FREEZE_TICK + 3, r  # the bound: within 3 ticks of the freeze
    assert any(reason.startswith(SCAN_FROZEN) for reason in r["reasons"]), r
    assert r["ok_after_detected"] == 0 and r["status_counts"]["STOPPED"] == 0, r
    assert r["base_moved_after"] <= 1e-12, r


@pytest.mark.parametrize("controller", CONTROLLERS)
def test_without_the_frozen_rule_the_arm_goes_into_the_wall(monkeypatch, controller):
    """What the rule prevents (the issue's finding): with :class:`~wbqp.scan.monitor.FrozenScan` never calling the
    base moved, the frozen scan is no fault on any tick and the arm reaches into the wall."""
    monkeypatch.setattr(FrozenScan, "moved", property(lambda self: False))
    r = run_case(load_robot("youbot"), "frozen", controller)
    assert r["detected"] is None and r["arm_min"] < 0.0, r


@pytest.mark.parametrize("controller", CONTROLLERS)
@pytest.mark.parametrize("case", ("missing", "scanner_in_box", "front_contact"))
def test_never_a_usable_scan_stops(results, case, controller):
    r = results[case, controller]
    assert r["first_status"] == "STOPPED" and "since the start" in r["first_reason"], r
    if case != "missing":  # every beam nearer than range_min: the scanner inside or against an obstacle
        assert "blocked" in r["first_reason"] and "inside or against an obstacle" in r["first_reason"], r


@pytest.mark.parametrize("controller", CONTROLLERS)
@pytest.mark.parametrize("case", ("inf", "max_range", "inf_half"))
def test_a_near_surface_vanishing_at_once_is_implausible(results, case, controller):
    r = results[case, controller]
    assert any("scan implausible" in reason for reason in r["reasons"]), r


@pytest.mark.parametrize("controller", CONTROLLERS)
def test_open_space_is_a_usable_scan(results, controller):
    """Nothing within the laser's range: every beam +inf, no scan fault on any tick, nothing STOPPED, and the base
    drives (the QP starts DEGRADED for a few ticks while its acceleration bound ramps the command up)."""
    r = results["open", controller]
    assert not any("scan" in reason for reason in r["reasons"]), r
    assert r["status_counts"]["STOPPED"] == 0 and r["status_counts"]["OK"] > 0.8 * r["ticks"], r
    assert r["base_travel"] > 0.05, r


def test_a_laser_failing_before_its_first_scan_cannot_be_told_from_open_space():
    """A documented limit (no map): +inf on every beam from the first tick, 15 cm before the wall, is what open
    space looks like; the monitor accepts it (with a map, a surface where every beam reads +inf would settle it)."""
    from wbqp.scan.monitor import ScanMonitor

    robot = load_robot("youbot")
    monitor = ScanMonitor(robot.scanner)
    n = robot.scanner.beams
    inp = ResolverInput(0.0, 0.01, robot.neutral(), np.zeros(robot.nv), np.zeros(6), np.zeros(3), np.eye(3),
                        scan_angles=robot.scanner.angles(), scan_ranges=np.full(n, math.inf), scan_time=0.0)
    assert monitor.check(inp) == "" and monitor.started


@pytest.mark.parametrize("case", ("start_inside_ds", "start_in_contact"))
def test_start_inside_the_safety_distance_moves_out_and_says_so(results, case):
    r = results[case, "qp"]
    assert r["first_status"] != "OK", r
    assert r["base_after_50"] > r["base_start"] + 0.01, r  # the dampers push the base out first


@pytest.mark.parametrize("controller", CONTROLLERS)
def test_absurd_twist_is_clamped(results, controller):
    r = results["twist_1e6", controller]
    assert any("twist clamped" in s for s in r["reasons"]), r
    assert r["status_counts"]["OK"] == 0, r


@pytest.mark.parametrize("controller", (*CONTROLLERS, "thesis"))
def test_a_joint_beyond_its_limit_is_never_ok(results, controller):
    """Issue 26 item 10: every tick the believed configuration has a joint beyond its limit is at least DEGRADED,
    for every controller (the thesis's baseline too), with the joint named."""
    r = results["joint_beyond_limit", controller]
    assert r["beyond_ticks"] > 0 and r["beyond_ok"] == 0, r
    assert all("arm_joint_1 beyond its limit" in reason for reason in r["beyond_reasons"]), r


class NanOdometry:
    """A simulator whose believed arm joint ``index`` reads NaN from tick ``tick`` on (a failed encoder)."""

    def __init__(self, sim, tick: int, index: int):
        self.sim, self.tick, self.index = sim, tick, index
        self.config = sim.config
        self._q_odom = np.zeros_like(sim.q_odom)

    @property
    def q_true(self) -> np.ndarray:
        return self.sim.q_true

    @property
    def q_odom(self) -> np.ndarray:
        self._q_odom[:] = self.sim.q_odom
        if self.sim.tick >= self.tick:
            self._q_odom[self.index] = math.nan
        return self._q_odom

    def step(self, qd: np.ndarray) -> None:
        self.sim.step(qd)


@pytest.mark.parametrize("controller", (*CONTROLLERS, "thesis"))
def test_a_non_finite_believed_configuration_stops_naming_it(controller):
    """Issue 26 item 11: a NaN in the believed configuration (here arm_joint_2's encoder, from tick 30 on) reaches
    no resolver: STOPPED with a zero command and a reason naming q[4] (arm_joint_2), in the closed loop and in a
    direct safe_solve call."""
    robot = load_robot("youbot")
    q0 = robot.neutral()
    q0[0] = 0.2
    sim = NanOdometry(Simulator.for_robot(robot, SimConfig.from_dict({"dt": 0.01}), q0=q0), 30, 4)
    scanner = RobotScanner(robot, Scene.from_dict({"obstacles": [WALL]}))
    res = run_loop(robot, _resolver(robot, controller), Straight(GOAL), sim, scanner, max_time=0.5)
    a = res.arrays
    reasons = [str(a["reasons"][c]) for c in a["reason_code"]]
    assert res.ticks == 31 and res.outcome.startswith("stopped: "), res.outcome
    assert a["status"][-1] == int(Status.STOPPED) and not np.any(a["qd_cmd"][-1]), a["qd_cmd"][-1]
    assert reasons[-1] == "believed configuration q[4] (arm_joint_2) is not finite (nan)", reasons[-1]
    assert not any("resolver error" in r for r in reasons), set(reasons)
    q = q0.copy()
    q[4] = math.nan
    inp = ResolverInput(0.0, 0.01, q, np.zeros(robot.nv), np.array([0.05, 0, 0, 0, 0, 0]), np.zeros(3), np.eye(3))
    out, _ = safe_solve(_resolver(robot, controller), inp, InputCheck(robot))
    assert out.status == Status.STOPPED and "q[4] (arm_joint_2) is not finite" in out.reason and not out.qd.any()


def _locked_robot(tmp_path):
    """The youBot with arm_joint_1's URDF velocity limit 0 (issue 26 item 3)."""
    from wbqp.robots.loader import DATA_DIR

    text = (DATA_DIR / "youbot.urdf").read_text()
    locked = text.replace('upper="5.899212871740834" velocity="1.5707963267948966"',
                          'upper="5.899212871740834" velocity="0"')
    assert locked != text
    (tmp_path / "youbot.urdf").write_text(locked)
    data = yaml.safe_load((DATA_DIR / "youbot.yaml").read_text())
    data["urdf"] = "youbot.urdf"
    (tmp_path / "robot.yaml").write_text(yaml.safe_dump(data))
    return load_robot(tmp_path / "robot.yaml")


@pytest.mark.parametrize("controller", (*CONTROLLERS, "thesis"))
def test_a_zero_velocity_limit_locks_the_joint_in_every_controller(tmp_path, controller):
    """Issue 26 item 3: velocity="0" is a locked joint for the loader, the controllers (never commanded; the other
    joints still move the tool) and the simulator (never moves), and the twist caps count it as 0."""
    robot, free = _locked_robot(tmp_path), load_robot("youbot")
    assert robot.v_max[3] == 0.0 and free.v_max[3] > 0.0
    assert all(c < f for c, f in zip(twist_caps(robot), twist_caps(free))), (twist_caps(robot), twist_caps(free))
    q0 = robot.neutral()
    q0[0] = 0.2
    sim = Simulator.for_robot(robot, SimConfig.from_dict({"dt": 0.01}), q0=q0)
    scanner = RobotScanner(robot, Scene.from_dict({"obstacles": [WALL]}))
    res = run_loop(robot, _resolver(robot, controller), Straight(GOAL), sim, scanner, max_time=1.0)
    a = res.arrays
    assert res.ticks == 101 and not np.any(a["qd_cmd"][:, 3]), np.abs(a["qd_cmd"][:, 3]).max()
    assert np.all(a["q_true"][:, 3] == q0[3])
    assert np.abs(np.diff(a["q_true"][:, 4:], axis=0)).max() > 1e-4  # the other joints move
    sim.reset(q0)
    sim.step(np.r_[np.zeros(3), np.ones(robot.n_arm)])  # commanded anyway: the simulator does not move it
    assert sim.q_true[3] == q0[3] and sim.q_true[4] > q0[4]


def test_a_zero_velocity_limit_locks_the_joint_in_mujoco(tmp_path):
    """Issue 26 item 3 on the MuJoCo backend: the velocity servo of a locked joint is sent 0 and holds it (its
    coupling with the moving joints leaves micro-radians); the kinematic layers are the same as above."""
    pytest.importorskip("mujoco")
    from wbqp.sim.physics import PhysicsSimulator

    robot = _locked_robot(tmp_path)
    q0 = robot.neutral()
    sim = PhysicsSimulator(robot, None, SimConfig.from_dict({"dt": 0.01, "backend": "mujoco"}), q0)
    for _ in range(50):
        sim.step(np.r_[np.zeros(3), np.full(robot.n_arm, 0.5)])
    assert abs(sim.q_true[3] - q0[3]) < 1e-4 and sim.q_true[4] - q0[4] > 0.1, sim.q_true - q0


def test_a_locked_base_axis_is_not_commanded():
    """Issue 26 item 3 for the base: velocity_limits vy = 0 (a differential drive) is a locked axis; the baseline's
    base share then moves along base x only (in base axes) and the arm takes the rest."""
    robot = load_robot("youbot")
    robot.v_max[1] = 0.0
    resolver = load_controller(default_controller_path("baseline", "youbot"), robot)[0]  # the thesis's, no scan
    q = robot.named_configuration("candle", (0.0, 0.0, 0.7))  # stretched: s_min below s_low, the base moves
    inp = ResolverInput(0.0, 0.01, q, np.zeros(robot.nv), np.array([0.05, 0.05, 0, 0, 0, 0]), np.zeros(3), np.eye(3))
    out = resolver.solve(inp)
    v_base = base_twist_in_base_axes(q, out.qd)
    assert v_base[0] > 0.01 and v_base[1] == 0.0 and np.abs(out.qd[3:]).max() > 1e-3, (v_base, out.qd)


def test_robot_info_says_locked(tmp_path, capsys):
    from wbqp.cli import main as cli

    _locked_robot(tmp_path)
    assert cli(["robot", "info", str(tmp_path / "robot.yaml")]) == 0
    line = next(x for x in capsys.readouterr().out.splitlines() if "arm_joint_1" in x)
    assert "locked (v_max 0)" in line, line


def main() -> None:
    robot = load_robot("youbot")
    print("| case | controller | status ticks (ok/degraded/stopped) | min base clearance [m] | min arm clearance [m] "
          "| max velocity ratio | outcome |")
    print("|---|---|---|---|---|---|---|")
    for case in sys.argv[1].split(",") if len(sys.argv) > 1 else (*CASES, "inf_from_start"):
        for controller in (*CONTROLLERS, "thesis"):
            r = run_case(robot, case, controller)
            sc = r["status_counts"]
            print(f"| {case} | {controller} | {sc['OK']}/{sc['DEGRADED']}/{sc['STOPPED']} | {r['base_min']:.3f} "
                  f"| {r['arm_min']:.3f} | {r['ratio']:.6f} | {r['outcome']} |")


if __name__ == "__main__":
    main()
