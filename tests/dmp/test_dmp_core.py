"""The banded basis evaluation equals the dense formulas of SPEC 2.1 (inside and outside the centres' range)."""

import numpy as np
import pytest

from wbqp.dmp import core


@pytest.mark.parametrize("n_bfs", [1, 2, 7, 50, 2000])
@pytest.mark.parametrize("alpha_x", [1.0, 4.6])
def test_banded_forcing_equals_dense(n_bfs, alpha_x):
    rng = np.random.default_rng(n_bfs)
    c = core.basis_centres(n_bfs, alpha_x)
    h = core.basis_widths(c, alpha_x)
    np.testing.assert_allclose(h * c, n_bfs**1.5 / alpha_x)
    w = rng.normal(size=(2, n_bfs))
    x = np.concatenate((rng.uniform(0, 1.1, 300), [1.0, c[-1], 0.05, 1e-3, -0.02, -3.0, 4.0]))
    psi = np.exp(-h * (x[:, None] - c) ** 2)
    y0, goal = np.array([0.1, -0.2]), np.array([0.5, 0.3])
    with np.errstate(invalid="ignore"):
        phi = psi @ w.T / psi.sum(axis=1)[:, None]
    ok = psi.sum(axis=1) > 1e-250
    dense = x[:, None] * (goal - y0) * phi
    banded = core.forcing_term(x, w, c, h, y0, goal, "classic", 1.0)
    np.testing.assert_allclose(banded[ok], dense[ok], rtol=1e-10, atol=1e-12)
    assert np.all(banded[psi.max(axis=1) == 0] == 0)  # all activations underflow: f = 0 (SPEC 2.1)
    for k in np.flatnonzero(ok)[::10]:
        np.testing.assert_allclose(core.forcing_at(x[k], w, c, h, y0, goal, "classic", 1.0), dense[k],
                                   rtol=1e-10, atol=1e-12)


@pytest.mark.parametrize(("n_bfs", "dt"), [(1, 0.01), (10, 0.01), (300, 0.002), (10000, 0.05)])
def test_banded_regression_equals_dense(n_bfs, dt):
    c = core.basis_centres(n_bfs, 1.0)
    h = core.basis_widths(c, 1.0)
    x = core.canonical_phase(int(1 / dt), 1.0, 1.0, dt, record_before=True)
    target = np.stack((np.sin(3 * x), x**2), axis=1)
    psi = np.exp(-h * (x[:, None] - c) ** 2)
    with np.errstate(invalid="ignore", divide="ignore"):
        dense = np.nan_to_num(((x[:, None] * target).T @ psi) / ((x**2) @ psi))
    np.testing.assert_allclose(core.fit_weights(x, target, c, h), dense, rtol=1e-9, atol=1e-12)


def test_public_api_is_complete_and_lazy():
    import subprocess
    import sys

    from wbqp import dmp

    assert sorted(dmp.__all__) == sorted(dmp._EXPORTS)
    assert all(getattr(dmp, name) is not None for name in dmp.__all__)
    code = "import sys, wbqp.dmp.cli; print('numpy' in sys.modules, 'scipy' in sys.modules)"
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True).stdout
    assert out.split() == ["False", "False"]
