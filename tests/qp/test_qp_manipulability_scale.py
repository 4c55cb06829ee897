"""The manipulability task's scale (issue 19 item 6): in m^3 it changes nothing on the youBot; relative to m_min
the same weight makes the QP raise the manipulability in the end-effector task's null space."""

from __future__ import annotations

import numpy as np
import pytest

from wbqp.control.interface import ResolverInput
from wbqp.control.qp import qp_from_mapping
from wbqp.tasks.manipulability_task import manipulability_and_gradient

EE = {"type": "frame", "priority": 0, "Wx": [1, 1, 1, 0, 0, 0]}
POSTURE = {"type": "posture", "priority": 1, "target": "center", "weight": 0.1, "gain": 0.5}


def _solve(robot, tasks, q):
    res = qp_from_mapping({"damping": 1e-3, "tasks": tasks, "constraints": {"joint_position": {"gain": 0.5}}}, robot)
    res.reset(q)
    x, _ = robot.frame_pose(q)
    inp = ResolverInput(0.0, 0.01, q, np.zeros(robot.nv), np.zeros(6), x, np.eye(3), obstacle_points=np.zeros((0, 2)))
    return res.solve(inp).qd


def test_relative_scale_acts_on_the_youbot_where_m3_does_not(robots):
    robot = robots["youbot"]
    q = robot.named_configuration("candle")
    q[4:7] += [0.3, -0.4, 0.3]  # near the stretched singularity, inside the limits
    J = robot.frame_jacobian(q)
    m, grad = manipulability_and_gradient(J[:3, 3:], J[3:, 3:])
    manip = {"type": "manipulability", "priority": 1, "weight": 1.0, "gain": 2.0, "m_min": 0.005}
    assert m < 0.5 * manip["m_min"]
    without = _solve(robot, [EE, POSTURE], q)
    absolute = _solve(robot, [EE, POSTURE, manip], q)
    relative = _solve(robot, [EE, POSTURE, {**manip, "scale": "relative"}], q)
    rate = {k: float(grad @ qd[3:]) for k, qd in (("without", without), ("absolute", absolute),
                                                  ("relative", relative))}
    wanted = manip["gain"] * (manip["m_min"] - m)  # [m^3/s]
    # the end-effector task (priority 0) holds the tool still in all three
    for qd in (without, absolute, relative):
        np.testing.assert_allclose(J[:3] @ qd, 0.0, atol=1e-7)
    assert abs(rate["absolute"] - rate["without"]) < 0.01 * wanted
    assert rate["relative"] > rate["without"] + 0.2 * wanted
    assert np.abs(relative - without).max() > 10 * np.abs(absolute - without).max()


def test_scale_is_checked(robots):
    with pytest.raises(Exception, match="scale"):
        qp_from_mapping({"tasks": [EE, {"type": "manipulability", "priority": 1, "scale": "per_m3"}]},
                        robots["youbot"])
