"""WDLS (SPEC 4.1) against its closed form, including rank-deficient Jacobians and lambda = 0."""

from __future__ import annotations

import numpy as np
import pytest

from wbqp.control.baseline.wdls import WDLSSolver, smallest_singular_value, wdls


def _random_case(rng: np.random.Generator, m: int, n: int, rank: int):
    J = rng.standard_normal((m, rank)) @ rng.standard_normal((rank, n))
    Wx = np.diag(rng.uniform(0.2, 2.0, m))
    A = rng.standard_normal((n, n))
    Wq = A @ A.T + n * np.eye(n)  # symmetric positive definite (not only diagonal)
    return J, Wx, Wq, rng.standard_normal(m)


@pytest.mark.parametrize("m,n,rank", [(6, 5, 5), (6, 5, 3), (6, 7, 6), (6, 7, 4), (3, 5, 3), (3, 5, 1)])
@pytest.mark.parametrize("lam", [0.05, 0.3])
def test_wdls_equals_closed_form(m, n, rank, lam):
    rng = np.random.default_rng(m * 100 + n * 10 + rank)
    for _ in range(5):
        J, Wx, Wq, v = _random_case(rng, m, n, rank)
        qd, s = wdls(J, v, Wx, Wq, lam)
        Jt = Wx @ J @ Wq
        closed = Wq @ np.linalg.solve(Jt.T @ Jt + lam**2 * np.eye(n), Jt.T @ (Wx @ v))
        np.testing.assert_allclose(qd, closed, rtol=1e-7, atol=1e-9 * np.linalg.norm(closed))
        np.testing.assert_allclose(s, np.linalg.svd(Jt, compute_uv=False), rtol=1e-12, atol=1e-12)


@pytest.mark.parametrize("m,n,rank", [(6, 5, 5), (6, 5, 2), (6, 8, 6), (3, 5, 2)])
def test_wdls_lambda_zero_is_weighted_pseudo_inverse(m, n, rank):
    rng = np.random.default_rng(7 + rank)
    J, Wx, Wq, v = _random_case(rng, m, n, rank)
    qd, s = wdls(J, v, Wx, Wq, 0.0, eps=1e-9)
    np.testing.assert_allclose(qd, Wq @ np.linalg.pinv(Wx @ J @ Wq, rcond=1e-9) @ Wx @ v, rtol=1e-8, atol=1e-10)
    assert np.count_nonzero(s > 1e-9) == rank


def test_wdls_zero_rows_of_wx_ignore_the_rotation():
    rng = np.random.default_rng(3)
    J = rng.standard_normal((6, 5))
    Wx = np.diag([1.0, 1.0, 1.0, 0.0, 0.0, 0.0])
    v = rng.standard_normal(6)
    v2 = v.copy()
    v2[3:] = 100.0
    a, _ = wdls(J, v, Wx, np.eye(5), 0.01)
    b, _ = wdls(J, v2, Wx, np.eye(5), 0.01)
    np.testing.assert_allclose(a, b, atol=1e-12)
    np.testing.assert_allclose(J[:3] @ a, v[:3], atol=1e-3)


def test_smallest_singular_value_over_the_weighted_rows():
    rng = np.random.default_rng(5)
    J = rng.standard_normal((6, 5))
    Wx = np.diag([1.0, 2.0, 1.0, 0.0, 0.0, 0.0])
    solver = WDLSSolver(Wx, np.eye(5), 0.01)
    s = solver.decompose(J)
    expected = np.linalg.svd((Wx @ J)[:3], compute_uv=False)[-1]
    assert solver.s_min(s) == pytest.approx(expected, rel=1e-12)
    assert smallest_singular_value(np.array([1.0, 0.5]), np.eye(3)) == 0.0  # fewer columns than weighted rows
    qd, _ = solver.solve(J, np.ones(6))
    ref, _ = wdls(J, np.ones(6), Wx, np.eye(5), 0.01)
    np.testing.assert_allclose(qd, ref, atol=1e-13)


def test_kdl_damping_mode_inverts_large_singular_values_exactly_and_damps_small_ones():
    rng = np.random.default_rng(11)
    J, Wx, Wq, v = _random_case(rng, 6, 5, 5)
    qd, s = wdls(J, v, Wx, Wq, 0.1, eps=1e-5, damping="kdl")
    assert s[-1] > 1e-5  # full rank: KDL's wdls is the exact weighted pseudo-inverse, whatever lambda
    np.testing.assert_allclose(qd, Wq @ np.linalg.pinv(Wx @ J @ Wq) @ Wx @ v, rtol=1e-8)
    U, s_, Vt = np.linalg.svd(Wx @ J @ Wq, full_matrices=False)
    s_small = s_.copy()
    s_small[-1] = 1e-7  # one tiny singular value, 5 joints: sigma_min = 0, lambda_s = lambda
    Jt = U @ np.diag(s_small) @ Vt
    qd, s2 = wdls(np.linalg.solve(Wx, Jt) @ np.linalg.inv(Wq), v, Wx, Wq, 0.1, eps=1e-5, damping="kdl")
    gains = np.where(s2 < 1e-5, s2 / (s2**2 + 0.1**2), 1.0 / s2)
    U2, _, Vt2 = np.linalg.svd(Jt, full_matrices=False)
    np.testing.assert_allclose(qd, Wq @ Vt2.T @ (gains * (U2.T @ Wx @ v)), rtol=1e-6, atol=1e-9)
