"""Obstacle coupling terms keep a rolled path out of a sphere placed on the demo path (static and moving)."""

import numpy as np
import pytest

from wbqp.dmp import DiscreteDMP, DynamicPotentialField, Obstacle, StaticPotentialField, SteeringAngle
from wbqp.dmp.coupling import CouplingTerm

S = np.linspace(0.0, 1.0, 100)
MJ = 10 * S**3 - 15 * S**4 + 6 * S**5
RADIUS = 0.06


@pytest.fixture(scope="module")
def arc():
    """A DMP of a planar arc (z = 0) and its uncoupled rollout."""
    demo = np.stack((MJ, 0.3 * np.sin(np.pi * MJ), 0 * MJ), axis=1)
    dmp = DiscreteDMP(n_bfs=50, dt=0.002, formulation="robust").fit(demo, dt=0.01)
    return dmp, dmp.rollout(duration=1.5)


def spheres(free):
    """Spheres that the uncoupled path passes through: static on the path, and moving across it (along y and
    along x) so as to sit on the path when the DMP gets there."""
    k = int(np.argmin(np.abs(free.y[:, 0] - 0.5)))
    tc, pc = free.t[k], free.y[k]
    out = {"static": Obstacle(pc, RADIUS)}
    for name, v in {"moving_y": [0.0, -0.3, 0.0], "moving_x": [0.2, 0.0, 0.0]}.items():
        out[name] = Obstacle(pc - np.asarray(v) * tc, RADIUS, velocity=v)
    return out


def clearance(roll, obs):
    """Smallest distance from the path to the sphere's centre at the same times."""
    centres = obs.centre[None, :] + roll.t[:, None] * obs.velocity[None, :]
    return float(np.linalg.norm(roll.y - centres, axis=1).min())


TERMS = {
    "static_field": lambda obs: StaticPotentialField([obs], eta=0.05, p0=0.1),
    "dynamic_field": lambda obs: DynamicPotentialField([obs], lam=2.0, beta=2.0),
    "steering_angle": lambda obs: SteeringAngle([obs], gamma=5000.0, beta=20.0 / np.pi),
}


@pytest.mark.parametrize("case", ["static", "moving_y", "moving_x"])
@pytest.mark.parametrize("term", sorted(TERMS))
def test_coupling_keeps_path_out_of_sphere(arc, term, case):
    dmp, free = arc
    obs = spheres(free)[case]
    assert clearance(free, obs) < 0.2 * RADIUS  # without coupling the path goes through the sphere
    coupling = TERMS[term](obs)
    assert isinstance(coupling, CouplingTerm)
    roll = dmp.rollout(duration=1.5, couplings=[coupling])
    assert clearance(roll, obs) >= RADIUS
    assert np.abs(roll.y[-1] - free.y[-1]).max() < 0.03  # and it still gets to the goal


def test_online_step_with_coupling_matches_rollout(arc):
    dmp, free = arc
    obs = spheres(free)["moving_y"]
    term = StaticPotentialField([obs], eta=0.05, p0=0.1)
    roll = dmp.rollout(couplings=[term])
    dmp.reset()
    ys = np.array([dmp.step(couplings=[term])[0] for _ in range(roll.t.size)])
    np.testing.assert_allclose(ys, roll.y, rtol=0, atol=1e-12)  # online time is a running sum of dt


@pytest.mark.parametrize("field", [StaticPotentialField, DynamicPotentialField])
def test_fields_are_minus_the_gradient_of_their_potential(field):
    obs = Obstacle([0.1, 0.2, 0.0], 0.03, velocity=[0.05, 0.0, 0.0])
    term = field([obs], **({"eta": 0.3, "p0": 0.2} if field is StaticPotentialField else {"lam": 1.5, "beta": 2.0}))
    rng = np.random.default_rng(3)
    for _ in range(10):
        y = obs.centre + rng.uniform(-0.12, 0.12, 3)
        yd = -(y - obs.centre) + rng.normal(0, 0.05, 3)
        h = 1e-7
        grad = np.array([(term.potential(0.0, y + h * e, yd) - term.potential(0.0, y - h * e, yd)) / (2 * h)
                         for e in np.eye(3)])
        np.testing.assert_allclose(term.acceleration(0.0, y, yd), -grad, rtol=1e-5, atol=1e-6)


def test_steering_turns_velocity_away_from_the_obstacle():
    obs = Obstacle([1.0, 0.05, 0.0])
    a = SteeringAngle([obs]).acceleration(0.0, np.zeros(3), np.array([1.0, 0.0, 0.0]))
    assert a[1] < 0 and abs(a[0]) < 1e-12  # perpendicular to v, away from the obstacle's side
    a2 = SteeringAngle([Obstacle([1.0, 0.05])]).acceleration(0.0, np.zeros(2), np.array([1.0, 0.0]))
    np.testing.assert_allclose(a2, a[:2])


def test_exact_integrator_with_coupling(arc):
    dmp, free = arc
    exact = DiscreteDMP(n_bfs=50, dt=0.01, formulation="robust", integrator="exact")
    exact.set_parameters(dmp.weights, dmp.y0, dmp.goal)
    obs = spheres(free)["moving_y"]
    roll = exact.rollout(duration=1.5, couplings=[StaticPotentialField([obs], eta=0.05, p0=0.1)])
    assert clearance(roll, obs) >= RADIUS
    assert clearance(exact.rollout(duration=1.5), obs) < 0.2 * RADIUS
