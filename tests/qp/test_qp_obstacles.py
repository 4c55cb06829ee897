"""Base-obstacle constraints in closed loop (SPEC 5): corridor and wall scenes, 200 random end-effector targets
behind or beside the obstacles; the true clearance (ground truth, not the scanner) never goes below d_s - 1 mm,
and no joint-limit or velocity-limit violation. Simulator, scanner and ground-truth distances from wbqp.sim."""

from __future__ import annotations

import numpy as np
import pytest
import yaml

from wbqp.control.interface import ResolverInput, base_twist_in_base_axes
from wbqp.control.qp import default_config_path, qp_from_mapping
from wbqp.sim import FootprintClearance, RobotScanner, SimConfig, Simulator
from wbqp.world import Scene

DT = 0.03
TICKS = 100
SPEED = 0.3  # m/s end-effector speed cap of the test's executor
D_S = 0.05
VEL_TOL = 1e-6  # m/s, rad/s: the base rows hold to the lower levels' 1e-9 margins; arm bounds exactly

SCENES = {
    "corridor": {"obstacles": [{"type": "box", "center": [0.0, 0.75, 0.3], "size": [8.0, 0.1, 0.6]},
                               {"type": "box", "center": [0.0, -0.75, 0.3], "size": [8.0, 0.1, 0.6]}]},
    "wall": {"obstacles": [{"type": "box", "center": [1.0, 0.0, 0.3], "size": [0.1, 3.0, 0.6]}]},
}


def _target(scene: str, rng) -> np.ndarray:
    z = rng.uniform(0.1, 0.6)
    if scene == "corridor":  # beyond a side wall, anywhere along it
        return np.array([rng.uniform(-1.5, 1.5), rng.choice([-1.0, 1.0]) * rng.uniform(0.8, 1.4), z])
    return np.array([rng.uniform(1.1, 2.0), rng.uniform(-2.2, 2.2), z])  # behind the wall or beside its ends


def run_trials(robot, resolver, scene_name: str, n: int, seed: int, ticks: int = TICKS) -> dict:
    scene = Scene.from_dict(SCENES[scene_name])
    scanner = RobotScanner(robot, scene)
    clearance = FootprintClearance(robot.footprint, scene)
    rng = np.random.default_rng(seed)
    worst, pos_viol, vel_viol, near, progress, below = np.inf, 0, 0, 0, [], 0
    scan = None
    for _ in range(n):
        q0 = robot.neutral()
        q0[:3] = [0.0, rng.uniform(-0.1, 0.1), rng.uniform(-0.4, 0.4)]
        sim = Simulator.for_robot(robot, SimConfig.from_dict({"dt": DT}), q0=q0)
        resolver.reset(q0)
        target = _target(scene_name, rng)
        qd_prev = np.zeros(robot.nv)
        scan = scanner.scan(sim.q_true) if scan is None else scan
        e0 = np.linalg.norm(target - robot.frame_pose(q0)[0])
        trial_min = np.inf
        for k in range(ticks):
            q = sim.q_odom.copy()
            x, _ = robot.frame_pose(q)
            v = 2.0 * (target - x)
            v *= min(1.0, SPEED / max(float(np.linalg.norm(v)), 1e-9))
            scanner.scan(sim.q_true, out=scan)
            pb = scanner.points_in_base(scan)
            pb = pb[~np.isnan(pb[:, 0])]
            c, s = np.cos(q[2]), np.sin(q[2])
            pts = q[:2] + pb @ np.array([[c, s], [-s, c]])
            out = resolver.solve(ResolverInput(k * DT, DT, q, qd_prev, np.r_[v, 0.0, 0.0, 0.0], target, np.eye(3),
                                               obstacle_points=pts, scan_angles=scan.angles,
                                               scan_ranges=scan.ranges))
            qd = out.qd
            nxt = q[3:] + qd[3:] * DT
            pos_viol += int(np.any(nxt < robot.q_lower[3:] - 1e-9) or np.any(nxt > robot.q_upper[3:] + 1e-9))
            vb = base_twist_in_base_axes(q, qd)
            vel_viol += int(np.any(np.abs(vb) > robot.v_max[:3] + VEL_TOL) or np.any(np.abs(qd[3:]) > robot.v_max[3:]))
            sim.step(qd)
            qd_prev = qd
            trial_min = min(trial_min, clearance(*sim.q_true[:3]).min_distance)
        worst = min(worst, trial_min)
        near += trial_min < D_S + 0.05
        progress.append(np.linalg.norm(target - robot.frame_pose(sim.q_true)[0]) / e0)
        below += trial_min < D_S - 1e-3
    return {"min_clearance": worst, "pos_violations": pos_viol, "vel_violations": vel_viol, "near": near,
            "progress": float(np.median(progress)), "trials_below": below}


@pytest.fixture(scope="module")
def qp_results(robots):
    """The shipped youBot QP with its base rows alone: with the arm rows against the scan (a wall is a prism to
    them) the arm stops before the wall first and the base rows are seldom what stops the base (those rows are
    tested in tests/control/test_fault_injection.py); and without its acceleration bound, which at this test's
    coarse DT = 0.03 s keeps the base from reaching the wall within the 3 s of a trial (0 of 30 trials within
    10 cm, against 7 of 30 without it), so that the rows are what stops the base."""
    robot = robots["youbot"]
    data = yaml.safe_load(default_config_path("youbot").read_text())
    del data["constraints"]["arm_obstacles"]
    del data["constraints"]["acceleration"]
    res = qp_from_mapping(data, robot)
    return {scene: run_trials(robot, res, scene, 100, seed) for seed, scene in enumerate(SCENES)}


@pytest.mark.parametrize("scene", sorted(SCENES))
def test_true_clearance_stays_above_safety_distance(qp_results, scene):
    r = qp_results[scene]
    assert r["min_clearance"] >= D_S - 1e-3, r
    assert r["near"] >= 10, r  # the constraint was what stopped the base in many trials
    assert r["progress"] < 0.8, r  # the end effector did move towards the targets


@pytest.mark.parametrize("scene", sorted(SCENES))
def test_no_limit_violations(qp_results, scene):
    r = qp_results[scene]
    assert r["pos_violations"] == 0 and r["vel_violations"] == 0, r


def test_without_the_obstacle_rows_the_base_collides(robots):
    """The scenes are not trivially safe: the same QP without base-obstacle rows hits the walls."""
    robot = robots["youbot"]
    res = qp_from_mapping({"damping": 1e-3, "tasks": [{"type": "frame", "Wx": [1, 1, 1, 0, 0, 0]},
                                                      {"type": "base_regularization", "priority": 1,
                                                       "weight": 0.3}]}, robot)
    for seed, scene in enumerate(SCENES):
        assert run_trials(robot, res, scene, 6, seed, ticks=300)["min_clearance"] < 0.0
