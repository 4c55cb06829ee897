"""Backends agree (SPEC 5): every installed qpsolvers solver and the direct DAQP path to 1e-6 on 1000 random
states with active constraints; placo to 1e-5 on the problems it can express."""

from __future__ import annotations

import copy

import numpy as np
import pytest

from wbqp.control.qp import daqp_native, qp_from_mapping
from wbqp.control.qp.backends import DaqpDirect, QpsolversBackend, installed_qpsolvers

SOLVERS = installed_qpsolvers()

#: daqp-direct's two models (wbqp.control.qp.daqp_native); the native one where it is available
NATIVE_AND_WRAPPER = [pytest.param(True, id="native", marks=pytest.mark.skipif(
    not daqp_native.AVAILABLE, reason="the native DAQP model is not available here")), pytest.param(False, id="wrapper")]


def _count_active(qp, x, tol=1e-7):
    k = int(np.count_nonzero(x <= qp.lb + tol) + np.count_nonzero(x >= qp.ub - tol))
    if qp.C.shape[0]:
        k += int(np.count_nonzero(qp.C @ x >= qp.cu - tol))
    return k


@pytest.fixture(scope="module")
def level_one_problems(robots, make_input, state_config):
    """500 level-1 QPs per robot from the shipped configurations (1000 in all), with their DAQP solutions."""
    out = []
    for name, robot in robots.items():
        res = qp_from_mapping(state_config(name), robot)
        rng = np.random.default_rng(5)
        for _ in range(500):
            inp = make_input(robot, rng)
            res.reset(inp.q)
            qp = copy.deepcopy(res.build(inp).qp)
            sol = DaqpDirect().solve(qp)
            out.append((qp, sol.x, sol.ok))
    return out


def test_problems_have_active_constraints(level_one_problems):
    feasible = [p for p in level_one_problems if p[2]]
    assert len(feasible) == len(level_one_problems) == 1000
    active = sum(_count_active(qp, x) > 0 for qp, x, _ in feasible)
    assert active >= 0.9 * len(feasible)


EXACT = [s for s in SOLVERS if s in ("daqp", "quadprog")]  # active-set solvers
FIRST_ORDER = [s for s in SOLVERS if s not in EXACT]


def _agreement(level_one_problems, solver):
    backend = QpsolversBackend(solver)
    errors, same_ok = [], 0
    for qp, x_ref, ok_ref in level_one_problems:
        sol = backend.solve(qp)
        same_ok += sol.ok == ok_ref
        if sol.ok and ok_ref:
            errors.append(float(np.abs(sol.x - x_ref).max()))
    return np.array(errors), same_ok


@pytest.mark.parametrize("solver", EXACT)
def test_active_set_backends_agree_with_direct_path(level_one_problems, solver):
    errors, same_ok = _agreement(level_one_problems, solver)
    assert same_ok == len(level_one_problems)
    assert errors.max() <= 1e-6, f"{solver}: max |x - x_daqp| = {errors.max():.2e}"


@pytest.mark.parametrize("solver", FIRST_ORDER)
def test_first_order_backends_agree(level_one_problems, solver):
    """OSQP and ProxQP solve the whitened QP (identity Hessian, :func:`~wbqp.control.qp.problem.whitened`) with the
    settings of QPSOLVERS_SETTINGS, and their result is certified by the active-set polish: every one of the 1000
    states solved and within 1e-6 of the direct path."""
    errors, same_ok = _agreement(level_one_problems, solver)
    assert same_ok == len(level_one_problems) == errors.size
    assert errors.max() <= 1e-6, f"{solver}: max |x - x_daqp| = {errors.max():.2e}"


@pytest.mark.parametrize("solver", EXACT)
def test_whole_resolver_agrees_across_backends(robots, make_input, state_config, solver):
    """The lexicographic resolver (three levels, slack fallback) gives the same command on the exact backends."""
    for name, robot in robots.items():
        ref = qp_from_mapping(state_config(name), robot)
        other = qp_from_mapping(state_config(name), robot, backend=f"qpsolvers:{solver}")
        rng = np.random.default_rng(9)
        for _ in range(60):
            inp = make_input(robot, rng)
            ref.reset(inp.q)
            other.reset(inp.q)
            a, b = ref.solve(inp), other.solve(inp)
            assert a.status == b.status
            np.testing.assert_allclose(b.qd, a.qd, rtol=0, atol=1e-6)


PLACO_CASES = {
    "position": {"Wx": [1, 1, 1, 0, 0, 0], "weights": None},
    "pose": {"Wx": [1, 1, 1, 0.1, 0.1, 0.1], "weights": [1.0, 1.0, 2.0, 1.0, 0.5, 1.0, 1.0, 2.0]},
}


@pytest.mark.parametrize("case", sorted(PLACO_CASES))
def test_placo_agrees(robots, make_input, case):
    pytest.importorskip("placo")
    spec = PLACO_CASES[case]
    for robot in robots.values():
        cfg = {"damping": 1e-3, "tasks": [{"type": "frame", "Wx": spec["Wx"]}],
               "constraints": {"joint_position": {"gain": 0.5},
                               "base_obstacles": {"d_s": 0.05, "d_i": 0.3, "xi": 0.2, "sectors": 8}}}
        if spec["weights"] is not None:
            cfg["joint_weights"] = spec["weights"]
        ref = qp_from_mapping(cfg, robot)
        pl = qp_from_mapping(cfg, robot, backend="placo")
        rng = np.random.default_rng(3)
        for _ in range(100):
            inp = make_input(robot, rng)
            a, b = ref.solve(inp), pl.solve(inp)
            np.testing.assert_allclose(b.qd, a.qd, rtol=0, atol=1e-5)


def _stacked_qp(rng, n: int, m: int):
    """A random strictly convex QP in the resolver's stacked layout ([bounds; rows] limit arrays)."""
    from wbqp.control.qp.problem import QPData

    W = rng.normal(size=(n, n))
    lower, upper = np.full(n + m, -np.inf), np.full(n + m, np.inf)
    qp = QPData(W.T @ W + 0.1 * np.eye(n), rng.normal(size=n), lower[:n], upper[:n], rng.normal(size=(m, n)),
                lower[n:], upper[n:], stacked=(lower, upper))
    return qp


@pytest.mark.parametrize("native", NATIVE_AND_WRAPPER)
def test_daqp_keeps_each_stacked_problem_warm_and_never_reuses_a_stale_one(native):
    """Two stacked problems of other shapes solved in turn (the resolver's level 1 and a lower level) each take the
    warm shortcut; a problem of the same shape from other buffers in between does not break the first one: every
    answer equals a cold solve's. Every array changes in place each round (H, f, A, both limits) and the count of
    real rows changes (the rest padded with 0 x <= inf), as the resolver's do: the warm update must see them all (the
    lower limits from the buffer DAQP was set up with; an update naming H alone fails this: a padded row that turns
    real stays ignored)."""
    rng = np.random.default_rng(17)
    a, b = _stacked_qp(rng, 6, 4), _stacked_qp(rng, 3, 9)
    plain = _stacked_qp(rng, 6, 4)
    plain.stacked = None  # same shape as a, its own limit arrays
    warm = DaqpDirect(native=native)
    for k in range(12):
        for qp in ((a, b) if k % 3 else (a, plain, b)):
            n = qp.f.shape[0]
            W = rng.normal(size=(n, n))
            qp.H[...] = W.T @ W + 0.1 * np.eye(n)
            qp.C[...] = rng.normal(size=qp.C.shape)
            qp.f[:] = rng.normal(size=n)
            qp.ub[:] = 0.5 + rng.random(qp.ub.shape[0])
            qp.lb[:] = -qp.ub
            qp.cu[:] = 0.3 * rng.random(qp.cu.shape[0])
            real = int(rng.integers(0, qp.cu.shape[0] + 1))  # this round's rows; the others 0 x <= inf (the padding)
            qp.C[real:] = 0.0
            qp.cu[real:] = np.inf
            got, want = warm.solve(qp), DaqpDirect(native=False).solve(qp)
            assert got.ok and want.ok
            np.testing.assert_allclose(got.x, want.x, rtol=0, atol=1e-9)
    assert {id(a), id(b)} <= set(warm._warm)


@pytest.mark.parametrize("native", NATIVE_AND_WRAPPER)
def test_daqp_sees_new_lower_limits_in_a_strided_stacked_array(native):
    """Stacked limit arrays that are views with a stride: DAQP copies such an array at set-up, so the warm path
    (which reads the lower limits from the array the model holds) must not take them; every answer equals a cold
    solve's as the limits change."""
    rng = np.random.default_rng(5)
    n, m = 5, 3
    qp = _stacked_qp(rng, n, m)
    lower, upper = np.full(2 * (n + m), -np.inf)[::2], np.full(n + m, np.inf)
    qp.lb, qp.ub, qp.cl, qp.cu, qp.stacked = lower[:n], upper[:n], lower[n:], upper[n:], (lower, upper)
    backend = DaqpDirect(native=native)
    for _ in range(6):
        qp.f[:] = rng.normal(size=n)
        qp.ub[:] = 1.0 + rng.random(n)
        qp.lb[:] = 0.2 + 0.5 * rng.random(n)  # a positive lower limit binds
        qp.cu[:] = 10.0
        got, want = backend.solve(qp), DaqpDirect(native=False).solve(qp)
        assert got.ok and want.ok
        np.testing.assert_allclose(got.x, want.x, rtol=0, atol=1e-9)
        assert np.all(got.x >= qp.lb - 1e-9)


@pytest.mark.parametrize("native", NATIVE_AND_WRAPPER)
def test_daqp_warm_path_follows_the_arrays_the_model_holds(native):
    """The warm update names H and A only (DAQP then reads f and both limits from the arrays it holds): a second
    problem of the same shape over the same limit arrays but its own H, f and A, solved in turn with the first on one
    backend, must never leave the first reading its f; an f that is not the array the model holds (rebound, or
    strided: DAQP copies it) takes the full update. Every answer equals a cold solve's."""
    from wbqp.control.qp.problem import QPData

    rng = np.random.default_rng(29)
    n, m = 5, 4
    a = _stacked_qp(rng, n, m)
    lower, upper = a.stacked
    b = QPData(a.H.copy(), rng.normal(size=n), a.lb, a.ub, rng.normal(size=(m, n)), a.cl, a.cu, stacked=a.stacked)
    backend = DaqpDirect(native=native)
    for k in range(16):
        upper[:n] = 0.5 + rng.random(n)
        lower[:n] = -upper[:n]
        upper[n:] = 0.2 * rng.random(m)
        for j, qp in enumerate((a, b) if k % 2 else (a, a, b)):
            W = rng.normal(size=(n, n))
            qp.H[...] = W.T @ W + 0.1 * np.eye(n)
            qp.C[...] = rng.normal(size=qp.C.shape)
            if k == 10 and j == 1:  # a, warm after its first solve of the round
                qp.f = np.zeros(n)  # rebound: not the array the model holds (its new values below)
            if k == 12 and j == 1:
                qp.f = np.zeros(2 * n)[::2]  # strided: DAQP would copy it
            qp.f[:] = 3.0 * rng.normal(size=n)
            got, want = backend.solve(qp), DaqpDirect(native=False).solve(qp)
            assert got.ok and want.ok
            np.testing.assert_allclose(got.x, want.x, rtol=0, atol=1e-9)
            if k % 2 == 0 and j == 1 and k != 10:  # a's second solve of the round: warm, unless its f is strided
                assert (id(a) in backend._warm) == (k < 12)
