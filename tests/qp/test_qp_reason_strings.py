"""Status reasons are a small set of strings (issue 19 item 6): the slack value is in ``info``, not in the reason
(a run had 45 distinct reason strings, one per slack value)."""

from __future__ import annotations

import numpy as np

from wbqp.control.interface import ResolverInput, Status, safe_solve
from wbqp.control.qp import default_config_path, load_qp


def test_relaxed_reason_does_not_embed_the_slack(robots):
    robot = robots["youbot"]
    res = load_qp(default_config_path("youbot"), robot)
    q = robot.neutral()
    hx = robot.footprint.size[0] / 2
    ys = np.linspace(-0.15, 0.15, 7)
    reasons, slacks = set(), []
    for gap in (0.005, 0.01, 0.02, 0.03):  # walls in front and behind, inside d_s: more slack the closer
        pts = np.r_[np.c_[np.full(7, hx + gap), ys], np.c_[np.full(7, -hx - gap), ys]]
        res.reset(q)
        inp = ResolverInput(0.0, 0.01, q, np.zeros(robot.nv), np.array([0.2, 0, 0, 0, 0, 0.0]), np.zeros(3),
                            np.eye(3), obstacle_points=pts)
        out, _ = safe_solve(res, inp)
        assert out.status == Status.DEGRADED
        reasons.add(out.reason)
        slacks.append(out.info["slack"])
    assert len(set(np.round(slacks, 6))) == 4
    assert len(reasons) == 1 and "slack" in reasons.pop()
