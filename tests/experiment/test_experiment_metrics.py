"""Metrics of one run (SPEC 8) on synthetic run arrays with known answers."""

from __future__ import annotations

import numpy as np
import pytest

from wbqp.experiment.analysis import metrics as M


def _run(T: int = 101, dt: float = 0.01) -> dict[str, np.ndarray]:
    t = np.arange(T) * dt
    s = np.linspace(0.0, 1.0, T)
    q = np.zeros((T, 4))
    q[:, 0] = 0.5 * s  # base moves 0.5 m in x
    q[:, 3] = 0.2 * s  # one arm joint
    ee = np.zeros((T, 7))
    ee[:, 0] = q[:, 0] + 0.3
    ee[:, 1] = 0.1 * s  # tool moves 0.1 m in y relative to the base
    ee[:, 2] = 0.4
    ee[:, 6] = 1.0
    qd = np.gradient(q, dt, axis=0)
    return {
        "t": t, "q_true": q, "q_odom": q.copy(), "qd_cmd": qd, "ee_true": ee, "ee_believed": ee.copy(),
        "ee_ref": ee.copy(), "status": np.zeros(T, np.int8), "tick_us": np.linspace(10.0, 30.0, T),
        "planned_path": ee[:, :3].copy(), "path_demo": ee[:, :3] + [0.0, 0.0, 0.002], "goal": ee[-1, :3].copy(),
        "q_min": np.array([-np.inf, -np.inf, -np.inf, 0.0]), "q_max": np.array([np.inf, np.inf, np.inf, 1.0]),
        "v_max": np.array([1.0, 1.0, 1.0, 1.0]), "clearance_base": np.linspace(0.3, 0.02, T),
        "clearance_arm": np.full(T, 0.5), "s_min": np.linspace(0.1, 0.05, T),
        "goal_tolerance": np.array(0.01), "safety_distance": np.array(0.05),
    }


def test_perfect_run_succeeds_with_zero_errors() -> None:
    m = M.run_metrics(_run())
    assert m["path_err_mean_mm"] == pytest.approx(0.0, abs=1e-9)
    assert m["path_err_max_mm"] == pytest.approx(0.0, abs=1e-9)
    assert m["demo_err_mean_mm"] == pytest.approx(2.0, abs=1e-9)
    assert m["goal_err_mm"] == pytest.approx(0.0, abs=1e-9)
    assert m["success"] == 1.0 and m["finished"] == 1.0
    assert m["joint_limit_ticks"] == 0 and m["velocity_limit_ticks"] == 0 and m["collision_ticks"] == 0


def test_clearance_time_below_safety_and_min() -> None:
    run = _run()
    m = M.run_metrics(run)
    d = run["clearance_base"]
    assert m["min_clearance_base_m"] == pytest.approx(0.02)
    assert m["min_clearance_m"] == pytest.approx(0.02)
    assert m["time_below_safety_s"] == pytest.approx(0.01 * np.count_nonzero(d < 0.05))


def test_collision_makes_the_run_fail() -> None:
    run = _run()
    run["clearance_arm"] = run["clearance_arm"].copy()
    run["clearance_arm"][50:53] = -0.001
    m = M.run_metrics(run)
    assert m["collision_ticks"] == 3 and m["success"] == 0.0


def test_goal_error_and_believed_error_differ_under_drift() -> None:
    run = _run()
    run["ee_true"] = run["ee_true"].copy()
    run["ee_true"][:, 0] += np.linspace(0.0, 0.03, run["t"].size)  # truth drifts 30 mm in x
    run["q_true"] = run["q_true"].copy()
    run["q_true"][:, 0] += np.linspace(0.0, 0.03, run["t"].size)
    m = M.run_metrics(run)
    assert m["goal_err_mm"] == pytest.approx(30.0)
    assert m["goal_err_believed_mm"] == pytest.approx(0.0, abs=1e-9)
    assert m["odom_drift_mm"] == pytest.approx(30.0)
    assert m["success"] == 0.0


def test_limit_violations_counted_per_tick() -> None:
    run = _run()
    run["q_true"] = run["q_true"].copy()
    run["q_true"][10:14, 3] = 1.2
    run["qd_cmd"] = run["qd_cmd"].copy()
    run["qd_cmd"][20, 3] = 2.0
    m = M.run_metrics(run)
    assert m["joint_limit_ticks"] == 4
    assert m["velocity_limit_ticks"] == 1


def test_velocity_limits_checked_in_base_axes() -> None:
    qd = np.array([[0.0, 0.9, 0.0]])
    q = np.array([[0.0, 0.0, np.pi / 2]])  # facing +y: a +y world velocity is +x in base axes
    vb = M.base_axes_command(q, qd)
    assert vb[0, 0] == pytest.approx(0.9) and vb[0, 1] == pytest.approx(0.0, abs=1e-12)
    assert M.velocity_limit_violations(vb, np.array([0.5, 1.0, 1.0])) == 1
    assert M.velocity_limit_violations(vb, np.array([1.0, 0.5, 1.0])) == 0


def test_base_share_tick_stats_s_min_and_smoothness() -> None:
    m = M.run_metrics(_run())
    assert m["base_share"] == pytest.approx(0.5 / 0.6)
    assert m["tick_median_us"] == pytest.approx(20.0)
    assert m["tick_p95_us"] == pytest.approx(np.percentile(np.linspace(10, 30, 101), 95))
    assert m["s_min_min"] == pytest.approx(0.05)
    acc, jerk = M.peak_derivatives(np.array([[0.0], [1.0], [1.0], [1.0]]), 0.1)
    assert acc == pytest.approx(10.0) and jerk == pytest.approx(100.0)


def test_missing_optional_keys_give_nan_not_numbers() -> None:
    run = _run()
    for k in ("planned_path", "path_demo", "goal", "clearance_base", "clearance_arm", "s_min", "q_min", "v_max"):
        del run[k]
    m = M.run_metrics(run)
    for k in ("path_err_mean_mm", "demo_err_max_mm", "shape_err_mean_mm", "goal_err_mm", "min_clearance_m", "s_min_min",
              "joint_limit_ticks", "velocity_limit_ticks"):
        assert np.isnan(m[k]), k
    assert m["success"] == 0.0  # no goal: success cannot be claimed


def test_stopped_run_and_nan_run_fail() -> None:
    run = _run()
    run["status"] = run["status"].copy()
    run["status"][-1] = 2
    assert M.run_metrics(run)["success"] == 0.0
    run = _run()
    run["ee_true"] = run["ee_true"].copy()
    run["ee_true"][40] = np.nan
    m = M.run_metrics(run)
    assert m["finite"] == 0.0 and m["success"] == 0.0


def test_path_error_directions_catch_a_path_that_stops_short() -> None:
    ref = np.column_stack([np.linspace(0, 1, 101), np.zeros(101), np.zeros(101)])
    half = ref[:51]
    e = M.path_errors_mm(half, ref)
    assert e.forward == pytest.approx(0.0, abs=1e-9)
    assert e.reverse > 100.0 and e.hausdorff == pytest.approx(500.0)


def test_goal_adapted_demo_keeps_the_shape_and_moves_the_ends() -> None:
    s = np.linspace(0, 1, 201)
    demo = np.column_stack([s, 0.1 * np.sin(np.pi * s), np.zeros_like(s)])
    moved = M.goal_adapted_demo(demo, np.zeros(3), np.array([1.0, 0.2, 0.0]))
    assert np.allclose(moved[0], 0.0) and np.allclose(moved[-1], [1.0, 0.2, 0.0])
    assert np.allclose(moved[:, 1] - demo[:, 1], 0.2 * M.arc_progress(demo))  # the bump rides on the new chord
    run = _run()
    run["path_demo"] = run["planned_path"].copy()
    m = M.run_metrics(run)
    assert m["shape_err_mean_mm"] == pytest.approx(0.0, abs=1e-9)  # executed = demo moved to its own goal
