"""Strict priorities (SPEC 5): a lower level never changes a higher level's achieved task velocity."""

from __future__ import annotations

import numpy as np
import pytest

from wbqp.control.qp import qp_from_mapping

EE = {"type": "frame", "priority": 0, "Wx": [1, 1, 1, 0, 0, 0]}
# conflicting lower tasks: hold the base still, pull the arm to its limits' midpoint fast, turn the base
LOWER = [{"type": "base_regularization", "priority": 1, "weight": 3.0},
         {"type": "posture", "priority": 1, "weight": 1.0, "gain": 5.0},
         {"type": "base_orientation", "priority": 2, "weight": 1.0, "gain": 3.0, "mode": "fixed", "yaw": 1.0}]


def _cfg(tasks, obstacles: bool):
    cons = {"joint_position": {"gain": 0.5}}
    if obstacles:
        cons["base_obstacles"] = {"d_s": 0.05, "d_i": 0.3, "xi": 0.2, "sectors": 8}
    return {"damping": 1e-3, "tasks": tasks, "constraints": cons}


@pytest.mark.parametrize("robot_name", ["youbot", "hsr"])
@pytest.mark.parametrize("obstacles", [False, True])
def test_lower_levels_keep_the_end_effector_velocity(robots, make_input, robot_name, obstacles):
    robot = robots[robot_name]
    alone = qp_from_mapping(_cfg([EE], obstacles), robot)
    stacked = qp_from_mapping(_cfg([EE] + LOWER, obstacles), robot)
    rng = np.random.default_rng(21)
    changed = 0
    for _ in range(80):
        inp = make_input(robot, rng, points=obstacles, speed=0.1)
        alone.reset(inp.q)
        stacked.reset(inp.q)
        a, b = alone.solve(inp), stacked.solve(inp)
        J = robot.frame_jacobian(inp.q)[:3]
        np.testing.assert_allclose(J @ b.qd, J @ a.qd, rtol=0, atol=1e-7)
        changed += np.abs(b.qd - a.qd).max() > 1e-3  # the lower levels did act
    assert changed >= 60


def test_same_level_trades_off_but_priority_does_not(robots, make_input):
    """The conflict is real: with the posture in the end effector's level, the end-effector velocity changes."""
    robot = robots["youbot"]
    alone = qp_from_mapping(_cfg([EE], False), robot)
    mixed = qp_from_mapping(_cfg([EE, dict(LOWER[1], priority=0)], False), robot)
    rng = np.random.default_rng(2)
    worst = 0.0
    for _ in range(20):
        inp = make_input(robot, rng, points=False, speed=0.1)
        J = robot.frame_jacobian(inp.q)[:3]
        worst = max(worst, float(np.abs(J @ mixed.solve(inp).qd - J @ alone.solve(inp).qd).max()))
    assert worst > 1e-3


def test_lower_level_respects_hard_constraints(robots, make_input):
    robot = robots["youbot"]
    res = qp_from_mapping(_cfg([EE] + LOWER, True), robot)
    rng = np.random.default_rng(4)
    for _ in range(50):
        inp = make_input(robot, rng, speed=0.3)
        res.reset(inp.q)
        out = res.solve(inp)
        qp = res.last_qp
        assert qp.max_violation(out.qd) <= 1e-7
