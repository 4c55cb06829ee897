"""The executors' compiled kernels against their Python reference (:func:`wbqp.jit.reference`): the projection
on the path's window and the path point (PathProgress), the finiteness test of every command."""

from __future__ import annotations

import math

import numpy as np
import pytest

from wbqp.control.executors.base import all_finite
from wbqp.control.executors.path_progress import PathProgress, path_point, project_on_window
from wbqp.jit import reference

TOL = 1e-12


def _path() -> np.ndarray:
    s = np.linspace(0.0, 1.0, 301)
    path = np.column_stack((0.4 + 0.1 * np.sin(6 * s), 0.6 * s - 0.2, 0.1 + 0.02 * np.sign(np.sin(20 * s))))
    path[100:103] = path[100]  # zero-length segments
    return path


def test_projection_and_path_point_equal_their_reference():
    ex = PathProgress(_path(), window=0.05)
    rng = np.random.default_rng(7)
    i, s = 0, 0.0
    for k in range(0, 301, 3):
        p = ex.path[k] + rng.normal(0.0, 0.004, 3)
        args = (ex._start, ex._seg, ex._len, ex._len2, ex._cum, ex._end, i, s)
        got = project_on_window(p, *args, ex._w, ex._t, ex._d2)
        want = reference(project_on_window)(p, *args, ex._w.copy(), ex._t.copy(), ex._d2.copy())
        assert got[0] == want[0] and got[1] == pytest.approx(want[1], abs=TOL)
        assert got[1] >= s  # never goes back
        i, s = got
        for target in (s + 0.01, -1.0, ex.total, ex.total + 1.0, 0.5 * ex.total):
            out, ref = np.empty(3), np.empty(3)
            path_point(target, ex.path, ex._start, ex._seg, ex._len, ex._cum, ex.total, out)
            reference(path_point)(target, ex.path, ex._start, ex._seg, ex._len, ex._cum, ex.total, ref)
            np.testing.assert_allclose(out, ref, rtol=0.0, atol=TOL)
    assert s == pytest.approx(ex.total, abs=0.01)


def test_path_point_is_on_the_path_by_arc_length():
    ex = PathProgress(np.array([[0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [1.0, 2.0, 0.0]]))
    out = np.empty(3)
    for s, want in ((0.25, [0.25, 0.0, 0.0]), (1.0, [1.0, 0.0, 0.0]), (2.0, [1.0, 1.0, 0.0]), (5.0, [1.0, 2.0, 0.0]),
                    (-1.0, [-1.0, 0.0, 0.0])):  # before the start: the first segment's line
        ex.point_at(s, out)
        np.testing.assert_allclose(out, want, atol=TOL)


@pytest.mark.parametrize("bad", [None, (0, 1), (1, 2), (2, 0), (3, 4)])
def test_all_finite_names_every_array(bad):
    arrays = [np.zeros(6), np.zeros(3), np.zeros(3), np.eye(3)]
    if bad is not None:
        a, k = bad
        arrays[a].flat[k] = (math.nan, math.inf, -math.inf, math.nan)[a]
    assert all_finite(*arrays) is (bad is None)
    assert reference(all_finite)(*arrays) is (bad is None)


def test_the_record_s_quaternion_is_pinocchio_s():
    import pinocchio as pin

    from wbqp.control.loop import quaternion_xyzw

    rng = np.random.default_rng(9)
    rotations = [pin.SE3.Random().rotation for _ in range(2000)]
    for axis in np.eye(3):  # half turns and near them: the branches without a positive trace
        rotations += [pin.exp3(axis * a) for a in (math.pi, -math.pi, math.pi - 1e-9, 1e-12, 2.5)]
    for _ in range(500):
        v = rng.normal(size=3)
        rotations.append(pin.exp3(v / np.linalg.norm(v) * (math.pi - 10 ** rng.uniform(-12, -1))))
    out, ref = np.empty(4), np.empty(4)
    for R in rotations:
        quaternion_xyzw(R, out)
        reference(quaternion_xyzw)(R, ref)
        np.testing.assert_allclose(out, ref, rtol=0.0, atol=TOL)
        np.testing.assert_allclose(out, pin.Quaternion(R).coeffs(), rtol=0.0, atol=TOL)
        assert abs(np.linalg.norm(out) - 1.0) < 1e-12


def test_the_input_checks_fast_path_agrees_with_the_full_one():
    from wbqp.control.interface import (
        InputCheck,
        ResolverInput,
        _finite_inputs,
        _within,
        finite_matrix,
        finite_vector,
    )
    from wbqp.robots import load_robot

    robot = load_robot("youbot")
    check = InputCheck(robot)
    q = robot.neutral()
    inp = ResolverInput(0.0, 0.01, q.copy(), np.zeros(robot.nq), np.zeros(6), np.zeros(3), np.eye(3))
    assert check.stop_reason(inp) == "" and check.limit_reason(inp.q) == ""
    for fn in (_finite_inputs, reference(_finite_inputs)):
        assert fn(inp.q, inp.twist, inp.x_ref, inp.R_ref, inp.qd_prev)
    for name in ("q", "twist", "x_ref", "R_ref", "qd_prev"):
        bad = ResolverInput(0.0, 0.01, q.copy(), np.zeros(robot.nq), np.zeros(6), np.zeros(3), np.eye(3))
        getattr(bad, name).flat[1] = math.nan
        assert not _finite_inputs(bad.q, bad.twist, bad.x_ref, bad.R_ref, bad.qd_prev)
        assert check.stop_reason(bad) != ""
    inp.R_ref = np.eye(3).ravel()  # a wrong shape is not the fast path's, and not an escape
    assert check.stop_reason(inp) == ""
    beyond = q.copy()
    beyond[4] = robot.q_upper[4] + 0.1
    for fn in (_within, reference(_within)):
        assert fn(q, check._lo, check._hi) and not fn(beyond, check._lo, check._hi)
    assert "beyond its limit" in check.limit_reason(beyond)
    assert finite_vector(q) and not finite_vector(np.r_[q, math.inf])
    for fn in (finite_matrix, reference(finite_matrix)):
        assert fn(np.eye(3)) and fn(np.zeros((0, 3)))
        for k in range(9):
            bad = np.eye(3)
            bad.flat[k] = (math.nan, math.inf, -math.inf)[k % 3]
            assert not fn(bad)
