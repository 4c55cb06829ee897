"""Executors, the closed loop (never raises), run files (round trip, key checks) and the IK helper."""

from __future__ import annotations

import zipfile

import numpy as np
import pytest

from wbqp.control.baseline import BaselineResolver
from wbqp.control.baseline.split import SplitParams
from wbqp.control.baseline.wdls import WDLSSolver
from wbqp.control.executors import Executor, PathFollower, TimeTracker, orientation_error
from wbqp.control.interface import Resolver, ResolverOutput, Status
from wbqp.control.loop import run_loop
from wbqp.control.runfile import REQUIRED_KEYS, load_run, save_run
from wbqp.errors import ConfigError, InputError
from wbqp.robots import load_robot
from wbqp.robots.frames import base_to_world
from wbqp.robots.ik import tool_position_ik
from wbqp.sim.simulator import SimConfig, Simulator

SEED = [0.0, 0.0, 0.0, 2.95, 2.2, -1.5, 2.2, 2.923]


@pytest.fixture(scope="module")
def youbot():
    return load_robot("youbot")


def _baseline(robot, base_locked=False):
    return BaselineResolver(robot, WDLSSolver(np.diag([1, 1, 1, 0, 0, 0.0]), np.eye(5), 0.01),
                            SplitParams(0.01, 0.085), base_locked=base_locked)


def _start(robot, p_base=(0.5, 0.0, 0.1)):
    return tool_position_ik(robot, base_to_world(robot, np.zeros(3), np.array(p_base)), np.array(SEED)).q


def test_ik_places_the_tool_away_from_singularities(youbot):
    res = tool_position_ik(youbot, base_to_world(youbot, np.zeros(3), np.array([0.522, -0.058, 0.042])),
                           np.array(SEED))
    p, _ = youbot.frame_pose_in_base(res.q)
    np.testing.assert_allclose(p, [0.522, -0.058, 0.042], atol=1e-5)
    assert res.s_min > 0.085
    with pytest.raises(InputError):
        tool_position_ik(youbot, np.array([2.0, 0.0, 0.2]), np.array(SEED))


def test_orientation_error_is_the_so3_log():
    import pinocchio as pin

    w = np.array([0.1, -0.2, 0.3])
    R = pin.exp3(np.array([0.3, 0.1, -0.4]))
    np.testing.assert_allclose(orientation_error(pin.exp3(w) @ R, R), w, atol=1e-12)


def test_path_follower_gains_cap_and_waypoint_advance():
    path = np.array([[0.0, 0, 0], [0.01, 0, 0], [0.02, 0, 0]])
    pf = PathFollower(path, k_ff=60, k_fb=10, speed_cap=0.05, waypoint_tolerance=0.005)
    pf.reset(path[0], np.eye(3))
    cmd = pf.command(0.0, np.array([0.0, 0.001, 0]), np.eye(3))
    raw = 60 * (path[1] - path[0]) + 10 * (path[1] - [0.0, 0.001, 0])
    np.testing.assert_allclose(cmd.twist[:3], raw / np.linalg.norm(raw) * 0.05)
    assert cmd.waypoint == 0
    cmd = pf.command(0.0, np.array([0.0101, 0.0, 0]), np.eye(3))
    assert pf.i == 1 and cmd.waypoint == 1  # p[1] reached
    cmd = pf.command(0.0, np.array([0.018, 0.0, 0]), np.eye(3))
    assert pf.i == 2 and not cmd.done  # at the last waypoint: pure feedback
    np.testing.assert_allclose(cmd.twist[:3], 10 * (path[2] - [0.018, 0, 0]))
    assert pf.command(0.0, np.array([0.0199, 0, 0]), np.eye(3)).done


def test_time_tracker_feedforward_and_feedback():
    t = np.array([0.0, 1.0, 2.0])
    X = np.array([[0.0, 0, 0], [0.1, 0, 0], [0.2, 0, 0]])
    V = np.array([[0.1, 0, 0]] * 3)
    tt = TimeTracker(t, X, V, K=5.0)
    tt.reset(X[0], np.eye(3))
    cmd = tt.command(0.5, np.array([0.0, 0.01, 0]), np.eye(3))
    np.testing.assert_allclose(cmd.x_ref, [0.05, 0, 0])
    np.testing.assert_allclose(cmd.twist[:3], [0.1 + 5 * 0.05, -0.05, 0])
    assert cmd.waypoint == -1 and isinstance(tt, Executor)


class _Boom(Resolver):
    name = "boom"

    def reset(self, q0):
        pass

    def solve(self, inp):
        raise RuntimeError("kaboom")


class _NaNExecutor(PathFollower):
    """A path follower whose path turns NaN after 0.05 s."""

    def command(self, t, p, R):
        if t >= 0.05:
            self.path[:] = np.nan
        return super().command(t, p, R)


def test_loop_never_raises_resolver_error_becomes_status(youbot):
    q0 = _start(youbot)
    p0, _ = youbot.frame_pose(q0)
    sim = Simulator.for_robot(youbot, SimConfig(dt=0.01), q0)
    res = run_loop(youbot, _Boom(), PathFollower(np.vstack([p0, p0 + [0.05, 0, 0]])), sim, max_time=1.0)
    assert res.outcome.startswith("stopped: resolver error: RuntimeError") and res.ticks == 1
    assert res.arrays["status"][-1] == int(Status.STOPPED)
    np.testing.assert_array_equal(res.arrays["qd_cmd"][-1], 0.0)


def test_loop_nan_reference_stops(youbot):
    q0 = _start(youbot)
    p0, _ = youbot.frame_pose(q0)
    sim = Simulator.for_robot(youbot, SimConfig(dt=0.01), q0)
    res = run_loop(youbot, _baseline(youbot), _NaNExecutor(np.vstack([p0, p0 + [0.05, 0, 0]])), sim, max_time=1.0)
    assert res.outcome == "stopped: non-finite reference or pose"
    assert not res.arrays["ref_valid"][-1] and res.arrays["ref_valid"][0]
    assert np.all(np.isfinite(res.arrays["q_true"]))


class _BrokenExecutor(PathFollower):
    def command(self, t, p, R):
        raise ValueError("no reference")


def test_loop_executor_error_becomes_status(youbot):
    q0 = _start(youbot)
    p0, _ = youbot.frame_pose(q0)
    sim = Simulator.for_robot(youbot, SimConfig(dt=0.01), q0)
    res = run_loop(youbot, _baseline(youbot), _BrokenExecutor(np.vstack([p0, p0])), sim, max_time=1.0)
    assert res.outcome == "stopped: executor error: ValueError: no reference" and res.ticks == 1


def test_loop_reaches_a_short_path_and_run_file_round_trip(youbot, tmp_path):
    q0 = _start(youbot)
    p0, _ = youbot.frame_pose(q0)
    path = p0 + np.linspace(0, 1, 20)[:, None] * np.array([0.03, 0.02, -0.01])
    sim = Simulator.for_robot(youbot, SimConfig(dt=0.01), q0)
    res = run_loop(youbot, _baseline(youbot), PathFollower(path), sim, max_time=5.0)
    assert res.outcome == "reached"
    a = res.arrays
    assert np.linalg.norm(a["ee_true"][-1, :3] - path[-1]) < 1e-3
    np.testing.assert_allclose(a["q_true"], a["q_odom"])  # no slip
    out = save_run(tmp_path / "run.npz", {**a, "path_planned": path}, {"robot": "youbot", "seed": 0})
    back = load_run(out)
    assert set(REQUIRED_KEYS) <= set(back) and back["meta"]["robot"] == "youbot"
    for key in a:  # every array, bit for bit, its dtype too
        np.testing.assert_array_equal(back[key], a[key])
        assert back[key].dtype == a[key].dtype, key
    with zipfile.ZipFile(out) as zf:  # numpy's npz layout, every member deflated
        assert {i.filename for i in zf.infolist()} == {f"{k}.npy" for k in back} | {"version.npy"}
        assert {i.compress_type for i in zf.infolist()} == {zipfile.ZIP_DEFLATED}
    old = save_run(tmp_path / "old.npz", {**a, "path_planned": path}, {"robot": "youbot", "base_fixed": True})
    assert load_run(old)["meta"] == {"robot": "youbot", "base_locked": True}  # the key's name before base_locked
    bad = {k: v for k, v in a.items() if k != "q_odom"}
    with pytest.raises(InputError):
        save_run(tmp_path / "bad.npz", bad, {})
    assert not (tmp_path / "bad.npz").exists()
    (tmp_path / "junk.npz").write_bytes(b"not a zip")
    with pytest.raises(ConfigError):
        load_run(tmp_path / "junk.npz")


def test_baseline_splits_and_keeps_the_twist(youbot):
    from wbqp.control.interface import ResolverInput

    q = _start(youbot, (0.55, 0.0, 0.05))  # stretched: s_min between s_l and s_h
    res = _baseline(youbot)
    twist = np.array([0.03, 0.01, -0.005, 0, 0, 0])
    out = res.solve(ResolverInput(0.0, 0.01, q, np.zeros(8), twist, np.zeros(3), np.eye(3)))
    assert isinstance(out, ResolverOutput) and out.status == Status.OK
    J = youbot.frame_jacobian(q)
    assert out.qd[2] == 0.0  # the base does not rotate
    np.testing.assert_allclose(out.qd[:2], (1 - out.info["m_cap"]) * twist[:2])
    np.testing.assert_allclose(J[:3] @ out.qd, twist[:3], atol=2e-3)
    fixed = _baseline(youbot, base_locked=True).solve(
        ResolverInput(0.0, 0.01, q, np.zeros(8), twist, np.zeros(3), np.eye(3)))
    np.testing.assert_array_equal(fixed.qd[:3], 0.0)


def test_baseline_scales_into_the_velocity_limits_in_base_axes(youbot):
    from wbqp.control.interface import ResolverInput, base_twist_in_base_axes

    q = _start(youbot, (0.55, 0.0, 0.05))
    q[2] = 0.7  # rotated base: the base limits act along its own axes
    res = _baseline(youbot)
    twist = np.array([3.0, -2.0, 0.0, 0, 0, 0])  # far beyond every limit
    out = res.solve(ResolverInput(0.0, 0.01, q, np.zeros(8), twist, np.zeros(3), np.eye(3)))
    assert out.status == Status.DEGRADED and "scaled" in out.reason
    axes = np.concatenate([base_twist_in_base_axes(q, out.qd), out.qd[3:]])
    limit = np.where(youbot.v_max > 0, youbot.v_max, np.inf)
    assert np.max(np.abs(axes) / limit) == pytest.approx(1.0)


def test_registry_names_paths_and_errors(youbot, tmp_path):
    from wbqp.control.registry import controller_path, load_controller, register_resolver

    assert controller_path("baseline", "youbot").name == "baseline_youbot.yaml"
    assert controller_path("baseline_youbot_production", "youbot").name == "baseline_youbot_production.yaml"
    with pytest.raises(InputError):
        controller_path("nothing_like_this", "youbot")
    wrong = tmp_path / "hsr_for_youbot.yaml"
    wrong.write_text((controller_path("baseline", "hsr")).read_text())
    with pytest.raises(ConfigError, match="robot"):
        load_controller(wrong, youbot)
    custom = tmp_path / "custom.yaml"
    custom.write_text("type: constant\nspeed: 0.0\n")
    register_resolver("constant", lambda node, robot: ("built", node.number("speed"), robot.name))
    assert load_controller(custom, youbot)[0] == ("built", 0.0, "youbot")
    custom.write_text("type: unheard_of\n")
    with pytest.raises(ConfigError, match="type"):
        load_controller(custom, youbot)
