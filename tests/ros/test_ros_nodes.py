"""``wbqp ros sim`` and ``wbqp ros controller`` as two separate processes on a private ROS graph (a random
ROS_DOMAIN_ID, discovery restricted to localhost), with a probe node in the test process.

Skipped when rclpy is absent, unless WBQP_REQUIRE_ROS=1 (CI) turns the skip into a failure. Each test runs one goal at most.
No assertion on time: the stale case checks what was published, and prints the measured delay.
"""

from __future__ import annotations

import importlib.util
import os
import signal
import time

import numpy as np
import pytest
import yaml
from ros_helpers import EXP, experiment_params

from wbqp.cli import main
from wbqp.control.runfile import load_run
from wbqp.dmp.library import Library
from wbqp.experiment.plan import plan
from wbqp.experiment.run import run_experiment
from wbqp.experiment.spec import load_experiment

if importlib.util.find_spec("rclpy") is None:
    if os.environ.get("WBQP_REQUIRE_ROS") == "1":
        pytest.fail("WBQP_REQUIRE_ROS=1 but rclpy is not installed (pip install '.[ros]')", pytrace=False)
    pytest.skip("the ROS 2 extra is not installed (pip install '.[ros]')", allow_module_level=True)

from wbqp.ros.probe import Probe, isolated_env, start, stop

#: generous bounds on how long a process may take to come up or a run to finish on a loaded 2-core machine [s];
#: they only end a hung test, nothing is asserted on time
UP, RUN = 300.0, 900.0


@pytest.fixture
def graph(tmp_path):
    """(env, log file, started processes); every process left is killed at the end."""
    env = isolated_env()
    log = open(tmp_path / "nodes.log", "w")  # noqa: SIM115 - closed below
    procs = []
    yield env, log, procs
    for p in procs:
        if p.poll() is None:
            p.kill()
            p.communicate()
    log.close()


def _library(tmp_path, exp, name: str):
    pl = plan(exp, 0, 0)
    pl.dmp.name = name
    Library(tmp_path / "lib").add(pl.dmp)
    return pl


def _params(tmp_path, exp, **extra) -> str:
    path = tmp_path / "params.yaml"
    path.write_text(yaml.safe_dump(experiment_params(exp, **extra)))
    return str(path)


def _lockstep(tmp_path, graph, experiment: str, controller: str, send) -> tuple:
    """sim --lockstep + controller (sync: stamp); ``send(probe)`` sends the reference; returns
    (controller summary, sim summary, run file)."""
    import json

    env, log, procs = graph
    exp = load_experiment(EXP / experiment)
    pl = _library(tmp_path, exp, "primitive")
    # the simulator waits for the controller in lockstep: a tick's inputs age only while the simulator steps, which
    # a loaded machine can stretch past 3 periods; 1 s keeps the comparison about control, not about load
    params = _params(tmp_path, exp, input_timeout=1.0, controller=controller)
    procs.append(start(["ros", "sim", "--experiment", str(EXP / experiment), "--seed", "0", "--lockstep"], env, log))
    procs.append(start(["ros", "controller", "--robot", exp.robot.name, "--controller", controller, "--library",
                        str(tmp_path / "lib"), "--params", params, "--record", str(tmp_path / "ros.npz"),
                        "--ros-args", "-p", "use_sim_time:=true"], env, log))
    probe = Probe(env)
    try:
        assert probe.wait_for_controller(UP), "the controller did not come up"
        send(probe, pl)
        assert probe.spin_until(lambda: {"reached", "stopped"} & set(probe.states()), RUN), probe.states()[-5:]
    finally:
        probe.close()
    rc_c, out_c = stop(procs[1])
    rc_s, out_s = stop(procs[0])
    assert rc_c == 0 and rc_s == 0
    return json.loads(out_c.splitlines()[-1]), json.loads(out_s.splitlines()[-1]), load_run(tmp_path / "ros.npz")


def test_youbot_goal_over_ros_is_the_run_of_wbqp_run(tmp_path, graph):
    """A goal of youbot_whole_body (parabola, goal 0) sent as a PoseStamped: the robot reaches it, and the final
    true tool position is within 10 mm of the in-process ``wbqp run`` of the same goal and seed (the QP)."""
    t0 = time.monotonic()
    ctl, sim, run = _lockstep(tmp_path, graph, "youbot_whole_body.yaml", "qp",
                              lambda probe, pl: probe.send_goal(pl.goal))
    result, arrays, _ = run_experiment(load_experiment(EXP / "youbot_whole_body.yaml"), "qp", goal=0, seed=0)
    err = float(np.linalg.norm(run["ee_true"][-1, :3] - arrays["ee_true"][-1, :3]))
    print(f"\nyoubot over ROS: {run['t'].shape[0]} ticks (wbqp run {result.ticks}), final true tool position "
          f"{1e3 * err:.6f} mm from wbqp run; controller latency {ctl['latency_us']}; "
          f"test {time.monotonic() - t0:.0f} s")
    assert ctl["outcomes"] == ["reached"] == [result.outcome]
    assert err < 0.010
    assert bool(run["completed"]) and run["meta"]["source"] == "wbqp ros controller"
    assert sim["rejected_commands"] == 0
    # wbqp play shows the ROS run
    assert main(["play", str(tmp_path / "ros.npz"), "--html", str(tmp_path / "ros.html")]) == 0
    assert (tmp_path / "ros.html").stat().st_size > 10_000


def test_hsr_pick_place_path_over_ros_with_the_qp(tmp_path, graph):
    """The HSR pick-and-place plan sent as a nav_msgs/Path, the QP with the table scene: reached, no collision, the
    base stays out of d_s (ground truth), and the final true tool position within 10 mm of ``wbqp run``."""
    t0 = time.monotonic()
    ctl, _, run = _lockstep(tmp_path, graph, "hsr_pick_place.yaml", "qp",
                            lambda probe, pl: probe.send_path(pl.path, pl.t))
    d_s = yaml.safe_load((EXP.parent / "wbqp/control/data/qp_hsr.yaml").read_text())["constraints"][
        "base_obstacles"]["d_s"]
    base, arm = float(np.nanmin(run["clearance_base"])), float(np.nanmin(run["clearance_arm"]))
    result, arrays, _ = run_experiment(load_experiment(EXP / "hsr_pick_place.yaml"), "qp", goal=0, seed=0)
    err = float(np.linalg.norm(run["ee_true"][-1, :3] - arrays["ee_true"][-1, :3]))
    print(f"\nHSR over ROS: {run['t'].shape[0]} ticks (wbqp run {result.ticks}), clearance base {base:.4f} m "
          f"(d_s {d_s}), arm {arm:.4f} m, final true tool position {1e3 * err:.6f} mm from wbqp run; "
          f"test {time.monotonic() - t0:.0f} s")
    assert ctl["outcomes"] == ["reached"]
    assert arm > 0.0 and base > 0.0
    assert base >= d_s - 0.001  # the damper's d_s, to 1 mm (wbqp run: 0.0510 m)
    assert err < 0.010


def test_killing_the_sim_makes_the_controller_publish_zero_and_report_stale(tmp_path, graph):
    """Real-time simulator, default timeout (3 control periods): SIGKILL the simulator mid-run; the controller
    publishes zero and reports STALE, nothing but zero after; SIGTERM then publishes one zero command, exit 0."""
    env, log, procs = graph
    exp = load_experiment(EXP / "youbot_whole_body.yaml")
    _library(tmp_path, exp, "primitive")
    params = _params(tmp_path, exp, sync="latest")
    procs.append(start(["ros", "sim", "--experiment", str(EXP / "youbot_whole_body.yaml")], env, log))
    procs.append(start(["ros", "controller", "--robot", "youbot", "--controller", "baseline", "--library",
                        str(tmp_path / "lib"), "--params", params], env, log))
    probe = Probe(env)
    try:
        assert probe.wait_for_controller(UP)
        probe.send_goal(plan(exp, 0, 0).goal)
        # moving (ticks not stale), and the arm command heard moving (its writer matched the probe: discovery
        # matches each topic on its own, so a status heard says nothing of the command topics)
        assert probe.spin_until(lambda: probe.states().count("ok") >= 10 and any(any(v) for _, v in probe.heard.arm),
                                RUN), "the arm never moved"
        procs[0].kill()
        t_kill = time.monotonic()
        procs[0].communicate()
        assert probe.spin_until(lambda: any(t > t_kill and s == "stale" for t, s, _, _ in probe.heard.status), 60)
        t_stale, _, reason, level = next((t, s, r, lv) for t, s, r, lv in probe.heard.status
                                         if t > t_kill and s == "stale")
        assert level == 3 and "timeout 0.030 s" in reason
        n_status = len(probe.heard.status)
        probe.spin_until(lambda: len(probe.heard.status) >= n_status + 20, 60)  # twenty more watchdog periods
        # joint states still queued when the watchdog fired may be younger than the timeout and are answered;
        # then only STALE and zero commands, every period
        tail = probe.heard.status[-5:]
        assert [s for _, s, _, _ in tail] == ["stale"] * 5
        arm_tail = [v for t, v in probe.heard.arm if t >= tail[0][0]]
        twist_tail = [v for t, v in probe.heard.twist if t >= tail[0][0]]
        assert arm_tail and all(not any(v) for v in arm_tail)
        assert twist_tail and all(v == (0.0, 0.0, 0.0) for v in twist_tail)
        late_arm = [t for t, v in probe.heard.arm if t > t_stale and any(v)]
        first_zero = next(t for t, v in probe.heard.arm if t > t_kill and not any(v))
        print(f"\nsim killed: first zero arm command {1e3 * (first_zero - t_kill):.1f} ms and STALE "
              f"{1e3 * (t_stale - t_kill):.1f} ms after the kill ({reason}); {len(late_arm)} queued joint states "
              "answered after it")
        n_before = len(probe.heard.twist)
        rc, _ = stop(procs[1], signal.SIGTERM)
        assert rc == 0
    finally:
        probe.close()
    assert len(probe.heard.twist) >= n_before


@pytest.mark.parametrize("sig", [signal.SIGINT, signal.SIGTERM])
def test_ctrl_c_or_sigterm_publishes_one_zero_command_and_exits_0(tmp_path, graph, sig):
    env, log, procs = graph
    procs.append(start(["ros", "controller", "--robot", "hsr", "--controller", "baseline"], env, log))
    probe = Probe(env)
    try:
        assert probe.wait_for_controller(UP)
        assert probe.states()[-1] == "stale"  # no inputs at all: zero commands, STALE
        # the probe matching the command writers does not mean they matched the probe (discovery runs on each
        # side): a command heard does; the watchdog publishes a zero command every period while STALE
        assert probe.spin_until(lambda: probe.heard.twist and probe.heard.arm, UP), "no command heard while STALE"
        assert all(v == (0.0, 0.0, 0.0) for _, v in probe.heard.twist)
        assert not any(any(v) for _, v in probe.heard.arm)
        n = len(probe.heard.status)
        rc, out = stop(procs[0], sig)
        probe.spin_until(lambda: any(s == "stopped" for _, s, _, _ in probe.heard.status[n:]), 10)
    finally:
        probe.close()
    assert rc == 0 and '"node": "controller"' in out
    last = [(s, r) for _, s, r, _ in probe.heard.status[n:]]
    assert ("stopped", "node shut down") in last
    assert probe.heard.twist[-1][1] == (0.0, 0.0, 0.0) and not any(probe.heard.arm[-1][1])


def test_a_map_latched_before_the_controller_starts_is_received_and_localised_pose_follows_the_truth(tmp_path,
                                                                                                     graph):
    """The probe publishes the mapped room's map as map_server does (transient local) before the controller
    exists; the controller (``--localise``) receives it, localises, and publishes ``localised_pose`` (frame map,
    x, y, yaw covariance at [0, 1, 5]) every tick of the goal, within 2 mm median and 5 mm max of the simulated
    truth of the same stamp (slip on: odometry drifts)."""
    from wbqp.sim.setup import seeded_simulation

    env, log, procs = graph
    mapped = EXP / "youbot_mapped_room.yaml"
    exp = load_experiment(mapped)
    pl = _library(tmp_path, exp, "primitive")
    _, scanner = seeded_simulation(exp.robot, exp.simulation, exp.q_start, exp.scene, 0)
    grid = exp.localisation.grid(exp.scene, scanner.scanner.height)
    params = _params(tmp_path, exp, input_timeout=1.0, controller="qp")
    probe = Probe(env)
    try:
        probe.publish_map(grid)
        probe.listen_poses("localised_pose")
        probe.listen_poses("ground_truth", odometry=True)
        procs.append(start(["ros", "sim", "--experiment", str(mapped), "--seed", "0", "--lockstep"], env, log))
        procs.append(start(["ros", "controller", "--robot", "youbot", "--controller", "qp", "--library",
                            str(tmp_path / "lib"), "--params", params, "--localise", "--ros-args", "-p",
                            "use_sim_time:=true"], env, log))
        assert probe.wait_for_controller(UP), "the controller did not come up"
        probe.send_goal(pl.goal, frame="map")
        poses = probe.heard.poses["localised_pose"]
        assert probe.spin_until(lambda: len(poses) >= 300, RUN), (len(poses), probe.heard.status[-3:])
    finally:
        probe.close()
    assert stop(procs[1])[0] == 0 and stop(procs[0])[0] == 0
    truth = {stamp: pose for stamp, _, pose, _ in probe.heard.poses["ground_truth"]}
    err, yaw = [], []
    for stamp, frame, pose, cov in poses:
        assert frame == "map" and cov[0] > 0.0 and cov[7] > 0.0 and cov[35] > 0.0 and cov[14] == 0.0
        if stamp in truth:
            err.append(float(np.hypot(pose[0] - truth[stamp][0], pose[1] - truth[stamp][1])))
            yaw.append(abs(pose[2] - truth[stamp][2]))
    moved = float(np.hypot(*(np.array(poses[-1][2][:2]) - poses[0][2][:2])))
    print(f"\nlocalised_pose over ROS: {len(poses)} poses, {len(err)} matched to the truth by stamp; error median "
          f"{1e3 * np.median(err):.3f} mm, max {1e3 * max(err):.3f} mm, yaw median "
          f"{np.degrees(np.median(yaw)):.4f} deg; the base moved {1e3 * moved:.1f} mm")
    assert len(err) >= 0.9 * len(poses) and moved > 0.01
    assert np.median(err) <= 0.002 and max(err) <= 0.005


def test_an_external_pose_topic_replaces_the_matcher(tmp_path, graph):
    """``--pose-topic amcl_pose``: an estimate 10 cm and 2 deg off the simulated truth (no matcher would say so),
    published once by the probe as AMCL would, is the controller's ``localised_pose`` (the robot stands: odometry
    carries it unchanged), with its covariance."""
    env, log, procs = graph
    mapped = EXP / "youbot_mapped_room.yaml"
    exp = load_experiment(mapped)
    _library(tmp_path, exp, "primitive")
    params = _params(tmp_path, exp, input_timeout=1.0, sync="latest")
    probe = Probe(env)
    try:
        probe.listen_poses("localised_pose")
        probe.listen_poses("ground_truth", odometry=True)
        amcl = probe.pose_publisher("amcl_pose")
        procs.append(start(["ros", "sim", "--experiment", str(mapped)], env, log))
        procs.append(start(["ros", "controller", "--robot", "youbot", "--controller", "baseline", "--library",
                            str(tmp_path / "lib"), "--params", params, "--pose-topic", "amcl_pose"], env, log))
        assert probe.wait_for_controller(UP), "the controller did not come up"
        assert probe.spin_until(lambda: amcl.get_subscription_count() > 0, UP)
        truth = probe.heard.poses["ground_truth"]
        assert probe.spin_until(lambda: bool(truth), RUN)
        stamp, _, (x, y, yaw), _ = truth[-1]
        estimate = (x + 0.1, y, yaw + np.radians(2.0))
        probe.publish_pose("amcl_pose", estimate, np.diag([1e-3, 2e-3, 3e-3]), stamp)
        poses = probe.heard.poses["localised_pose"]
        assert probe.spin_until(lambda: len(poses) >= 5, RUN), probe.heard.status[-3:]
    finally:
        probe.close()
    assert stop(procs[1])[0] == 0
    _, frame, pose, cov = poses[-1]
    assert frame == "map"
    np.testing.assert_allclose(pose, estimate, atol=1e-9)
    assert cov[0] >= 1e-3 and cov[7] >= 2e-3 and cov[35] >= 3e-3
