"""The safety filter (issue 18, wbqp.control.safety): any resolver's command projected onto the QP's hard rows."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest
import yaml

from wbqp.config import Node
from wbqp.control.baseline import BaselineResolver
from wbqp.control.interface import Resolver, ResolverInput, ResolverOutput, Status
from wbqp.control.qp.config import constraint_parts
from wbqp.control.registry import controller_path, default_controller_path, load_controller
from wbqp.control.safety import PROJECTED, SafetyFilter
from wbqp.errors import ConfigError
from wbqp.robots import load_robot


@pytest.fixture(scope="module")
def youbot():
    return load_robot("youbot")


class Fixed(Resolver):
    """An inner resolver that returns ``qd`` (or raises ``error``) with ``status`` and ``reason``."""

    name = "fixed"

    def __init__(self, qd, status=Status.OK, reason="", error=None):
        self.qd, self.status, self.reason, self.error = np.asarray(qd, float), status, reason, error
        self.resets = 0

    def reset(self, q0):
        self.resets += 1

    def solve(self, inp):
        if self.error is not None:
            raise self.error
        return ResolverOutput(self.qd.copy(), self.status, self.reason, {"s_min": 0.1})


def _filter(robot, inner, constraints=None):
    cons = {"velocity": {}, "joint_position": {}} if constraints is None else constraints
    parts = constraint_parts(Node({"constraints": cons}, None, "safety_filter"), robot)
    return SafetyFilter(inner, robot, parts.bounds, parts.rows)


def _input(robot, **kw):
    q = robot.neutral()
    return ResolverInput(0.0, 0.01, q, np.zeros(robot.nv), np.zeros(6), np.zeros(3), np.eye(3), **kw)


def test_a_safe_command_passes_unchanged(youbot):
    qd = np.zeros(youbot.nv)
    qd[3:] = 0.5 * youbot.v_max[3:] * np.array([1, -1, 1, -1, 1])
    qd[:2] = [0.05, -0.02]
    out = _filter(youbot, Fixed(qd, Status.DEGRADED, "inner says")).solve(_input(youbot))
    assert np.allclose(out.qd, qd, atol=1e-9, rtol=0)
    assert (out.status, out.reason) == (Status.DEGRADED, "inner says")
    assert out.info["filter_change"] <= 1e-9 and out.info["s_min"] == 0.1


def test_a_command_beyond_a_velocity_limit_is_projected_onto_it(youbot):
    qd = np.zeros(youbot.nv)
    qd[3] = 3.0 * youbot.v_max[3]
    qd[5] = 0.1
    out = _filter(youbot, Fixed(qd)).solve(_input(youbot))
    expected = qd.copy()
    expected[3] = youbot.v_max[3]
    assert np.allclose(out.qd, expected, atol=1e-9, rtol=0)  # the closest feasible command: only that joint moves
    assert out.status == Status.DEGRADED and out.reason.startswith(PROJECTED), out.reason
    assert math.isclose(out.info["filter_change"], 2.0 * youbot.v_max[3], rel_tol=1e-9)


def test_the_base_is_kept_off_a_seen_wall(youbot):
    """The base commanded at 0.2 m/s towards scan points 0.06 m ahead of the footprint: the damper allows
    xi (d - d_s) / (d_i - d_s) = 0.2 * 0.01 / 0.25 = 0.008 m/s towards them."""
    front = youbot.footprint.size[0] / 2.0
    pts = np.column_stack([np.full(21, front + 0.06), np.linspace(-0.3, 0.3, 21)])
    qd = np.zeros(youbot.nv)
    qd[0] = 0.2
    f = _filter(youbot, Fixed(qd), {"base_obstacles": {"d_s": 0.05, "d_i": 0.3, "xi": 0.2}})
    out = f.solve(_input(youbot, obstacle_points=pts))
    assert out.status == Status.DEGRADED, out
    assert 0.0 < out.qd[0] <= 0.008 + 1e-9, out.qd
    assert math.isclose(out.info["filter_d_obs"], 0.06, abs_tol=1e-9)


@pytest.mark.parametrize("bad", ["raise", "nan"])
def test_a_failing_inner_resolver_gives_a_zero_command(youbot, bad):
    qd = np.full(youbot.nv, math.nan)
    inner = Fixed(qd, error=RuntimeError("boom") if bad == "raise" else None)
    out = _filter(youbot, inner).solve(_input(youbot))
    assert out.status == Status.STOPPED and not np.any(out.qd), out
    assert ("boom" in out.reason) if bad == "raise" else ("not finite" in out.reason), out.reason


def test_the_filter_itself_never_raises(youbot):
    f = _filter(youbot, Fixed(np.ones(youbot.nv) * 0.01))

    def broken(inp):
        raise ValueError("inside the projection")

    f.projection.solve = broken
    out = f.solve(_input(youbot))
    assert out.status == Status.STOPPED and not np.any(out.qd) and "inside the projection" in out.reason


def test_an_inner_stop_is_passed_on_and_a_projection_that_cannot_start_stops(youbot):
    inner = Fixed(np.zeros(youbot.nv), Status.STOPPED, "m_cap + b_cap < 0.05: motion impossible")
    f = _filter(youbot, inner, {"base_obstacles": {}})
    out = f.solve(_input(youbot))
    assert (out.status, out.reason) == (Status.STOPPED, inner.reason)
    inner.qd[3], inner.status, inner.reason = 0.1, Status.OK, ""
    out = f.solve(_input(youbot))  # no scan since the start: the QP's scan check stops the filter
    assert out.status == Status.STOPPED and not np.any(out.qd), out
    assert out.reason.startswith("safety filter: scan missing since the start"), out.reason
    f.reset(youbot.neutral())
    assert inner.resets == 1


def _yaml(tmp_path: Path, section) -> Path:
    data = yaml.safe_load(default_controller_path("baseline", "youbot").read_text())
    data["safety_filter"] = section
    path = tmp_path / "filtered.yaml"
    path.write_text(yaml.safe_dump(data))
    return path


def test_the_yaml_section_wraps_the_resolver_and_its_errors_name_the_key(youbot, tmp_path):
    plain, _ = load_controller(default_controller_path("baseline", "youbot"), youbot)
    assert isinstance(plain, BaselineResolver)  # the shipped thesis baseline: no filter
    safe, _ = load_controller(controller_path("baseline_youbot_safe", "youbot"), youbot)
    assert isinstance(safe, SafetyFilter) and isinstance(safe.inner, BaselineResolver)
    assert safe.name == "baseline_youbot_safe"
    for section, key in (({"tolerence": 1e-6}, "safety_filter.tolerence"),
                         ({"constraints": {"base_obstacles": {"d_x": 0.1}}}, "safety_filter.constraints.base_obstacles"),
                         ({"constraints": {"arm_obstacles": {"source": "map"}}},
                          "safety_filter.constraints.arm_obstacles.source"),
                         ({"tolerance": -1.0}, "safety_filter.tolerance")):
        path = _yaml(tmp_path, section)
        with pytest.raises(ConfigError) as exc:
            load_controller(path, youbot)
        message = str(exc.value)
        assert str(path) in message and key in message and "\n" not in message, message
