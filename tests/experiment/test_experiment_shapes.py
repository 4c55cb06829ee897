"""Synthetic demonstrations of the SPEC 7 shapes."""

from __future__ import annotations

import numpy as np
import pytest

from wbqp.errors import InputError
from wbqp.experiment.shapes import SHAPES, ShapeSpec, square_wave_profile, synthesize

P0 = (0.45, -0.116, 0.11)
P1 = (0.394, 0.374, 0.11)


@pytest.mark.parametrize("shape", SHAPES)
def test_every_shape_starts_and_ends_at_its_points_at_rest(shape: str) -> None:
    t, p = synthesize(ShapeSpec(shape, P0, P1, normal=(1.0, 0.0, 0.0), bulge=(0.05, 0.0, 0.0)))
    assert p.shape == (t.size, 3) and t[1] - t[0] == pytest.approx(0.01)
    assert np.allclose(p[0], P0, atol=1e-9) and np.allclose(p[-1], P1, atol=1e-9)
    assert np.linalg.norm(p[1] - p[0]) < 1e-4 and np.linalg.norm(p[-1] - p[-2]) < 1e-4


def test_parabola_bulges_by_b_at_mid_path_and_inverted_the_other_way() -> None:
    spec = {"start": (0.0, 0.0, 0.0), "end": (0.0, 1.0, 0.0), "bulge": (0.0, 0.0, 0.1)}
    _, up = synthesize(ShapeSpec("parabola", **spec))
    _, down = synthesize(ShapeSpec("inverted_parabola", **spec))
    assert up[:, 2].max() == pytest.approx(0.1, rel=1e-3)
    assert down[:, 2].min() == pytest.approx(-0.1, rel=1e-3)


def test_step_travels_along_its_axis_then_steps() -> None:
    _, p = synthesize(ShapeSpec("step", (0.5, -0.137, 0.05), (0.5, 0.172, 0.129), axis=1))
    first = p[: len(p) // 4]
    assert np.ptp(first[:, 2]) < 0.005  # flat before the step
    mid = np.argmin(np.abs(p[:, 1] - (-0.137 + 0.172) / 2))
    assert 0.07 < p[mid, 2] < 0.11  # half-way up at mid-travel


def test_square_wave_has_k_plateaus_of_amplitude_a() -> None:
    s = np.linspace(0, 1, 2001)
    q = square_wave_profile(s, 2.0, 0.15)
    assert q[0] == pytest.approx(0.0) and q[-1] == pytest.approx(0.0, abs=1e-9)
    assert np.isclose(q.max(), 1.0, atol=1e-3) and np.isclose(q.min(), -1.0, atol=1e-3)
    assert np.count_nonzero(np.diff(np.sign(q[5:-5])) != 0) == 3  # 2 periods: 3 interior sign changes


def test_hand_shake_is_seeded_and_has_the_requested_size() -> None:
    spec = ShapeSpec("straight", P0, P1, shake=0.002, seed=3)
    _, a = synthesize(spec)
    _, b = synthesize(spec)
    _, c = synthesize(ShapeSpec("straight", P0, P1, shake=0.002, seed=4))
    _, clean = synthesize(ShapeSpec("straight", P0, P1))
    assert np.array_equal(a, b) and not np.array_equal(a, c)
    assert np.std(a - clean, axis=0) == pytest.approx([0.002] * 3, rel=1e-6)


def test_bad_shape_parameters_raise_input_errors() -> None:
    with pytest.raises(InputError):
        synthesize(ShapeSpec("spiral", P0, P1))
    with pytest.raises(InputError):
        synthesize(ShapeSpec("square_wave", P0, P1, normal=(0.0, 0.0, 0.0)))
    with pytest.raises(InputError):
        synthesize(ShapeSpec("straight", P0, P1, dt=0.0))
