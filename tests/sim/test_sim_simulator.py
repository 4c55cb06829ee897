"""Kinematic simulator: saturation, lag, pseudo velocity, limits, slip and odometry, config parsing."""

from __future__ import annotations

import math
import tracemalloc

import numpy as np
import pytest

from wbqp.errors import ConfigError, InputError
from wbqp.robots import load_robot
from wbqp.sim.simulator import PseudoVelocity, SimConfig, Simulator, Slip

INF = np.inf
LOWER = np.array([-INF, -INF, -INF, -1.0, 0.0])
UPPER = np.array([INF, INF, INF, 1.0, 2.0])
VMAX = np.array([0.5, 0.4, 1.0, 1.5, 2.0])


def sim(config: SimConfig | None = None, q0=(0.0, 0.0, 0.0, 0.0, 1.0)) -> Simulator:
    return Simulator(LOWER, UPPER, VMAX, config, np.array(q0))


def wavy_commands(n: int, seed: int = 0) -> np.ndarray:
    rng = np.random.default_rng(seed)
    return rng.uniform(-0.6, 0.6, (n, 5)) * np.array([1, 1, 2, 1, 1]) + np.array([0.1, 0.0, 0.3, 0.0, 0.0])


def test_integrates_world_axis_base_velocity():
    s = sim(q0=(0.0, 0.0, math.pi / 2, 0.0, 1.0))
    for _ in range(100):
        s.step(np.array([0.1, 0.0, 0.0, 0.2, -0.1]))
    # world-axis command: +x in world although the base faces +y
    np.testing.assert_allclose(s.q_true, [0.1, 0.0, math.pi / 2, 0.2, 0.9], atol=1e-12)
    np.testing.assert_allclose(s.qd_true, [0.1, 0.0, 0.0, 0.2, -0.1], atol=1e-12)
    assert s.t == pytest.approx(1.0) and s.tick == 100


def test_velocity_and_position_limits():
    s = sim()
    s.step(np.array([0.0, 0.0, 5.0, 9.0, -9.0]))
    np.testing.assert_allclose(s.qd_true[2:], [1.0, 1.5, -2.0])
    for _ in range(200):
        s.step(np.array([0.0, 0.0, 0.0, 9.0, 9.0]))
    np.testing.assert_array_equal(s.q_true[3:], [1.0, 2.0])  # stopped exactly at the upper limits
    assert np.all(s.qd_true[3:] == 0.0)
    # base limits act in base axes: turned by 90 deg, a world-x command is a base-y command capped at 0.4
    t = sim(q0=(0.0, 0.0, math.pi / 2, 0.0, 1.0))
    t.step(np.array([1.0, 0.0, 0.0, 0.0, 0.0]))
    assert t.qd_true[0] == pytest.approx(0.4, abs=1e-12)


def test_first_order_lag_step_response():
    s = sim(SimConfig(dt=0.01, lag_base=0.1, lag_arm=0.05))
    for _ in range(20):
        s.step(np.array([0.2, 0.0, 0.0, 0.5, 0.0]))
    assert s.qd_true[0] == pytest.approx(0.2 * (1 - math.exp(-0.2 / 0.1)), rel=1e-12)
    assert s.qd_true[3] == pytest.approx(0.5 * (1 - math.exp(-0.2 / 0.05)), rel=1e-12)


def test_pseudo_velocity_latency_and_quantisation():
    cfg = SimConfig(dt=0.01, pseudo_velocity=PseudoVelocity(latency_ticks=3, quantum=0.001))
    s = sim(cfg)
    history = []
    for _ in range(10):
        s.step(np.array([0.0, 0.0, 0.0, 0.123, 0.0]))
        history.append(s.q_true[3])
    assert history[:3] == [0.0, 0.0, 0.0]  # the first command reaches the joint after 3 ticks
    # positions land on the quantisation grid: target after k ticks is 0.00123 k, sent rounded to 1e-3
    expected = [round(0.00123 * (k - 2), 3) for k in range(3, 10)]
    np.testing.assert_allclose(history[3:], expected, atol=1e-12)
    assert s.q_true[4] == 1.0  # the other arm joint holds still


def test_slip_off_odometry_is_truth_bit_exact():
    s = sim(SimConfig(lag_base=0.05, lag_arm=0.02))
    for cmd in wavy_commands(500):
        s.step(cmd)
        assert np.array_equal(s.q_odom, s.q_true)
    assert abs(s.q_true[2]) > 0.1 and np.hypot(*s.q_true[:2]) > 0.01


def test_robot_layout_slip_off_exact():
    robot = load_robot("youbot")
    s = Simulator.for_robot(robot, SimConfig.from_dict({"dt": 0.02, "actuator_lag": 0.05}))
    np.testing.assert_array_equal(s.q_true, robot.neutral())
    rng = np.random.default_rng(2)
    for _ in range(200):
        s.step(rng.uniform(-1, 1, robot.nq))
    assert np.array_equal(s.q_odom, s.q_true)
    assert np.all(s.q_true[3:] >= robot.q_lower[3:]) and np.all(s.q_true[3:] <= robot.q_upper[3:])


def run_slip(seed: int, n: int = 400) -> Simulator:
    s = sim(SimConfig(slip=Slip((0.05, 0.05, 0.05), (0.005, 0.005, 0.01), seed)))
    for cmd in wavy_commands(n):
        s.step(cmd)
    return s


def test_slip_on_drifts_reproducibly():
    a, b, c = run_slip(7), run_slip(7), run_slip(8)
    np.testing.assert_array_equal(a.q_true, b.q_true)
    np.testing.assert_array_equal(a.q_odom, b.q_odom)
    drift = np.abs(a.q_true[:3] - a.q_odom[:3])
    assert np.all(drift > 1e-4) and np.all(drift < 0.2)
    assert not np.array_equal(a.q_true, c.q_true)
    np.testing.assert_array_equal(a.q_true[3:], a.q_odom[3:])  # arm encoders are exact
    # open loop, the belief does not depend on the slip: odometry is exactly the slip-free run
    clean = sim()
    for cmd in wavy_commands(400):
        clean.step(cmd)
    np.testing.assert_array_equal(a.q_odom, clean.q_true)


def test_reset_reseeds():
    s = run_slip(3, 50)
    first = s.q_true.copy()
    s.reset(np.array([0.0, 0.0, 0.0, 0.0, 1.0]))
    for cmd in wavy_commands(50):
        s.step(cmd)
    np.testing.assert_array_equal(s.q_true, first)


def test_commanded_odometry_ignores_the_lag():
    s = sim(SimConfig(lag_base=0.2, odometry="commanded"))
    for _ in range(30):
        s.step(np.array([0.3, 0.0, 0.0, 0.0, 0.0]))
    assert s.q_odom[0] == pytest.approx(0.3 * 0.3, abs=1e-12)
    assert s.q_true[0] < s.q_odom[0] - 0.03


def test_step_allocates_nothing():
    s = sim(SimConfig(lag_base=0.1, pseudo_velocity=PseudoVelocity(2, 0.001), slip=Slip((0.1,) * 3, (0.01,) * 3)))
    cmd = np.array([0.1, 0.2, 0.3, 0.1, -0.1])
    s.step(cmd)
    tracemalloc.start()
    for _ in range(20):  # a first traced block: one-off caches of numpy and the generator land here
        s.step(cmd)
    wbqp_only = [tracemalloc.Filter(True, "*/wbqp/*", all_frames=True)]  # not xdist's I/O thread, not the load
    base = tracemalloc.take_snapshot().filter_traces(wbqp_only)
    for _ in range(200):
        s.step(cmd)
    grown = sum(d.size_diff for d in tracemalloc.take_snapshot().filter_traces(wbqp_only).compare_to(base, "filename"))
    tracemalloc.stop()
    assert grown < 512, grown  # what 200 steps still hold, allocated from wbqp's code


def test_state_is_read_only():
    s = sim()
    with pytest.raises(ValueError):
        s.q_true[0] = 1.0
    with pytest.raises(InputError, match="5 finite"):
        s.reset(np.array([0.0, np.nan, 0.0, 0.0, 0.0]))


def test_config_from_yaml_mapping():
    cfg = SimConfig.from_dict({"dt": 0.005, "actuator_lag": {"base": 0.1}, "odometry": "commanded",
                               "pseudo_velocity": {"latency_ticks": 2, "quantum": 0.0005},
                               "slip": {"multiplicative": [0.1, 0.2, 0.0], "additive": 0.01, "seed": 4}})
    assert cfg == SimConfig(0.005, 0.1, 0.0, PseudoVelocity(2, 0.0005), Slip((0.1, 0.2, 0.0), (0.01,) * 3, 4),
                            "commanded")
    assert SimConfig.from_dict({}) == SimConfig() and SimConfig().pseudo_velocity is None
    assert not SimConfig().slip.enabled


@pytest.mark.parametrize(("data", "key", "expected"), [
    ({"dt": 0}, "simulation.dt", "> 0"),
    ({"odometry": "gps"}, "simulation.odometry", "measured"),
    ({"slip": {"multiplicative": [0.1, 0.1]}}, "simulation.slip.multiplicative", "3 finite"),
    ({"slip": {"additive": -1}}, "simulation.slip.additive", ">= 0"),
    ({"pseudo_velocity": {"latency_ticks": 1.5}}, "simulation.pseudo_velocity.latency_ticks", "integer"),
    ({"actuator_lag": {"wheels": 0.1}}, "simulation.actuator_lag.wheels", "unknown key"),
    ({"slipp": {}}, "simulation.slipp", "unknown key"),
])
def test_config_errors(data, key, expected):
    with pytest.raises(ConfigError) as info:
        SimConfig.from_dict(data, "exp.yaml")
    assert "exp.yaml" in str(info.value) and f"'{key}'" in str(info.value) and expected in str(info.value)


def test_pseudo_velocity_joint_follows_the_delayed_target_after_a_stop():
    s = sim(SimConfig(dt=0.01, pseudo_velocity=PseudoVelocity(latency_ticks=3, quantum=0.0)))
    for _ in range(10):  # asks 3 rad/s: saturated to 1.5 rad/s before the position loop
        s.step(np.array([0.0, 0.0, 0.0, 3.0, 0.0]))
    assert s.q_true[3] == pytest.approx(0.015 * 7, abs=1e-12)
    stopped = []
    for _ in range(5):  # commanded to stop, the joint still reaches the 3 targets already sent
        s.step(np.zeros(5))
        stopped.append(s.q_true[3])
    np.testing.assert_allclose(stopped, [0.015 * 8, 0.015 * 9, 0.15, 0.15, 0.15], atol=1e-12)
