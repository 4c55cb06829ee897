"""The compiled kernel of the direct path (wbqp/control/qp/_kernel.c) against the pure-Python direct path it mirrors:
the same commands (to round-off amplified by the damping), statuses, reasons and diagnostics, on random states of
both footprints (rectangle, circle), a full Wx, the base locked, points on or inside the footprint, more points than
rows and non-finite inputs."""

from __future__ import annotations

import math
import os

import numpy as np
import pytest

from wbqp.control.interface import ResolverInput, Status
from wbqp.control.qp import kernel as kernel_mod
from wbqp.control.qp.config import qp_from_mapping

pytestmark = pytest.mark.skipif(not kernel_mod.available() and os.environ.get("WBQP_REQUIRE_KERNEL") != "1",
                                reason="the compiled kernel is not built (no C compiler at install time)")


def config(W=(1.0, 1.0, 1.0, 0.01, 0.01, 0.01), base=True, sectors=8):
    c = {"damping": 1e-3, "tasks": [{"type": "frame", "Wx": [list(r) for r in W] if np.ndim(W) == 2 else list(W)}],
         "constraints": {"velocity": {"scale": 1.0}, "joint_position": {"gain": 0.5}}}
    if base:
        c["constraints"]["base_obstacles"] = {"d_s": 0.05, "d_i": 0.6, "xi": 0.3, "sectors": sectors, "memory": 0,
                                              "max_gap": 0.0, "extrapolate": 0.0, "reduce": False}
    else:
        c["base"] = "locked"
    return c


def pair(robot, cfg):
    a, b = qp_from_mapping(cfg, robot), qp_from_mapping(cfg, robot)
    b._kernel = None  # the pure-Python direct path
    return a, b


def points_near(robot, q, rng, k):
    """k world points around the base, some inside the footprint or on its outline."""
    ang = rng.uniform(-math.pi, math.pi, k)
    rad = rng.uniform(0.0, 0.9, k)
    pb = np.c_[np.cos(ang), np.sin(ang)] * rad[:, None]
    c, s = math.cos(q[2]), math.sin(q[2])
    return q[:2] + pb @ np.array([[c, s], [-s, c]])


def compare(a, b, robot, rng, ticks, *, max_points=8, sequence=False):
    """Run both resolvers on the same inputs; returns how many ticks had active rows (the kernel's damper rows)."""
    q = robot.random_configuration(rng, margin=-0.05)  # some joints outside their limits
    with_rows = 0
    for _ in range(ticks):
        if not sequence:
            q = robot.random_configuration(rng, margin=-0.05)
        inp = ResolverInput(0.0, 0.01, q, np.zeros(robot.nv), rng.standard_normal(6) * 0.4, np.zeros(3), np.eye(3),
                            obstacle_points=points_near(robot, q, rng, int(rng.integers(0, max_points + 1))))
        oa = a.solve(inp)
        qa = oa.qd.copy()
        ob = b.solve(inp)
        assert np.max(np.abs(qa - ob.qd)) <= 1e-9, (qa, ob.qd)
        assert (oa.status, oa.reason) == (ob.status, ob.reason)
        assert oa.info.keys() == ob.info.keys()
        for key in oa.info:
            assert oa.info[key] == pytest.approx(ob.info[key], abs=1e-12)
        with_rows += oa.info["rows"] > 4
        if sequence:
            q = q + qa * 0.01
    return with_rows


@pytest.mark.parametrize("name", ["youbot", "hsr"])
def test_kernel_matches_python_direct_path(robots, name):
    robot = robots[name]
    a, b = pair(robot, config())
    assert a._kernel is not None and b._kernel is None
    with_rows = compare(a, b, robot, np.random.default_rng(3), 600)
    assert with_rows > 100  # obstacle rows in many draws


def test_kernel_matches_with_a_full_weight_matrix_and_in_closed_loop(robots):
    robot = robots["youbot"]
    rng = np.random.default_rng(4)
    B = np.diag([1.0, 1.0, 1.0, 0.1, 0.1, 0.1]) + 0.05 * rng.standard_normal((6, 6))
    W = B @ B.T  # a full weight: symmetric positive semidefinite, as the config requires
    a, b = pair(robot, config(W=W))
    assert not a._direct["diag"]
    compare(a, b, robot, rng, 300)
    a, b = pair(robot, config())
    compare(a, b, robot, rng, 300, sequence=True)  # warm starts and the row count changing tick to tick


def test_kernel_with_the_base_locked(robots):
    robot = robots["hsr"]
    a, b = pair(robot, config(base=False))
    assert a._kernel is not None and a.n == robot.nv - 3
    compare(a, b, robot, np.random.default_rng(5), 300)


def test_more_points_than_rows_and_non_finite_inputs_take_the_python_code(robots):
    robot = robots["youbot"]
    a, b = pair(robot, config(sectors=3))
    compare(a, b, robot, np.random.default_rng(6), 200, max_points=8)
    q = robot.neutral()
    for bad in ("q", "twist", "points"):
        inp = ResolverInput(0.0, 0.01, q.copy(), np.zeros(robot.nv), np.full(6, 0.1), np.zeros(3), np.eye(3),
                            obstacle_points=np.array([[1.0, 0.0]]))
        getattr(inp, "q" if bad == "q" else ("twist" if bad == "twist" else "obstacle_points"))[0] = np.nan
        oa, ob = a.solve(inp), b.solve(inp)
        assert (oa.status, oa.reason) == (ob.status, ob.reason)
        np.testing.assert_allclose(oa.qd, ob.qd, rtol=0, atol=1e-9)  # two float code paths: round-off, not bits
        assert np.all(np.isfinite(oa.qd))
    inp.q[:] = q
    inp.twist[:] = 0.1
    assert a.solve(inp).status != Status.STOPPED  # and back to normal


def test_inputs_of_other_dtypes_take_the_python_code(robots):
    robot = robots["youbot"]
    a, b = pair(robot, config())
    q = robot.neutral()
    inp = ResolverInput(0.0, 0.01, q, np.zeros(robot.nv), np.full(6, 0.1), np.zeros(3), np.eye(3),
                        obstacle_points=np.array([[1, 0], [0, 1]]))  # integers
    oa, ob = a.solve(inp), b.solve(inp)
    assert (oa.status, oa.reason) == (ob.status, ob.reason)
    np.testing.assert_allclose(oa.qd, ob.qd, rtol=0, atol=1e-12)


def test_kernel_refuses_wrong_buffers():
    with pytest.raises(ValueError, match="float64"):
        kernel_mod.Kernel(H=np.zeros((3, 3), np.float32), f=np.zeros(3), lb=np.zeros(3), ub=np.zeros(3),
                          C=np.zeros((1, 3)), cu=np.zeros(1), reg=np.eye(3), W=np.eye(6), v_lo=np.zeros(3),
                          v_hi=np.zeros(3), q_min=np.zeros(3), q_max=np.zeros(3), col0=0, diag=True, gain=0.5,
                          base_rows=0, vx_max=0.0, vy_max=0.0, damper=False, kind=0, hx=0.0, hy=0.0, radius=0.0,
                          cx=0.0, cy=0.0, d_s=0.0, d_i=1.0, xi=0.1, max_rows=0)


def test_pure_python_switch(monkeypatch, robots):
    monkeypatch.setenv("WBQP_PURE_PYTHON", "1")
    assert not kernel_mod.available()
    assert qp_from_mapping(config(), robots["youbot"])._kernel is None


def test_kernel_is_built_where_required():
    """CI sets WBQP_REQUIRE_KERNEL=1: an install that silently lost the extension fails here instead of skipping."""
    if os.environ.get("WBQP_REQUIRE_KERNEL") != "1":
        pytest.skip("checked only where WBQP_REQUIRE_KERNEL=1 (CI)")
    assert kernel_mod.Kernel is not None, "wbqp.control.qp._kernel was not built (see setup.py)"
