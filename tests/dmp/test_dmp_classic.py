"""The classic form reproduces pydmps 0.2 (the thesis's implementation) and shows its documented failure modes."""

import numpy as np
import pytest

from wbqp.dmp import DiscreteDMP

pydmps = pytest.importorskip("pydmps")

S = np.linspace(0.0, 1.0, 100)
STEP = np.where(S < 0.5, 0.0, 0.5)
DEMOS = {
    "sines": np.array([np.sin(5 * S), S**2, np.cos(3 * S)]),
    "step": np.array([STEP, S]),
    "parabola": np.array([0.522 + 0.015 * S, -0.058 + 0.219 * S, 0.042 + 0.1 * 4 * S * (1 - S)]),
}


def reference(demo, n_bfs, dt, tau, goal=None, y0=None):
    ref = pydmps.DMPs_discrete(n_dmps=demo.shape[0], n_bfs=n_bfs, dt=dt)
    ref.imitate_path(demo.copy())
    if goal is not None:
        ref.goal = np.array(goal, dtype=float)
    if y0 is not None:
        ref.y0 = np.array(y0, dtype=float)
    y, yd, ydd = ref.rollout(tau=tau)
    return ref, y, yd, ydd


@pytest.mark.parametrize(("demo", "n_bfs", "dt", "tau"), [
    ("sines", 10, 0.01, 1.0), ("sines", 50, 0.001, 1.0), ("sines", 500, 0.005, 0.5), ("step", 30, 0.01, 2.0),
    ("step", 2000, 0.01, 1.0), ("step", 2000, 0.05, 1.0), ("sines", 10000, 0.01, 1.0), ("parabola", 50, 0.01, 10.0),
    ("parabola", 100, 0.002, 3.0),
])
def test_matches_pydmps(demo, n_bfs, dt, tau):
    ref, y, yd, ydd = reference(DEMOS[demo], n_bfs, dt, tau)
    dmp = DiscreteDMP(n_bfs=n_bfs, dt=dt).fit(DEMOS[demo].T)
    roll = dmp.rollout(tau=tau)
    np.testing.assert_allclose(dmp.weights, ref.w, rtol=1e-9, atol=1e-9)
    assert np.abs(roll.y - y).max() < 1e-9
    assert np.abs(roll.yd - yd).max() < 1e-7 * max(1.0, np.abs(yd).max())
    np.testing.assert_allclose(roll.ydd, ydd * tau, rtol=1e-7, atol=1e-7 * np.abs(ydd * tau).max())
    assert roll.t[0] == pytest.approx(dt) and roll.t.size == int(int(1.0 / dt) / tau)


def test_matches_pydmps_with_new_start_and_goal():
    demo = DEMOS["parabola"]
    goal, y0 = [0.508, 0.161, 0.044], [0.5, -0.05, 0.05]
    _, y, _, _ = reference(demo, 50, 0.01, 1.0, goal=goal, y0=y0)
    roll = DiscreteDMP(n_bfs=50, dt=0.01).fit(demo.T).rollout(y0=y0, goal=goal)
    assert np.abs(roll.y - y).max() < 1e-9


def test_online_step_matches_pydmps_with_error_coupling():
    demo = DEMOS["sines"]
    ref = pydmps.DMPs_discrete(n_dmps=3, n_bfs=50, dt=0.01)
    ref.imitate_path(demo.copy())
    dmp = DiscreteDMP(n_bfs=50, dt=0.01).fit(demo.T)
    dmp.reset()
    errors = np.where(np.arange(100) % 30 < 10, 0.0, 0.7)
    for e in errors:
        y_ref, _, _ = ref.step(tau=1.5, error=e)
        y, _, _ = dmp.step(tau=1.5, error=e)
        assert np.abs(y - y_ref).max() < 1e-9


def test_step_equals_rollout():
    dmp = DiscreteDMP(n_bfs=100, dt=0.005).fit(DEMOS["sines"].T)
    roll = dmp.rollout(tau=1.3)
    dmp.reset()
    ys = np.array([dmp.step(tau=1.3)[0] for _ in range(roll.t.size)])
    np.testing.assert_allclose(ys, roll.y, rtol=0, atol=1e-12)
