"""world.footprint's own-point kernel (issue 25) against its NumPy formula (own_points) and its Python reference:
points around and inside both robots' footprints (a rectangle and a circle), at several base poses."""

from __future__ import annotations

import numpy as np
import pytest

from wbqp.jit import reference
from wbqp.robots import load_robot
from wbqp.world.footprint import footprint_params, footprint_radius, own_mask, own_points


@pytest.mark.parametrize("name", ["youbot", "hsr"])
def test_own_mask_is_own_points(name):
    fp = load_robot(name).footprint
    rng = np.random.default_rng(3)
    for _ in range(20):
        q = np.r_[rng.uniform(-2, 2, 2), rng.uniform(-np.pi, np.pi), np.zeros(5)]
        pts = q[:2] + rng.uniform(-0.6, 0.6, (300, 2))
        want = own_points(q, pts, fp)
        assert 10 < np.count_nonzero(want) < 290  # both kinds of point
        for fn in (own_mask, reference(own_mask)):
            out = np.ones(320, bool)
            count = fn(q, pts, *footprint_params(fp), footprint_radius(fp), out)
            # the same test (a point within round-off of the edge could fall either side; random ones are not)
            assert count == np.count_nonzero(out[:300])
            np.testing.assert_array_equal(out[:300], want)
    out = np.ones(4, bool)
    assert own_mask(np.zeros(3), np.zeros((0, 2)), *footprint_params(fp), footprint_radius(fp), out) == 0
