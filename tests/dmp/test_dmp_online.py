"""Online stepping (goal change, tau change, error coupling), sequencing, and hypothesis properties."""

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from wbqp.dmp import DiscreteDMP, rollout_sequence
from wbqp.errors import InputError

S = np.linspace(0.0, 1.0, 60)
MJ = 10 * S**3 - 15 * S**4 + 6 * S**5
PROPS = settings(max_examples=15, deadline=None, derandomize=True)  # seeded: same examples every run


def random_demo(rng: np.random.Generator, d: int) -> np.ndarray:
    """A demo starting and ending at rest: straight minimum-jerk motion plus random sin^2 bumps."""
    y0 = rng.uniform(-1, 1, d)
    span = rng.uniform(0.2, 1.0, d) * rng.choice([-1.0, 1.0], d)
    bumps = sum(rng.uniform(-0.3, 0.3, d)[None, :] * np.sin(k * np.pi * MJ[:, None]) ** 2 for k in (1, 2))
    return y0 + span * MJ[:, None] + bumps


@PROPS
@given(seed=st.integers(0, 2**32 - 1), formulation=st.sampled_from(["classic", "robust"]))
def test_converges_to_random_goals(seed, formulation):
    rng = np.random.default_rng(seed)
    demo = random_demo(rng, 2)
    dmp = DiscreteDMP(n_bfs=30, dt=0.005, formulation=formulation).fit(demo, dt=0.01)
    span = demo[-1] - demo[0]
    goal = demo[0] + span * rng.uniform(0.5, 2.0, 2) if formulation == "classic" else rng.uniform(-1.5, 1.5, 2)
    roll = dmp.rollout(goal=goal, duration=2.0)
    scale = 1.0 + np.abs(goal - demo[0]).max()
    assert np.abs(roll.y[-1] - goal).max() < 0.01 * scale
    assert np.abs(roll.yd[-1]).max() < 0.05 * scale


@PROPS
@given(seed=st.integers(0, 2**32 - 1), switch=st.floats(0.1, 0.8),
       formulation=st.sampled_from(["classic", "robust"]))
def test_goal_change_mid_motion_converges_without_velocity_jump(seed, switch, formulation):
    rng = np.random.default_rng(seed)
    demo = random_demo(rng, 3)
    dmp = DiscreteDMP(n_bfs=30, dt=0.002, formulation=formulation, goal_alpha=20.0).fit(demo, dt=0.01)
    new_goal = rng.uniform(-1.5, 1.5, 3)
    dmp.reset()
    n = int(2.0 / dmp.dt)
    k_switch = int(switch * n / 2)
    yd = np.empty((n, 3))
    for k in range(n):
        _, yd[k], _ = dmp.step(goal=new_goal if k == k_switch else None)
    np.testing.assert_allclose(dmp.y, new_goal, atol=0.01 * (1 + np.abs(new_goal - demo[0]).max()))
    jump = np.abs(yd[k_switch] - yd[k_switch - 1]).max()
    assert jump < 0.02 * max(np.abs(yd).max(), 1e-3)


def test_goal_change_without_filter_acts_at_once():
    demo = np.stack((MJ, -MJ), axis=1)
    dmp = DiscreteDMP(n_bfs=30, dt=0.01, formulation="robust", goal_alpha=0.0).fit(demo, dt=0.01)
    dmp.reset()
    for _ in range(20):
        dmp.step()
    dmp.step(goal=[2.0, 0.5])
    np.testing.assert_array_equal(dmp.g, [2.0, 0.5])
    for _ in range(200):
        dmp.step()
    np.testing.assert_allclose(dmp.y, [2.0, 0.5], atol=1e-3)


def test_error_coupling_slows_the_phase_and_tau_speeds_it_up():
    dmp = DiscreteDMP(n_bfs=20, dt=0.01).fit(np.stack((MJ, MJ), axis=1), dt=0.01)
    phases = {}
    for key, (tau, error) in {"nominal": (1.0, 0.0), "lagging": (1.0, 1.0), "fast": (2.0, 0.0)}.items():
        dmp.reset()
        for _ in range(30):
            dmp.step(tau=tau, error=error)
        phases[key] = (dmp.x, dmp.y[0])
    assert phases["lagging"][0] > phases["nominal"][0] > phases["fast"][0]
    assert phases["lagging"][1] < phases["nominal"][1] < phases["fast"][1]
    with pytest.raises(InputError):
        dmp.step(error=-0.5)


def test_tau_change_mid_motion_keeps_velocity_continuous():
    """A tau change steps the acceleration, so the velocity change across it is O(dt): it halves with dt."""
    demo = np.stack((MJ, 0.5 * MJ), axis=1)
    jumps = []
    for dt in (0.002, 0.001):
        dmp = DiscreteDMP(n_bfs=30, dt=dt, formulation="robust").fit(demo, dt=0.01)
        dmp.reset()
        k_switch = round(0.4 / dt)
        yd = np.array([dmp.step(tau=1.0 if k < k_switch else 2.0)[1] for k in range(round(1.2 / dt))])
        jumps.append(np.abs(yd[k_switch] - yd[k_switch - 1]).max())
        assert np.abs(dmp.y - [1.0, 0.5]).max() < 0.01
    assert 1.6 < jumps[0] / jumps[1] < 2.4


def test_exact_step_matches_exact_rollout():
    dmp = DiscreteDMP(n_bfs=20, dt=0.02, formulation="robust", integrator="exact").fit(
        np.stack((MJ, MJ**2), axis=1), dt=0.01)
    roll = dmp.rollout(goal=[1.2, 0.3])
    dmp.reset(goal=[1.2, 0.3])
    ys = np.array([dmp.step()[0] for _ in range(roll.t.size)])
    np.testing.assert_allclose(ys, roll.y, atol=1e-7)


def test_exact_integration_does_not_depend_on_dt():
    demo = np.stack((MJ, 0.3 * np.sin(np.pi * MJ) ** 2), axis=1)
    coarse = DiscreteDMP(n_bfs=30, dt=0.05, formulation="robust", integrator="exact").fit(demo, dt=0.01)
    fine = DiscreteDMP(n_bfs=30, dt=0.05, formulation="robust", integrator="exact").fit(demo, dt=0.01)
    a = coarse.rollout(goal=[0.7, 0.1])
    b = fine.rollout(goal=[0.7, 0.1], dt=0.005)
    np.testing.assert_allclose(b.y[9::10], a.y, atol=1e-7)
    euler = DiscreteDMP(n_bfs=30, dt=0.05, formulation="robust").fit(demo, dt=0.01)
    e1, e2 = euler.rollout(goal=[0.7, 0.1]), euler.rollout(goal=[0.7, 0.1], dt=0.005)
    assert np.abs(e2.y[9::10] - e1.y).max() > 1e-3  # Euler does depend on dt


@PROPS
@given(seed=st.integers(0, 2**32 - 1), formulation=st.sampled_from(["classic", "robust"]))
def test_sequencing_has_no_velocity_jump_at_the_junction(seed, formulation):
    rng = np.random.default_rng(seed)
    a = DiscreteDMP(n_bfs=30, dt=0.005, formulation=formulation).fit(random_demo(rng, 2), dt=0.01)
    b = DiscreteDMP(n_bfs=30, dt=0.005, formulation=formulation).fit(random_demo(rng, 2), dt=0.01)
    first = a.rollout(duration=1.0)
    seq = rollout_sequence([a, b], goals=[None, a.goal + (b.goal - b.y0)])
    n = first.t.size
    np.testing.assert_allclose(seq.y[:n], first.y, rtol=0, atol=1e-12)  # the first primitive as rolled alone
    speed = np.abs(seq.yd).max()
    assert np.abs(seq.y[n] - seq.y[n - 1]).max() <= 1.01 * speed * a.dt
    assert np.abs(seq.yd[n] - seq.yd[n - 1]).max() < 0.05 * speed
    assert np.all(np.diff(seq.t) > 0)
