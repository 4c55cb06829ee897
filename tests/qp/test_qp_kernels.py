"""The QP assembly's compiled kernels (issue 25) against their Python reference (the same source, wbqp.jit), and the
lower levels' fused assembly against an independent solve of the same lexicographic problem.

The two paths of a kernel agree to 1e-12 relative (their sums run in another order and may use FMA), never bit for
bit; comparisons that are exact by construction (min, max, integer results) are compared exactly.
"""

from __future__ import annotations

import numpy as np
import pytest
import yaml

from wbqp.control.interface import ResolverInput
from wbqp.control.qp import default_config_path, qp_from_mapping
from wbqp.control.qp.backends import DaqpDirect
from wbqp.control.qp.hierarchy import LowerLevels, lower_level_into, null_space_into, restrict_into, step_into
from wbqp.control.qp.problem import (
    QPData,
    assemble_level,
    clip_and_check,
    copy_bounds,
    gram,
    intersect_bounds,
    put_rows,
    stack_objectives,
)
from wbqp.control.qp.resolver import unrealised
from wbqp.jit import reference
from wbqp.tasks.base import TickContext

TOL = 1e-12


def _close(a, b, scale=1.0):
    np.testing.assert_allclose(a, b, rtol=TOL, atol=TOL * scale)


def _same_ticks(first, second, q0, ticks: int, make, check=None) -> set:
    """Both resolvers reset at q0, then ``ticks`` ticks each on ``make(k, qd_prev)`` (a fresh ResolverInput per
    resolver; qd_prev the first's last command): equal commands (to 1e-12), statuses, reasons and info keys, info
    values to 1e-15; ``check()`` after each tick. Returns the reasons seen."""
    first.reset(q0)
    second.reset(q0)
    qd = np.zeros(q0.shape[0])
    reasons = set()
    for k in range(ticks):
        a, b = first.solve(make(k, qd)), second.solve(make(k, qd))
        np.testing.assert_allclose(a.qd, b.qd, rtol=0, atol=1e-12)
        assert (a.status, a.reason, list(a.info)) == (b.status, b.reason, list(b.info))
        assert list(a.info.values()) == pytest.approx(list(b.info.values()), rel=1e-15, abs=1e-15)
        if check is not None:
            check()
        reasons.add(a.reason)
        qd = a.qd
    return reasons


def test_gram_matches_its_reference_and_numpy():
    rng = np.random.default_rng(0)
    A, b = rng.normal(size=(12, 8)), rng.normal(size=12)
    W = rng.normal(size=(8, 8))
    reg = 1e-3 * (W.T @ W + W @ W.T)  # symmetric to the bit
    for rows in (0, 5, 12):
        out = [(np.zeros((8, 8)), np.zeros(8)) for _ in range(2)]
        gram(A, b, rows, reg, *out[0])
        reference(gram)(A, b, rows, reg, *out[1])
        _close(out[0][0], out[1][0], 10.0)
        _close(out[0][1], out[1][1], 10.0)
        _close(out[0][0], A[:rows].T @ A[:rows] + reg, 10.0)
        _close(out[0][1], -(A[:rows].T @ b[:rows]), 10.0)
        assert np.array_equal(out[0][0], out[0][0].T)


def test_stack_objectives_grows_its_buffers_only_when_needed():
    A, b = np.zeros((4, 3)), np.zeros(4)
    objs = [(np.ones((2, 3)), np.array([1.0, 2.0])), (2 * np.ones((1, 3)), np.array([3.0]))]
    A2, b2, rows = stack_objectives(objs, A, b)
    assert A2 is A and b2 is b and rows == 3
    assert np.array_equal(A[:3, 0], [1.0, 1.0, 2.0]) and np.array_equal(b[:3], [1.0, 2.0, 3.0])
    A3, b3, rows = stack_objectives(objs * 2, A, b)
    assert rows == 6 and A3.shape == (12, 3) and np.array_equal(b3[:6], [1.0, 2.0, 3.0] * 2)


def test_intersect_bounds_kernel_is_exact_and_keeps_nan():
    rng = np.random.default_rng(1)
    for _ in range(50):
        lo, hi = np.sort(rng.normal(size=(2, 9)), axis=0)
        lower, upper = rng.normal(size=(2, 9))
        lower[0], upper[1], lo[2] = -np.inf, np.inf, np.nan
        got = [(lo.copy(), hi.copy()) for _ in range(2)]
        c1 = intersect_bounds(*got[0], lower, upper)
        c2 = reference(intersect_bounds)(*got[1], lower, upper)
        # the NumPy formula of the docstring
        a, bb = np.maximum(lower, lo), np.minimum(upper, hi)
        hi_ = np.maximum(bb, lo)
        lo_ = np.minimum(a, hi_)
        for lo_k, hi_k in got:
            np.testing.assert_array_equal(lo_k, lo_)
            np.testing.assert_array_equal(hi_k, hi_)
        assert c1 == c2 == bool((a > bb).any())


def test_copy_bounds_copies_both_ends():
    lo, hi = np.array([-1.0, -np.inf, np.nan]), np.array([1.0, 2.0, np.inf])
    for fn in (copy_bounds, reference(copy_bounds)):
        lb, ub = np.zeros(3), np.zeros(3)
        fn(lb, ub, lo, hi)
        np.testing.assert_array_equal(lb, lo)
        np.testing.assert_array_equal(ub, hi)


def test_clip_and_check_reports_the_activity_of_bounds_and_rows():
    lb, ub = np.full(4, -1.0), np.full(4, 1.0)
    C, cu = np.array([[1.0, 1.0, 0.0, 0.0], [0.0, 0.0, 0.0, 0.0]]), np.array([0.5, np.inf])
    moving = np.arange(4)
    for fn in (clip_and_check, reference(clip_and_check)):
        x = np.array([0.1, 0.2, 0.0, 1.5])  # the last one clipped onto its bound
        assert fn(x, lb, ub, C, cu, 2, moving, 1e-7) == 1 and x[3] == 1.0
        x = np.array([0.25, 0.25, 0.0, 0.0])  # on the row
        assert fn(x, lb, ub, C, cu, 2, moving, 1e-7) == 2
        assert fn(x, lb, ub, C, cu, 0, moving, 1e-7) == 0  # no real rows
        x = np.array([0.25, 0.25, -1.0, 0.0])
        assert fn(x, lb, ub, C, cu, 1, moving, 1e-7) == 3
        assert fn(x, lb, ub, C, cu, 1, np.array([0, 1, 3]), 1e-7) == 2  # variable 2 is not a moving one
        x = np.array([0.0, np.nan, 0.0, 5.0])
        assert fn(x, lb, ub, C, cu, 1, moving, 1e-7) == -1 and x[3] == 5.0  # not finite: untouched


def test_unrealised_matches_its_reference():
    rng = np.random.default_rng(2)
    A, b, x = rng.normal(size=(6, 8)), rng.normal(size=6), rng.normal(size=8)
    want = min(1.0, np.linalg.norm(A[:4] @ x - b[:4]) / np.linalg.norm(b[:4]))
    for fn in (unrealised, reference(unrealised)):
        assert fn(A, b, 4, x) == pytest.approx(want, rel=TOL)
        assert fn(A, np.zeros(6), 6, x) == 0.0
        assert fn(A, b, 6, np.linalg.lstsq(A, b, rcond=None)[0]) == pytest.approx(0.0, abs=1e-12)


@pytest.mark.parametrize("rank", [0, 2, 3, 6])
def test_null_space_kernel_spans_the_null_space(rank):
    rng = np.random.default_rng(3 + rank)
    n = 8
    A = np.zeros((6, n))
    if rank:
        A[:rank] = rng.normal(size=(rank, n))
    A[rank:] = 0.0 if rank == 0 else rng.normal(size=(6 - rank, rank)) @ A[:rank]  # dependent rows
    for fn in (null_space_into, reference(null_space_into)):
        N = np.full((n, n), np.nan)
        r = fn(A, 6, 1e-9, N, np.zeros((n, 6)))
        assert r == n - rank
        B = N[:, :r]
        np.testing.assert_allclose(B.T @ B, np.eye(r), atol=1e-12)
        np.testing.assert_allclose(A @ B, 0.0, atol=1e-12)
        # the same subspace as the SVD's (the projector does not depend on the basis)
        _, s, Vt = np.linalg.svd(A)
        V0 = Vt[int(np.count_nonzero(s > 1e-9 * s[0])) if s[0] > 0 else 0:].T
        np.testing.assert_allclose(B @ B.T, V0 @ V0.T, atol=1e-12)
    N = np.zeros((n, n))
    assert null_space_into(A, 0, 1e-9, N, np.zeros((n, 0))) == n and np.array_equal(N, np.eye(n))


@pytest.mark.parametrize("small", [1e-6, 1e-8, 1e-11, 0.0])
def test_null_space_rank_follows_the_singular_values(small):
    """A direction of singular value ``small`` (relative) counts above 1e-9 s_max and not below it, as the SVD's
    rule: the pivoted QR's diagonal reveals the rank."""
    rng = np.random.default_rng(11)
    U = np.linalg.qr(rng.normal(size=(6, 6)))[0]
    V = np.linalg.qr(rng.normal(size=(8, 8)))[0]
    s = np.array([2.0, 1.0, 0.5, small, 0.0, 0.0])
    A = U @ np.diag(s) @ V[:6]
    want = 8 - int(np.count_nonzero(s > 1e-9 * s[0]))
    for fn in (null_space_into, reference(null_space_into)):
        N = np.zeros((8, 8))
        assert fn(A, 6, 1e-9, N, np.zeros((8, 6))) == want


def test_restrict_and_step_kernels_match_numpy():
    rng = np.random.default_rng(5)
    n = 8
    A1, A2 = rng.normal(size=(3, n)), rng.normal(size=(2, n))
    for fn_r, fn_s in ((restrict_into, step_into), (reference(restrict_into), reference(step_into))):
        N = np.zeros((n, n))
        r = null_space_into(A1, 3, 1e-9, N, np.zeros((n, 3)))
        r2 = fn_r(N, r, A2, 2, 1e-9, np.zeros((2, n)), np.zeros((n, n)), np.zeros((n, n)), np.zeros((n, 2)))
        assert r2 == 3
        B = N[:, :r2]
        np.testing.assert_allclose(B.T @ B, np.eye(r2), atol=1e-12)
        np.testing.assert_allclose(np.vstack([A1, A2]) @ B, 0.0, atol=1e-12)
        x, z = rng.normal(size=n), rng.normal(size=r2)
        want = x + B @ z
        fn_s(x, N, z)
        _close(x, want, 10.0)


def test_lower_level_kernel_matches_its_formula():
    rng = np.random.default_rng(6)
    n, m, k, r = 8, 6, 4, 5
    W = rng.normal(size=(n, n))
    H, f, x0 = W.T @ W, rng.normal(size=n), rng.normal(size=n)
    N = np.linalg.qr(rng.normal(size=(n, n)))[0]
    lb, ub = -np.abs(rng.normal(size=n)) - 1, np.abs(rng.normal(size=n)) + 1
    lb[0] = -np.inf
    C, cl, cu = rng.normal(size=(m, n)), np.full(m, -np.inf), rng.normal(size=m)
    out = []
    for fn in (lower_level_into, reference(lower_level_into)):
        bufs = (np.zeros((n, n)), np.zeros((r, r)), np.zeros(r), np.full((n + m, r), 7.0), np.zeros(n + m),
                np.zeros(n + m))
        fn(H, f, x0, N, r, lb, ub, C, cl, cu, k, 1e-9, *bufs)
        out.append(bufs)
    B = N[:, :r]
    want = (B.T @ H @ B, B.T @ (H @ x0 + f), np.vstack([B, C[:k] @ B]),
            np.concatenate([lb - x0, cl[:k] - C[:k] @ x0]) - 1e-9, np.concatenate([ub - x0, cu[:k] - C[:k] @ x0]) + 1e-9)
    for bufs in out:
        _close(bufs[1], want[0], 100.0)
        _close(bufs[2], want[1], 100.0)
        _close(bufs[3][:n + k], want[2], 10.0)
        _close(bufs[4][:n + k], want[3], 10.0)
        _close(bufs[5][:n + k], want[4], 10.0)
        assert np.array_equal(bufs[3][n + k:], np.zeros((m - k, r)))  # the padding: 0 z <= inf
        assert np.all(bufs[4][n + k:] == -np.inf) and np.all(bufs[5][n + k:] == np.inf)


def _kkt_lexicographic(A1, x0, A2, b2, reg):
    """Level 2 solved independently: min ||A2 x - b2||^2 + x' reg x s.t. A1 x = A1 x0 (no inequality active), by
    its KKT system."""
    n = A1.shape[1]
    K = np.block([[2 * (A2.T @ A2 + reg), A1.T], [A1, np.zeros((A1.shape[0], A1.shape[0]))]])
    rhs = np.concatenate([2 * A2.T @ b2, A1 @ x0])
    return np.linalg.lstsq(K, rhs, rcond=None)[0][:n]


def test_lower_levels_solve_the_lexicographic_problem():
    """The fused lower level against the KKT solution of the same problem (constraints not active), and with a
    bound that is active: the bound holds and the level-1 velocity is kept."""
    rng = np.random.default_rng(7)
    n, m = 8, 4
    lower = LowerLevels(n, m)
    backend = DaqpDirect()
    reg = 1e-6 * np.eye(n)
    for trial in range(20):
        A1 = np.zeros((6, n))
        A1[:3] = rng.normal(size=(3, n))
        A2, b2 = rng.normal(size=(5, n)), rng.normal(size=5)
        x0 = 0.1 * rng.normal(size=n)
        C = np.zeros((m, n))
        C[:2] = rng.normal(size=(2, n))
        cu = np.concatenate([C[:2] @ x0 + 1e3, np.full(2, np.inf)])
        wide = np.full(n, 1e3)  # no bound or row active at the optimum
        tight = wide.copy()
        tight[trial % n] = abs(x0[trial % n]) + 1e-3  # a bound the level-2 optimum may run into
        for ub in (wide, tight):
            hard = QPData(np.eye(n), np.zeros(n), -ub, ub, C, np.full(m, -np.inf), cu)
            x, failed = lower.solve(x0, (A1, 6), [(A2, b2, 5)], reg, hard, 2, backend)
            assert failed == 0
            np.testing.assert_allclose(A1 @ x, A1 @ x0, atol=1e-9)
            assert np.all(x <= ub + 2e-9) and np.all(x >= -ub - 2e-9)
            if ub is wide:
                np.testing.assert_allclose(x, _kkt_lexicographic(A1[:3], x0, A2, b2, reg), atol=1e-7)


@pytest.mark.parametrize("robot_name", ["youbot", "hsr"])
def test_the_warm_up_tick_leaves_nothing_behind(robots, robot_name):
    """The first reset's warm-up tick (the kernels loaded before the run) changes no command or status of the run
    that follows: the same ticks with the warm-up skipped."""
    robot = robots[robot_name]
    data = yaml.safe_load(default_config_path(robot_name).read_text())
    warm, cold = qp_from_mapping(data, robot), qp_from_mapping(data, robot)
    cold._warmed = True  # as if it had warmed up already: its first reset skips the warm-up
    rng = np.random.default_rng(8)
    q0 = robot.random_configuration(rng, margin=0.2)
    angles = robot.scanner.angles()
    outs = []
    for res in (warm, cold):
        res.reset(q0)
        q = q0.copy()
        qd = np.zeros(robot.nv)
        rng_run = np.random.default_rng(9)
        run = []
        for k in range(40):
            x, R = robot.frame_pose(q)
            ranges = 0.6 + 0.3 * rng_run.random(angles.shape[0])  # a room near the base
            inp = ResolverInput(0.01 * k, 0.01, q.copy(), qd.copy(), np.array([0.1, 0.05, 0.0, 0.0, 0.0, 0.1]),
                                x, R, scan_angles=angles, scan_ranges=ranges, scan_time=0.01 * k)
            out = res.solve(inp)
            run.append((out.qd.copy(), int(out.status), out.reason))
            qd = out.qd
            q = q + 0.01 * qd  # base velocity in world axes, as the public layout is
        outs.append(run)
    for (qa, sa, ra), (qb, sb, rb) in zip(*outs):
        np.testing.assert_allclose(qa, qb, rtol=0, atol=1e-12)
        assert (sa, ra) == (sb, rb)
    assert any(np.abs(qa).max() > 1e-3 for qa, _, _ in outs[0])  # the runs did move


def test_the_tasks_of_a_level_write_into_its_stacked_rows(robots):
    """The lower level's tasks (Task.bind_rows) write straight into the level's buffer: their rows are views of it,
    and the commands equal those of a resolver that copies the rows each tick."""
    robot = robots["youbot"]
    data = yaml.safe_load(default_config_path("youbot").read_text())
    bound, copied = qp_from_mapping(data, robot), qp_from_mapping(data, robot)
    A, b, rows, views = bound._bound[1]
    assert rows == sum(t._A.shape[0] for t in bound.levels[1]) and len(views) == len(bound.levels[1])
    for t, v in zip(bound.levels[1], views):
        assert t._A is v and np.shares_memory(t._A, A) and np.shares_memory(t._b, b)
    copied._bound = [None] * len(copied.levels)  # the copy path
    rng = np.random.default_rng(13)
    angles = robot.scanner.angles()
    for res in (bound, copied):
        res.reset(robot.neutral())
    for _ in range(30):
        q = robot.random_configuration(rng, margin=0.2)
        x, R = robot.frame_pose(q)
        ranges = 0.6 + 0.3 * rng.random(angles.shape[0])
        outs = []
        for res in (bound, copied):
            inp = ResolverInput(0.0, 0.01, q.copy(), np.zeros(robot.nv), np.array([0.1, -0.05, 0.02, 0, 0, 0]), x, R,
                                scan_angles=angles, scan_ranges=ranges, scan_time=0.0)
            res.reset(q)
            outs.append(res.solve(inp))
        np.testing.assert_allclose(outs[0].qd, outs[1].qd, rtol=0, atol=1e-12)
        assert (outs[0].status, outs[0].reason) == (outs[1].status, outs[1].reason)


def test_assemble_level_is_gram_and_the_bounds_by_precedence():
    """assemble_level = gram + copy_bounds of the first bound + intersect_bounds of each next one (their own tests
    above), the conflict of any of them; no bound: (-inf, +inf)."""
    rng = np.random.default_rng(21)
    A, b = rng.normal(size=(6, 5)), rng.normal(size=6)
    reg = 1e-3 * np.eye(5)
    for nb in (0, 1, 2, 3):
        bstack = np.sort(rng.normal(size=(max(nb, 1), 2, 5)), axis=1)
        if nb >= 2:
            bstack[1, 0, 0], bstack[1, 1, 0] = 5.0, 6.0  # does not meet the first: a conflict
        for fn in (assemble_level, reference(assemble_level)):
            H, f, lb, ub = np.zeros((5, 5)), np.zeros(5), np.zeros(5), np.zeros(5)
            conflict = fn(A, b, 6, reg, H, f, bstack, nb, lb, ub)
            Hw, fw = np.zeros((5, 5)), np.zeros(5)
            gram(A, b, 6, reg, Hw, fw)
            _close(H, Hw, 10.0)
            _close(f, fw, 10.0)
            lw, uw = np.full(5, -np.inf), np.full(5, np.inf)
            want = False
            if nb:
                copy_bounds(lw, uw, bstack[0, 0], bstack[0, 1])
                for j in range(1, nb):
                    want |= intersect_bounds(lw, uw, bstack[j, 0], bstack[j, 1])
            np.testing.assert_array_equal(lb, lw)
            np.testing.assert_array_equal(ub, uw)
            assert conflict == want == (nb >= 2)


def test_put_rows_copies_a_block_and_refuses_a_wrong_shape():
    rng = np.random.default_rng(22)
    for fn in (put_rows, reference(put_rows)):
        C, cu = np.zeros((6, 4)), np.full(6, np.inf)
        G, h = rng.normal(size=(3, 4)), rng.normal(size=3)
        assert fn(C, cu, 2, G, h) == 5
        np.testing.assert_array_equal(C[2:5], G)
        np.testing.assert_array_equal(cu[2:5], h)
        assert not C[:2].any() and not C[5:].any() and np.isinf(cu[[0, 1, 5]]).all()
        assert fn(C, cu, 4, G, h) == -1  # does not fit below row 4
        assert fn(C, cu, 0, G[:, :3], h) == -1  # too few columns
        assert fn(C, cu, 0, G, h[:2]) == -1  # G and h disagree
        np.testing.assert_array_equal(C[2:5], G)  # nothing written by the refused calls
        assert fn(C, cu, 6, G[:0], h[:0]) == 6  # no rows


def test_a_row_constraint_of_the_wrong_shape_is_named(robots):
    """A row constraint whose G has the wrong number of columns, or one that says it wrote more rows than its
    max_rows: the tick's assembly raises an error that names the constraint (the control loop's guard turns it into
    a stop), and a good tick after it assembles."""
    from wbqp.control.qp.resolver import QPResolver
    from wbqp.tasks.base import RowConstraint

    robot = robots["youbot"]
    data = yaml.safe_load(default_config_path("youbot").read_text())
    res = qp_from_mapping(data, robot)

    class Bad(RowConstraint):
        kind = ""
        name, max_rows, cols, wide, rows = "bad_rows", 2, 0, False, 0

        def inequality(self, ctx):
            return np.zeros((1, res.n + int(self.wide))), np.zeros(1)

    class Liar(Bad):
        name = "lying_rows"

        def rows_into(self, ctx, G, h):
            return self.rows

    q = robot.neutral()
    x, R = robot.frame_pose(q)
    inp = ResolverInput(0.0, 0.01, q, np.zeros(robot.nv), np.zeros(6), x, R, obstacle_points=np.zeros((0, 2)))
    for term, bad in ((Bad(), "wide"), (Liar(), "rows")):
        qp = QPResolver(robot, res.tasks, res.bounds, [term])
        setattr(term, bad, 1 if bad == "wide" else 3)
        with pytest.raises(ValueError, match=term.name):
            qp.build(inp)
        setattr(term, bad, 0 if bad == "wide" else 2)
        assert qp.build(inp).rows == (1 if bad == "wide" else 2)


def test_rows_written_into_the_qp_equal_the_rows_copied(robots):
    """The row constraints that write their rows straight into the QP's (rows_into: the base velocity rows, the base
    damper) give the commands and rows of a resolver that copies the rows inequality() returns, over random states
    with a scan and with obstacle points given without ranges (the damper's two paths)."""
    robot = robots["youbot"]
    data = yaml.safe_load(default_config_path("youbot").read_text())
    direct, copied = qp_from_mapping(data, robot), qp_from_mapping(data, robot)
    assert sum(into is not None for into in direct._into) >= 2
    copied._into = [None] * len(copied.rows)
    rng = np.random.default_rng(24)
    angles = robot.scanner.angles()
    states = [(robot.random_configuration(rng, margin=0.05), rng.uniform(-0.8, 0.8, (12, 2)),
               0.4 + 0.5 * rng.random(angles.shape[0])) for _ in range(40)]

    def make(k, qd):
        q, pts, ranges = states[k]
        x, R = robot.frame_pose(q)
        scan = {"obstacle_points": q[:2] + pts} if k % 2 else {"scan_angles": angles, "scan_ranges": ranges,
                                                               "scan_time": 0.01 * k}
        return ResolverInput(0.0, 0.01, q.copy(), qd.copy(), np.array([0.3, -0.2, 0.1, 0, 0, 0.4]), x, R, **scan)

    def same_rows():
        np.testing.assert_allclose(direct.last_qp.C, copied.last_qp.C, rtol=0, atol=1e-15)
        np.testing.assert_allclose(direct.last_qp.cu, copied.last_qp.cu, rtol=0, atol=1e-15)

    _same_ticks(direct, copied, robot.neutral(), len(states), make, same_rows)


def test_the_bound_constraints_write_into_the_resolvers_stack(robots):
    """Every shipped bound constraint takes over its views of the resolver's bound stack (Term.bind_bounds); the
    commands and bounds equal those of a resolver whose bounds are copied into the stack each tick (returned arrays
    that are not the views), over random states."""
    robot = robots["youbot"]
    data = yaml.safe_load(default_config_path("youbot").read_text())
    bound, copied = qp_from_mapping(data, robot), qp_from_mapping(data, robot)
    assert bound.bounds
    ctx = TickContext(robot, ResolverInput(0.0, 0.01, robot.neutral(), np.zeros(robot.nv), np.zeros(6), np.zeros(3),
                                           np.eye(3)))
    for bc, (lo, hi) in zip(bound.bounds, bound._bviews):
        assert bc._lo is lo and bc._hi is hi and np.shares_memory(lo, bound._bstack)
        got = bc.bounds(ctx)  # the pair it returns is the views (renewed by bind_bounds), not its old buffers
        assert got[0] is lo and got[1] is hi
    for bc in copied.bounds:  # each returns fresh copies of its bounds: the copy path
        own = bc.bounds
        bc.bounds = lambda ctx, own=own: tuple(np.array(a) for a in own(ctx))
    rng = np.random.default_rng(23)
    angles = robot.scanner.angles()
    states = [(robot.random_configuration(rng, margin=0.05), 0.6 + 0.3 * rng.random(angles.shape[0]))
              for _ in range(30)]

    def make(k, qd):
        q, ranges = states[k]
        x, R = robot.frame_pose(q)
        return ResolverInput(0.0, 0.01, q.copy(), qd.copy(), np.array([0.3, -0.2, 0.1, 0, 0, 0.4]), x, R,
                             scan_angles=angles, scan_ranges=ranges, scan_time=0.0)

    def same_bounds():  # a copy, a min or a max of the same numbers: equal by construction
        np.testing.assert_array_equal(bound._lb, copied._lb)
        np.testing.assert_array_equal(bound._ub, copied._ub)

    _same_ticks(bound, copied, robot.neutral(), len(states), make, same_bounds)


def test_bind_bounds_refuses_a_constraint_without_its_buffers():
    from wbqp.tasks.base import BoundConstraint

    class Fixed(BoundConstraint):
        kind = ""

        def bounds(self, ctx):
            return np.full(3, -1.0), np.full(3, 1.0)

    lo, hi = np.zeros(3), np.zeros(3)
    assert not Fixed().bind_bounds(lo, hi) and not lo.any() and not hi.any()
    c = Fixed()
    c._lo, c._hi = np.full(2, -1.0), np.full(2, 1.0)
    assert not c.bind_bounds(lo, hi) and c._lo.shape == (2,)  # another shape: left as it is


def test_the_common_tick_finishes_as_the_general_path(robots):
    """_finish's common tick (one level, the QP solved, no Levenberg-Marquardt term) gives the command, status,
    reason and info of the general path, over random states that reach the bounds, the rows and a limits conflict
    (a joint outside its limits)."""
    robot = robots["youbot"]
    data = {"damping": 1e-3, "tasks": [{"type": "frame", "Wx": [1, 1, 1, 0.1, 0.1, 0.1]}],
            "constraints": {"velocity": {"scale": 1.0}, "joint_position": {"gain": 0.5},
                            "base_obstacles": {"d_s": 0.05, "d_i": 0.6, "xi": 0.3, "sectors": 8, "decay": 0.0}}}
    fast, general = qp_from_mapping(data, robot), qp_from_mapping(data, robot)
    assert fast._single
    general._single = False  # one level all the same: the general path
    rng = np.random.default_rng(25)
    angles = robot.scanner.angles()
    states = []
    for trial in range(60):
        q = robot.random_configuration(rng, margin=0.0)
        if trial % 4 == 0:
            q[4] = robot.q_upper[4] + 0.05  # outside its limit: the bounds conflict
        states.append((q, 0.3 + 0.6 * rng.random(angles.shape[0]), rng.normal(scale=0.5, size=6)))

    def make(k, qd):
        q, ranges, twist = states[k]
        x, R = robot.frame_pose(q)
        return ResolverInput(0.01 * k, 0.01, q.copy(), np.zeros(robot.nv), twist.copy(), x, R, scan_angles=angles,
                             scan_ranges=ranges, scan_time=0.01 * k)

    reasons = _same_ticks(fast, general, robot.neutral(), len(states), make)
    assert any("conflict" in r for r in reasons) and any("row active" in r for r in reasons) and "" in reasons
