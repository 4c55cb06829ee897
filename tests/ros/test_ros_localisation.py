"""The controller core's localisation (issue 23, docs/ros.md), without ROS: the own matcher on a map message in the
mapped room with slip (experiments/youbot_mapped_room.yaml) against the simulated truth and the in-process loop, no
map yet, bad map messages, an external estimate (nav2 AMCL's amcl_pose) carried on odometry instead of the
matcher, nav2's initialpose, and the command line's checks."""

from __future__ import annotations

import math

import numpy as np
import pytest
from ros_helpers import EXP, drive, experiment_params, feed, quat

from wbqp.cli import build_parser, main
from wbqp.config import Node
from wbqp.control.registry import controller_path, load_controller
from wbqp.control.runfile import load_run
from wbqp.experiment.plan import plan
from wbqp.experiment.run import run_experiment
from wbqp.experiment.spec import load_experiment
from wbqp.ros.cli import build_core
from wbqp.ros.core import ControllerCore
from wbqp.ros.localisation import NodeLocalisation, OdometryHistory, covariance3, covariance36
from wbqp.ros.params import ControllerParams
from wbqp.scan.polar import between, compose
from wbqp.sim.setup import seeded_simulation
from wbqp.world.mapfile import read_map, write_map

MAPPED = EXP / "youbot_mapped_room.yaml"
#: the simulated seconds the accuracy runs drive (the base moves and slips from about 1 s on)
SECONDS = 5.0


@pytest.fixture(scope="module")
def room():
    """The mapped-room experiment (short run), its scanner and its map (the scene at the scanner's height)."""
    exp = load_experiment(MAPPED).with_run(max_time=SECONDS)
    _, scanner = seeded_simulation(exp.robot, exp.simulation, exp.q_start, exp.scene, 0)
    return exp, scanner, exp.localisation.grid(exp.scene, scanner.scanner.height)


def core_for(exp, scanner, mode: str = "matcher", record=None, **loc):
    """The controller core of ``exp`` (QP, its scene) localising with ``mode``."""
    params = ControllerParams.from_node(Node(experiment_params(exp, controller="qp"), None, ""))
    resolver, cnode = load_controller(controller_path("qp", exp.robot.name, exp.controllers, exp.path.parent),
                                      exp.robot)
    resolver.set_scene(exp.scene, exp.localised_in_scene)  # as wbqp run: the robot localises in its scene
    spec = exp.robot.scanner
    localisation = NodeLocalisation(mode, exp.localisation, offset=scanner.offset, range_min=spec.range_min,
                                    range_max=spec.range_max, **loc)
    core = ControllerCore(exp.robot, resolver, params, 100.0, library=plan(exp, 0, 0).dmp, scene=exp.scene,
                          record=record, config=cnode.data, localisation=localisation)
    return core, localisation


def send_map(loc, grid, frame: str = "map", width: int | None = None, resolution: float | None = None,
             data=None) -> None:
    """``grid`` as a nav_msgs/OccupancyGrid's fields (row-major data from the origin), optionally malformed."""
    rows, cols = grid.shape
    loc.on_map(frame, cols if width is None else width, rows, grid.resolution if resolution is None else resolution,
               grid.origin[:2], quat(grid.origin[2]), grid.data.reshape(-1) if data is None else data)


def test_the_core_localises_in_a_map_message_as_the_loop_does(room, tmp_path):
    """The map arrives as a message; the core in lockstep with the simulator (float32 scans, as LaserScan) believes
    its base within 2 mm median and 5 mm max of the truth under slip, every tick OK, and within 1 mm of the
    in-process loop's believed pose for the same goal and seed."""
    exp, scanner, grid = room
    core, loc = core_for(exp, scanner, record=tmp_path / "ros.npz")
    send_map(loc, grid)
    assert loc.error == "" and loc.grid == grid
    core.on_goal("map", plan(exp, 0, 0).goal, 0.0)
    sim, sc = seeded_simulation(exp.robot, exp.simulation, exp.q_start, exp.scene, 0)
    drive(core, exp.robot, sim, sc, 100_000)
    assert core.outcomes == ["timeout"]
    run = load_run(tmp_path / "ros.npz")
    err = np.hypot(*(run["q_believed"][:, :2] - run["q_true"][:, :2]).T)
    yaw = np.abs(run["q_believed"][:, 2] - run["q_true"][:, 2])
    drift = np.hypot(*(run["q_odom"][:, :2] - run["q_true"][:, :2]).T)
    print(f"\ncore localisation over {run['t'].shape[0]} ticks: error median {1e3 * np.median(err):.3f} mm, max "
          f"{1e3 * err.max():.3f} mm, yaw median {math.degrees(np.median(yaw)):.4f} deg; odometry drift max "
          f"{1e3 * drift.max():.3f} mm")
    assert np.median(err) <= 0.002 and err.max() <= 0.005 and math.degrees(np.median(yaw)) <= 0.1
    assert np.all(run["loc_status"] == 0)
    assert not np.array_equal(run["q_believed"], run["q_odom"])  # the matcher's pose, not odometry's
    assert run["meta"]["localisation"]["mode"] == "matcher"
    loop = run_experiment(exp, "qp", goal=0, seed=0).arrays
    n = min(loop["t"].shape[0], run["t"].shape[0])
    assert n >= 0.9 * SECONDS * 100
    gap = np.abs(loop["q_believed"][:n, :3] - run["q_believed"][:n, :3]).max(axis=0)
    print(f"believed pose core vs loop: max |dx, dy| {1e3 * gap[0]:.3f}, {1e3 * gap[1]:.3f} mm, yaw "
          f"{math.degrees(gap[2]):.4f} deg")
    assert gap[0] <= 0.001 and gap[1] <= 0.001 and gap[2] <= math.radians(0.05)


def test_without_a_map_the_robot_is_held_and_the_status_says_so(room):
    exp, scanner, grid = room
    core, loc = core_for(exp, scanner)
    sim, sc = seeded_simulation(exp.robot, exp.simulation, exp.q_start, exp.scene, 0)
    scan = sc.scanner.new_scan()
    core.on_goal("map", plan(exp, 0, 0).goal, 0.0)
    feed(core, exp.robot, sim, sc, scan, 0, 0.0)
    res = core.tick(0.0, 0)
    assert res.state == "degraded" and "no map yet" in res.reason and "'map' topic" in res.reason
    assert np.all(res.qd == 0.0) and not res.run_tick and core.localised is None and core.pending is not None
    assert loc.text().startswith("waiting: no map yet")
    send_map(loc, grid)
    feed(core, exp.robot, sim, sc, scan, 10_000_000, 0.0)
    res = core.tick(0.0, 10_000_000)
    assert res.run_tick and "localisation" not in res.reason and core.localised is not None and loc.text() == "ok"
    np.testing.assert_allclose(core.localised[1].pose, sim.q_odom[:3], atol=0.003)  # started at odometry's pose


@pytest.mark.parametrize("bad,why", [
    ({"width": 7}, "cells of data for 7 x"),
    ({"resolution": 0.0}, "resolution 0.0 m/cell, expected a number > 0"),
    ({"resolution": math.nan}, "resolution nan"),
    ({"data": "values"}, "map:"),
    ({"frame": "odom"}, "map: frame 'odom', expected 'map'"),
    ({"width": 0}, "0 x"),
])
def test_a_bad_map_message_is_a_clear_status_never_an_exception(room, bad, why):
    exp, scanner, grid = room
    core, loc = core_for(exp, scanner)
    sim, sc = seeded_simulation(exp.robot, exp.simulation, exp.q_start, exp.scene, 0)
    scan = sc.scanner.new_scan()
    if bad.get("data") == "values":  # a cell value outside -1..100
        data = grid.data.reshape(-1).astype(np.int16)
        data[5] = 101
        bad = {"data": data}
    send_map(loc, grid, **bad)
    feed(core, exp.robot, sim, sc, scan, 0, 0.0)
    res = core.tick(0.0, 0)
    assert res.state == "invalid" and why in res.reason and np.all(res.qd == 0.0), res.reason
    assert res.reason.count("\n") == 0 and loc.text().startswith("invalid: map")
    send_map(loc, grid)  # a valid map: localising
    feed(core, exp.robot, sim, sc, scan, 10_000_000, 0.0)
    assert core.tick(0.0, 10_000_000).state == "idle" and core.localised is not None


def test_an_external_pose_is_used_instead_of_the_matcher(room):
    """AMCL-like estimates every 20 ticks, stamped 3 ticks before they arrive and 5 cm, -3 cm, 1 deg off the truth
    (no matcher would put the base there): between them the believed pose is the last estimate composed with the
    odometry motion since its stamp; no estimate for longer than max_age is degraded."""
    exp, scanner, _ = room
    core, loc = core_for(exp, scanner, mode="external", pose_topic="amcl_pose", max_age=0.3)
    assert loc.localiser.__class__.__name__ == "ExternalPose" and loc.grid is None
    pl = plan(exp, 0, 0)
    sim, sc = seeded_simulation(exp.robot, exp.simulation, exp.q_start, exp.scene, 0)
    scan = sc.scanner.new_scan()
    offset = (0.05, -0.03, math.radians(1.0))
    P = np.diag([1e-4, 2e-4, 3e-4])
    truth, odom = {}, {}
    qd = np.zeros(exp.robot.nq)
    from wbqp.control.interface import base_twist_in_world_axes

    checked, states = 0, []
    core.on_goal("map", pl.goal, 0.0)
    for k in range(300):
        stamp = k * 10_000_000
        truth[k], odom[k] = sim.q_true[:3].copy(), sim.q_odom[:3].copy()
        last = None
        if k % 20 == 3 and k < 200:
            last = k - 3
            loc.on_pose("map", *compose(truth[last], offset)[:2], quat(compose(truth[last], offset)[2]),
                        covariance36(P), last * 10_000_000)
        feed(core, exp.robot, sim, sc, scan, stamp, 0.0)
        res = core.tick(0.0, stamp)
        core.flush()
        states.append((res.state, res.reason))
        if k < 3:
            assert res.state == "degraded" and "no estimate on 'amcl_pose' yet" in res.reason
            continue
        est = core.localised[1]
        ref = max(j for j in range(3, k + 1) if j % 20 == 3 and j < 200) - 3
        want = compose(compose(truth[ref], offset), between(odom[ref], odom[k]))
        np.testing.assert_allclose(est.pose, want, atol=1e-9)
        np.testing.assert_allclose(core.q[:3], want, atol=1e-9)
        if last is not None:
            checked += 1
            assert np.all(np.diagonal(est.covariance) >= np.diagonal(P) - 1e-15)
        qd[:3] = base_twist_in_world_axes(sim.q_odom, res.v_base)
        qd[3:] = res.arm
        sim.step(qd)
    assert checked == 10
    assert all(s in ("ok", "degraded") for s, _ in states[3:])
    # the last estimate is stamped at tick 180: fresh up to 0.3 s later, then degraded (said after the resolver's
    # own reason when the resolver too is degraded)
    assert not any("amcl_pose is" in r for _, r in states[3:210])
    assert all(s == "degraded" and "localisation: amcl_pose is" in r and "old (max_age 0.3 s)" in r
               for s, r in states[211:])


def test_a_bad_external_estimate_holds_the_robot_until_a_valid_one(room):
    exp, scanner, _ = room
    core, loc = core_for(exp, scanner, mode="external", pose_topic="amcl_pose")
    sim, sc = seeded_simulation(exp.robot, exp.simulation, exp.q_start, exp.scene, 0)
    scan = sc.scanner.new_scan()
    cov = covariance36(np.eye(3) * 1e-4)
    for k, (frame, x, c, why) in enumerate([("odom", 0.0, cov, "amcl_pose: frame 'odom', expected 'map'"),
                                            ("map", math.nan, cov, "amcl_pose: non-finite"),
                                            ("map", 0.0, cov[:9], "a covariance of 9 numbers")]):
        loc.on_pose(frame, x, 0.0, quat(0.0), c, 0)
        feed(core, exp.robot, sim, sc, scan, k, 0.0)
        res = core.tick(0.0, k)
        assert res.state == "invalid" and why in res.reason and np.all(res.qd == 0.0)
    loc.on_pose("map", *sim.q_true[:2], quat(sim.q_true[2]), cov, 3)
    feed(core, exp.robot, sim, sc, scan, 3, 0.0)
    assert core.tick(0.0, 3).state == "idle" and core.localised is not None


def test_initialpose_restarts_the_matcher_where_it_says(room):
    """Odometry 4 cm and 1 deg off the truth: an initialpose at the truth (nav2's convention) starts the matcher
    there instead of at odometry's pose, and it stays within 3 mm; one in another frame is ignored and said."""
    exp, scanner, grid = room
    core, loc = core_for(exp, scanner)
    send_map(loc, grid)
    sim, sc = seeded_simulation(exp.robot, exp.simulation, exp.q_start, exp.scene, 0)
    scan = sc.scanner.new_scan()
    odom = compose(sim.q_odom[:3], (0.04, 0.0, math.radians(1.0)))
    loc.on_initial_pose("odom", 0.0, 0.0, quat(0.0), covariance36(np.eye(3) * 1e-4))
    assert "initialpose: frame 'odom', expected 'map': ignored" in loc.note
    loc.on_initial_pose("map", *sim.q_true[:2], quat(sim.q_true[2]), covariance36(np.diag([1e-4, 1e-4, 1e-4])))
    assert loc.note == ""
    for k in range(20):
        feed(core, exp.robot, sim, sc, scan, k * 10_000_000, 0.0)
        core.inputs.on_odom("odom", odom[0], odom[1], quat(odom[2]), k * 10_000_000, 0.0)
        core.tick(0.0, k * 10_000_000)
        est = core.localised[1]
        assert math.dist(est.pose[:2], sim.q_true[:2]) <= 0.003, (k, est.pose, sim.q_true[:3])
    assert math.dist(core.q[:2], sim.q_true[:2]) <= 0.003 and math.dist(odom[:2], sim.q_true[:2]) > 0.03


def test_odometry_history_interpolates_and_clamps():
    h = OdometryHistory(4)
    for t, pose in [(0.0, (0.0, 0.0, 3.1)), (1.0, (1.0, 2.0, -3.1)), (2.0, (2.0, 2.0, -3.0)), (3.0, (3.0, 0.0, 0.0)),
                    (4.0, (4.0, 0.0, 0.0))]:
        h.add(t, np.array(pose))
    assert h.at(0.5) == (1.0, pytest.approx(np.array([1.0, 2.0, -3.1])))  # t = 0 left the ring: clamped to t = 1
    used, p = h.at(1.5)
    assert used == 1.5 and p[:2] == pytest.approx([1.5, 2.0]) and p[2] == pytest.approx(-3.05)
    assert h.at(9.0)[0] == 4.0
    h2 = OdometryHistory(3)
    h2.add(0.0, np.array([0.0, 0.0, 3.1]))
    h2.add(1.0, np.array([0.0, 0.0, -3.1]))
    assert abs(h2.at(0.5)[1][2]) == pytest.approx(math.pi, abs=1e-9)  # across +-pi the short way


def test_covariance_layout_is_x_y_yaw_at_0_1_5():
    P = np.array([[1.0, 2.0, 3.0], [2.0, 4.0, 5.0], [3.0, 5.0, 6.0]])
    c = np.array(covariance36(P)).reshape(6, 6)
    assert c[0, 0] == 1.0 and c[0, 1] == 2.0 and c[0, 5] == 3.0 and c[5, 5] == 6.0 and c[1, 5] == 5.0
    assert c[2, 2] == 0.0 and c[3, 3] == 0.0
    np.testing.assert_array_equal(covariance3(c.reshape(-1)), P)


def test_the_command_line_builds_each_localisation(room, tmp_path):
    grid = room[2]
    write_map(grid, tmp_path / "room.yaml")
    parse = build_parser().parse_args
    core, _ = build_core(parse(["ros", "controller", "--experiment", str(MAPPED), "--controller", "qp"]))
    assert core.loc.mode == "matcher" and core.loc.grid == grid and not core.loc.subscribe_map
    assert core.ref_frame == "map" and core.loc.source == "scene"
    core, _ = build_core(parse(["ros", "controller", "--experiment", str(MAPPED), "--localise"]))
    assert core.loc.grid is None and core.loc.subscribe_map
    core, _ = build_core(parse(["ros", "controller", "--experiment", str(MAPPED), "--pose-topic", "amcl_pose"]))
    assert core.loc.mode == "external" and core.loc.pose_topic == "amcl_pose"
    core, _ = build_core(parse(["ros", "controller", "--robot", "youbot", "--map", str(tmp_path / "room.yaml")]))
    assert core.loc.mode == "matcher" and core.loc.grid == read_map(tmp_path / "room.yaml")
    core, _ = build_core(parse(["ros", "controller", "--robot", "youbot"]))
    assert core.loc is None and core.ref_frame == "odom"
    params = tmp_path / "p.yaml"
    params.write_text("external_pose: {topic: amcl, max_age: 2.5}\nframes: {map: world}\n")
    core, _ = build_core(parse(["ros", "controller", "--experiment", str(MAPPED), "--params", str(params)]))
    assert core.loc.mode == "external" and core.loc.localiser.max_age == 2.5 and core.ref_frame == "world"


@pytest.mark.parametrize("args,params,message", [
    (["--robot", "youbot", "--map", "/nonexistent/map.yaml"], None, "/nonexistent/map.yaml"),
    (["--robot", "youbot", "--map", "M", "--pose-topic", "amcl_pose"], None, "the pose comes from one of them"),
    (["--robot", "youbot", "--map", "M", "--localise"], None, "give one"),
    (["--robot", "youbot", "--pose-topic", ""], None, "--pose-topic: expected a topic name"),
    (["--robot", "youbot"], "external_pose: {topic: amcl_pose, max_age: 0}", "'external_pose.max_age'"),
    (["--robot", "youbot"], "external_pose: {topic: amcl_pose, max_age: 1, rate: 3}", "rate"),
    (["--robot", "youbot"], "localisation: {enabled: true, fault_after: 0}", "'localisation.fault_after'"),
    (["--robot", "youbot"], "localisation: {enabled: true, matcher: {huber: -1}}", "localisation.matcher.huber"),
    (["--robot", "youbot", "--localise"], "topics: {scan: ''}", "needs the scan"),
    (["--robot", "youbot"], "localisation: {enabled: true}\nexternal_pose: {topic: amcl_pose}",
     "localisation.enabled and an external pose"),
])
def test_bad_localisation_options_are_one_line_errors_exit_2(tmp_path, capsys, args, params, message):
    if params is not None:
        (tmp_path / "p.yaml").write_text(params + "\n")
        args = [*args, "--params", str(tmp_path / "p.yaml")]
    args = [str(tmp_path / "room.yaml") if a == "M" else a for a in args]
    (tmp_path / "room.yaml").write_text("image: none.pgm\n")
    assert main(["ros", "controller", *args]) == 2
    err = capsys.readouterr().err
    assert message in err and err.count("\n") == 1 and "Traceback" not in err, err
