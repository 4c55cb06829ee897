"""The controller node's ROS-free core: the same run as ``wbqp run`` in lockstep, and every safety case (stale,
missing or unknown joint, NaN, goal frame, resolver failure) -> zero command and a status that says why.
These need no rclpy."""

from __future__ import annotations

import math

import numpy as np
import pytest
from ros_helpers import EXP, drive, experiment_core, feed, quat

from wbqp.cli import build_parser, main
from wbqp.control.interface import Resolver, ResolverOutput, Status
from wbqp.control.runfile import load_run
from wbqp.experiment.plan import plan
from wbqp.experiment.run import run_experiment
from wbqp.experiment.spec import load_experiment
from wbqp.ros.cli import build_core
from wbqp.sim.setup import seeded_simulation


@pytest.fixture(scope="module")
def youbot():
    return experiment_core("youbot_whole_body.yaml", "baseline")


def fresh(core, exp, now: float = 0.0, stamp: int = 0) -> None:
    """Valid inputs at the start configuration of ``exp`` received at ``now``."""
    sim, scanner = seeded_simulation(exp.robot, exp.simulation, exp.q_start, exp.scene, 0)
    feed(core, exp.robot, sim, scanner, scanner.scanner.new_scan() if scanner else None, stamp, now)


def test_core_in_lockstep_is_the_run_of_wbqp_run(tmp_path):
    """The core of ``wbqp ros controller --experiment E --goal 1`` driven by the simulator in lockstep (the
    messages of wbqp ros sim, float32 scan) gives the run of ``wbqp run`` for the same goal and seed: the same tick
    count and final true tool position within 0.1 mm."""
    params = tmp_path / "params.yaml"
    params.write_text("sync: stamp\n")
    args = build_parser().parse_args(["ros", "controller", "--experiment", str(EXP / "youbot_whole_body.yaml"),
                                      "--controller", "baseline", "--goal", "1", "--params", str(params),
                                      "--record", str(tmp_path / "ros.npz")])
    core, _ = build_core(args)
    exp = load_experiment(EXP / "youbot_whole_body.yaml")
    pl = plan(exp, 0, 0)
    result, arrays, _ = run_experiment(exp, "baseline", goal=0, seed=0)
    sim, scanner = seeded_simulation(exp.robot, exp.simulation, exp.q_start, exp.scene, 0)
    ticks = drive(core, exp.robot, sim, scanner, 5000)
    assert core.outcomes == [result.outcome] == ["reached"]
    assert ticks == result.ticks
    run = load_run(tmp_path / "ros.npz")
    assert run["t"].shape[0] == result.ticks
    assert np.linalg.norm(run["ee_true"][-1, :3] - arrays["ee_true"][-1, :3]) < 1e-4
    np.testing.assert_allclose(run["path_planned"], pl.path, atol=1e-9)
    assert run["meta"]["ground_truth"] and bool(run["completed"])


def test_stale_input_stops_with_zero_and_says_which(youbot):
    exp, pl, core = youbot
    fresh(core, exp, now=10.0, stamp=1)
    core.on_goal("odom", pl.goal, 10.0)
    res = core.tick(10.0, 1)
    assert res.run_tick and np.abs(res.qd).max() > 0
    assert core.watchdog(10.0 + 0.02) is None  # 2 periods: fresh
    res = core.watchdog(10.0 + 0.031)  # just over the default timeout of 3 control periods
    assert res is not None and res.state == "stale" and not res.run_tick
    assert np.all(res.qd == 0.0) and np.all(res.v_base == 0.0) and np.all(res.arm == 0.0)
    assert "joint_states" in res.reason and "timeout 0.030 s" in res.reason
    res = core.tick(10.05, 2)
    assert res.state == "stale" and np.all(res.qd == 0.0)


def test_a_message_stamped_long_ago_is_stale_on_arrival(youbot):
    """A joint state that waited in a queue: fresh on the steady clock, but its stamp is older than the timeout."""
    exp, pl, core = youbot
    fresh(core, exp, now=15.0, stamp=2)
    core.on_goal("odom", pl.goal, 15.0)
    assert core.tick(15.0, 2).state == "ok"
    core.inputs.on_joint_state(list(exp.robot.arm_joints), exp.q_start[3:].tolist(), 3, 15.0, lag=0.05)
    res = core.tick(15.0, 3)
    assert res.state == "stale" and "joint_states is 0.050 s old" in res.reason and np.all(res.qd == 0.0)


def test_nothing_received_is_stale():
    _, _, core = experiment_core("youbot_whole_body.yaml", "baseline")
    res = core.watchdog(0.0)
    assert res.state == "stale" and res.reason == "no joint_states received"


@pytest.mark.parametrize("names,why", [
    (["arm_joint_1", "arm_joint_2", "arm_joint_4", "arm_joint_5"], "no arm_joint_3"),
    (["arm_joint_1", "arm_joint_2", "arm_joint_3x", "arm_joint_4", "arm_joint_5"], "(it has arm_joint_3x)"),
    (["arm_joint_1", "arm_joint_1", "arm_joint_2", "arm_joint_3", "arm_joint_4", "arm_joint_5"], "twice"),
])
def test_missing_or_unknown_joint_stops(youbot, names, why):
    exp, pl, core = youbot
    fresh(core, exp, now=20.0, stamp=3)
    core.on_goal("odom", pl.goal, 20.0)
    core.inputs.on_joint_state(names, [0.1] * len(names), 3, 20.0)
    res = core.tick(20.0, 3)
    assert res.state == "invalid" and why in res.reason and np.all(res.qd == 0.0)


def test_joints_in_any_order_with_extras_give_the_same_command(youbot):
    exp, pl, core = youbot
    fresh(core, exp, now=30.0, stamp=5)
    core.on_goal("odom", pl.goal, 30.0)
    first = core.tick(30.0, 5).qd.copy()
    core.pending = ("goal", pl.goal)  # restart from the same state
    q = exp.q_start
    names = ["gripper_finger_joint_l", *reversed(exp.robot.arm_joints), "wheel_joint_fl"]
    core.inputs.on_joint_state(names, [float("nan"), *q[3:][::-1], 1.0], 5, 30.0)  # NaN in an unused joint is ignored
    again = core.tick(30.0, 5)
    assert again.state == "ok"
    np.testing.assert_allclose(again.qd, first, rtol=0, atol=1e-12)


@pytest.mark.parametrize("bad", ["joint", "odom", "scan_nan", "odom_frame", "scan_frame"])
def test_nan_or_wrong_frame_in_a_message_stops(youbot, bad):
    exp, pl, core = youbot
    fresh(core, exp, now=40.0, stamp=7)
    core.on_goal("odom", pl.goal, 40.0)
    assert core.tick(40.0, 7).state == "ok"
    q = exp.q_start
    beams = exp.robot.scanner.beams
    if bad == "joint":
        core.inputs.on_joint_state(list(exp.robot.arm_joints), [q[3], math.nan, *q[5:]], 8, 40.0)
        why = "non-finite position of arm_joint_2"
    elif bad == "odom":
        core.inputs.on_odom("odom", math.nan, 0.0, quat(0.0), 8, 40.0)
        why = "odom: non-finite pose"
    elif bad == "odom_frame":
        core.inputs.on_odom("map", 0.0, 0.0, quat(0.0), 8, 40.0)
        why = "odom: frame 'map', expected 'odom'"
    elif bad == "scan_frame":
        core.inputs.on_scan("base_link", -1.5, 0.02, 0.05, 5.6, [1.0] * beams, 8, 40.0)
        why = "scan: frame 'base_link'"
    else:  # a NaN beam is an invalid reading (REP 117), a NaN angle an invalid message
        core.inputs.on_scan(exp.robot.scanner.frame, math.nan, 0.02, 0.05, 5.6, [1.0] * beams, 8, 40.0)
        why = "scan: NaN angle"
    res = core.tick(40.0, 8)
    assert res.state == "invalid" and why in res.reason and np.all(res.qd == 0.0) and not res.run_tick
    fresh(core, exp, now=40.0, stamp=9)  # valid again: the reference goes on
    assert core.tick(40.0, 9).state == "ok"


def test_scan_ranges_are_read_as_rep_117(youbot):
    """+inf (no return within range_max), -inf (nearer than range_min) and NaN (an invalid beam) are kept for the
    scan monitor; a finite range outside [range_min, range_max] (a legacy driver's code) becomes NaN."""
    exp, _, core = youbot
    beams = exp.robot.scanner.beams
    ranges = [1.0] * beams
    ranges[:5] = [math.inf, -math.inf, math.nan, 0.01, 9.0]
    core.inputs.on_scan(exp.robot.scanner.frame, -1.57, 3.14 / (beams - 1), 0.05, 5.6, ranges, 8, 40.0)
    got = core.inputs.scan.ranges[:6]
    assert got[0] == math.inf and got[1] == -math.inf and np.all(np.isnan(got[2:5])) and got[5] == 1.0


@pytest.mark.parametrize("frame,goal,why", [
    ("map", None, "goal in frame 'map', expected 'odom'"),
    ("odom", [0.2, math.nan, 0.1], "goal has non-finite"),
])
def test_bad_goal_stops_the_robot(youbot, frame, goal, why):
    exp, pl, core = youbot
    fresh(core, exp, now=50.0, stamp=11)
    core.on_goal("odom", pl.goal, 50.0)
    assert core.tick(50.0, 11).state == "ok"
    core.on_goal(frame, pl.goal if goal is None else goal, 50.0)
    assert core.run is None  # the running reference is dropped at once
    res = core.tick(50.0, 12)
    assert res.state == "idle" and why in res.reason and np.all(res.qd == 0.0) and not res.run_tick
    assert core.outcomes[-1].startswith("stopped: " + why)


def test_path_in_another_frame_or_with_nan_and_goal_without_library_are_refused(youbot):
    _, pl, core = youbot
    core.on_path("base_link", pl.path, None, 0.0)
    assert core.pending is None and "path in frame 'base_link'" in core.note
    bad = pl.path.copy()
    bad[3, 1] = math.nan
    core.on_path("odom", bad, None, 0.0)
    assert core.pending is None and "path has non-finite" in core.note
    lib, core.library = core.library, None
    try:
        core.on_goal("odom", pl.goal, 0.0)
        assert core.pending is None and "no --library" in core.note
    finally:
        core.library = lib


class _Raises(Resolver):
    name = "raises"

    def reset(self, q0):
        pass

    def solve(self, inp):
        raise RuntimeError("boom")


class _NaN(_Raises):
    def solve(self, inp):
        return ResolverOutput(np.full_like(inp.q, np.nan), Status.OK)


@pytest.mark.parametrize("resolver,why", [(_Raises(), "resolver error: RuntimeError: boom"),
                                          (_NaN(), "non-finite command")])
def test_a_failing_resolver_is_a_zero_command_never_an_exception(resolver, why):
    exp, pl, core = experiment_core("youbot_whole_body.yaml", "baseline")
    core.resolver = resolver
    fresh(core, exp)
    core.on_goal("odom", pl.goal, 0.0)
    res = core.tick(0.0, 0)
    assert res.state == "stopped" and why in res.reason and np.all(res.qd == 0.0) and not res.run_tick


def test_an_unexpected_error_in_a_tick_is_a_status(youbot):
    exp, pl, core = youbot
    fresh(core, exp, now=60.0, stamp=13)
    core.on_goal("odom", pl.goal, 60.0)
    core.flush()  # an earlier test's tick on this module's core is recorded now, not inside this one
    core.q = None  # anything inside the tick failing
    try:
        res = core.tick(60.0, 13)
    finally:
        core.q = np.zeros(exp.robot.nq)
    assert res.state == "error" and "internal error: TypeError" in res.reason and np.all(res.qd == 0.0)


def test_timeout_ends_the_run(tmp_path):
    exp, pl, core = experiment_core("youbot_whole_body.yaml", "baseline", run={"max_time": 0.05})
    sim, scanner = seeded_simulation(exp.robot, exp.simulation, exp.q_start, exp.scene, 0)
    core.on_goal("odom", pl.goal, 0.0)
    assert drive(core, exp.robot, sim, scanner, 100) == 7  # ticks 0..5 run, tick 6 is idle
    assert core.outcomes == ["timeout"]


@pytest.mark.parametrize("args,message", [
    (["controller", "--robot", "youbot", "--rate", "0"], "argument --rate: expected a number > 0, got 0"),
    (["controller", "--robot", "youbot", "--rate", "1e9"], "argument --rate: expected a frequency [Hz] from 0 to 10000"),
    (["controller", "--robot", "nobot"], "nobot"),
    (["controller", "--robot", "youbot", "--controller", "nope"], "controller 'nope'"),
    (["controller", "--robot", "youbot", "--library", "/nonexistent.yaml"], "/nonexistent.yaml"),
    (["sim"], "give --robot or --experiment"),
    (["controller"], "give --robot or --experiment"),
    (["controller", "--robot", "youbot", "--goal", "1"], "--goal: needs --experiment"),
    (["controller", "--experiment", str(EXP / "youbot_whole_body.yaml"), "--library", "x"], "give one of them"),
    (["controller", "--experiment", str(EXP / "youbot_whole_body.yaml"), "--goal", "9"], "numbered from 1 to 5"),
    (["controller", "--experiment", str(EXP / "hsr_pick_place.yaml")], "a sequence of two primitives"),
])
def test_cli_bad_input_is_one_line_exit_2(capsys, args, message):
    try:
        rc = main(["ros", *args])
    except SystemExit as exc:  # an argparse usage error (a flag's value)
        rc = exc.code
    assert rc == 2
    err = capsys.readouterr().err
    assert message in err and err.count("\n") == 1 and "Traceback" not in err


def test_cli_bad_params_name_the_file_and_key(tmp_path, capsys):
    bad = tmp_path / "p.yaml"
    bad.write_text("sync: sometimes\n")
    assert main(["ros", "controller", "--robot", "youbot", "--params", str(bad)]) == 2
    err = capsys.readouterr().err
    assert str(bad) in err and "'sync'" in err and "latest" in err
    bad.write_text("topics: {cmd_vell: x}\n")
    assert main(["ros", "controller", "--robot", "youbot", "--params", str(bad)]) == 2
    assert "cmd_vell" in capsys.readouterr().err
    bad.write_text("executor: {type: path_follower, k_ff: -1}\n")
    assert main(["ros", "controller", "--robot", "youbot", "--params", str(bad)]) == 2
    assert "executor.k_ff" in capsys.readouterr().err
    bad.write_text("simulation: {dt: 0.01}\n")
    assert main(["ros", "sim", "--experiment", str(EXP / "youbot_whole_body.yaml"), "--params", str(bad)]) == 2
    assert "give them in one place" in capsys.readouterr().err


class _FrozenLaser:
    """The run's scanner until :attr:`ranges` is set, then those ranges again (a driver republishing old data)."""

    def __init__(self, inner):
        self.inner, self.scanner, self.ranges = inner, inner.scanner, None

    def scan(self, q, out):
        if self.ranges is None:
            return self.inner.scan(q, out=out)
        out.ranges[:] = self.ranges
        return out


def test_a_frozen_restamped_scan_is_a_fault_on_ros_too():
    """A laser driver that republishes its last ranges with fresh stamps (issue 23): the core hands the scan's stamp
    to the resolver (``scan_time``), whose scan monitor calls the repeat a frozen scan once the base has moved, and
    the base is held; no exception, never OK again while it lasts."""
    from wbqp.control.interface import base_twist_in_world_axes
    from wbqp.scan.monitor import SCAN_FROZEN

    exp, pl, core = experiment_core("youbot_whole_body.yaml", "qp")
    robot = exp.robot
    sim, scanner = seeded_simulation(robot, exp.simulation, exp.q_start, exp.scene, 0)
    laser = _FrozenLaser(scanner)
    scan = scanner.scanner.new_scan()
    qd = np.zeros(robot.nq)
    freeze, states, base = 150, [], []
    for k in range(400):
        stamp = k * 10_000_000
        if k == freeze:
            laser.ranges = scan.ranges.copy()
        feed(core, robot, sim, laser, scan, stamp, 0.0)
        if k == 0:
            core.on_goal("odom", pl.goal, 0.0)
        res = core.tick(0.0, stamp)
        core.flush()
        states.append((res.state, res.reason))
        base.append(float(np.abs(res.v_base).max()))
        qd[:3] = base_twist_in_world_axes(sim.q_odom, res.v_base)
        qd[3:] = res.arm
        sim.step(qd)
    assert max(base[freeze - 20:freeze]) > 1e-4  # the base was moving
    assert all(not r.startswith(SCAN_FROZEN) for _, r in states[:freeze])
    first = next(k for k in range(freeze, len(states)) if states[k][1].startswith(SCAN_FROZEN))
    assert first - freeze <= 10, first - freeze
    assert all(s != "ok" for s, _ in states[first:]), states[first:first + 5]
    assert max(base[first:]) <= 1e-9
