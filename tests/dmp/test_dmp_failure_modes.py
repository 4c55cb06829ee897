"""SPEC 2.1's documented failure modes of the classic form, and the robust form (with exact integration) fixing
them: no take-off when g == y0, mirroring when g - y0 flips sign, oscillation at large tau."""

import numpy as np
import pytest

from wbqp.dmp import DiscreteDMP


def test_classic_cannot_take_off_when_demo_goal_equals_start(reach_demo):
    dmp = DiscreteDMP(n_bfs=50, dt=0.01).fit(reach_demo, dt=0.01)
    assert dmp.goal[2] == pytest.approx(0.11 + 1e-4)
    z = dmp.rollout(goal=[0.75, 0.3, 0.21]).y[:, 2]
    assert np.abs(z - 0.11).max() < 0.02  # asked to go 0.1 m up, z stays near its start


def test_robust_takes_off_when_demo_goal_equals_start(reach_demo):
    for integrator in ("euler", "exact"):
        dmp = DiscreteDMP(n_bfs=50, dt=0.01, formulation="robust", integrator=integrator).fit(reach_demo, dt=0.01)
        assert dmp.goal[2] == 0.11
        end = dmp.rollout(goal=[0.75, 0.3, 0.21]).y[-1]
        assert np.abs(end - [0.75, 0.3, 0.21]).max() < 0.005


def test_classic_mirrors_when_the_goal_offset_flips_sign(parabola_demo):
    dmp = DiscreteDMP(n_bfs=50, dt=0.01).fit(parabola_demo, dt=0.01)
    x0 = parabola_demo[0, 0]
    own = dmp.rollout().y[:, 0] - x0
    flipped = dmp.rollout(goal=[x0 - 0.024, 0.023, 0.074]).y[:, 0] - x0
    assert own.max() > 0.09
    np.testing.assert_allclose(flipped, -own, atol=1e-9)  # the outward bulge becomes an inward one


def test_robust_keeps_the_shape_when_the_goal_offset_flips_sign(parabola_demo):
    dmp = DiscreteDMP(n_bfs=50, dt=0.01, formulation="robust").fit(parabola_demo, dt=0.01)
    x0 = parabola_demo[0, 0]
    x = dmp.rollout(goal=[x0 - 0.012, 0.023, 0.074]).y[:, 0] - x0
    assert x.max() > 0.07 and x.min() > -0.02


def _sign_changes(v, floor=0.0):
    """Sign changes of ``v``, ignoring values under ``floor`` (drift at rest is no oscillation)."""
    s = np.sign(np.where(np.abs(v) <= floor, 0.0, v))
    s = s[s != 0]
    return int(np.sum(s[1:] != s[:-1]))


def test_classic_oscillates_at_large_tau(line_demo):
    dmp = DiscreteDMP(n_bfs=50, dt=0.01).fit(line_demo, dt=0.01)
    roll = dmp.rollout(tau=10.0, duration=2.0)  # the thesis's tau 10, dt 0.01
    assert _sign_changes(roll.yd[:, 0]) >= 5
    assert np.abs(roll.y[:, 0]).max() > 10.0  # a monotone 0 -> 1 motion blows up


def test_exact_integration_does_not_oscillate_at_large_tau(line_demo):
    for formulation in ("classic", "robust"):
        dmp = DiscreteDMP(n_bfs=50, dt=0.01, formulation=formulation, integrator="exact").fit(line_demo, dt=0.01)
        roll = dmp.rollout(tau=10.0, duration=2.0)
        assert _sign_changes(roll.yd[:, 0], floor=0.01 * np.abs(roll.yd[:, 0]).max()) <= 1
        assert roll.y[:, 0].max() < 1.02
        assert abs(roll.y[-1, 0] - 1.0) < 0.01


def test_euler_stability_limit(line_demo):
    dmp = DiscreteDMP(n_bfs=50, dt=0.01).fit(line_demo, dt=0.01)
    limit = dmp.max_stable_dt(tau=10.0)
    assert limit == pytest.approx(4 * (np.sqrt(2) - 1) / 25 / 10)
    inside = dmp.rollout(tau=10.0, dt=0.97 * limit, duration=3.0).y[:, 0]
    outside = dmp.rollout(tau=10.0, dt=1.03 * limit, duration=3.0).y[:, 0]
    assert abs(inside[-1] - 1.0) < 0.05
    assert np.abs(outside[-20:]).max() > np.abs(outside[:20]).max()  # grows without bound


def test_classic_scales_the_shape_wildly_for_a_far_goal_robust_does_not():
    s = np.linspace(0.0, 1.0, 100)
    mj = 10 * s**3 - 15 * s**4 + 6 * s**5
    demo = np.stack((mj, 0.01 * mj + 0.1 * np.sin(np.pi * mj) ** 2), axis=1)  # y: +1 cm net, a 10 cm bump
    for formulation, low, high in (("classic", 1.5, 3.0), ("robust", 0.05, 0.4)):
        dmp = DiscreteDMP(n_bfs=50, dt=0.01, formulation=formulation).fit(demo, dt=0.01)
        y = dmp.rollout(goal=[1.0, 0.2], duration=1.5).y[:, 1]
        bump = np.max(y - np.linspace(0.0, 0.2, y.size))
        assert low < bump < high, (formulation, bump)  # classic: 20 x the demo's bump


def test_classic_oscillates_at_large_dt_exact_does_not(line_demo):
    for integrator, bounded in (("euler", False), ("exact", True)):
        dmp = DiscreteDMP(n_bfs=20, dt=0.08, integrator=integrator).fit(line_demo, dt=0.01)
        y = dmp.rollout(duration=3.0).y[:, 0]
        assert (np.abs(y).max() < 1.05) == bounded
