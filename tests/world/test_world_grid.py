"""OccupancyGrid: nav2's cell layout and the world <-> cell transforms with the origin's yaw."""

from __future__ import annotations

import math

import numpy as np
import pytest

from wbqp.errors import InputError
from wbqp.world.grid import OccupancyGrid


def test_cell_of_a_point_follows_nav2_layout_with_a_rotated_origin():
    data = np.zeros((4, 6), dtype=np.int8)
    g = OccupancyGrid(data, 0.5, (1.0, 2.0, math.pi / 2))
    # the map's x axis points along world +y, its y axis along world -x: cell (row 1, col 3) has its centre at
    # map (u, v) = (1.75, 0.75), world (1 - 0.75, 2 + 1.75)
    centre = g.cell_centres(np.array([1]), np.array([3]))
    assert np.allclose(centre, [[0.25, 3.75]])
    rows, cols = g.cell_of(centre)
    assert (rows[0], cols[0]) == (1, 3)
    # the lower-left corner of cell (0, 0) is the origin; a point just inside it belongs to cell (0, 0)
    rows, cols = g.cell_of(np.array([[1.0 - 1e-6, 2.0 + 1e-6]]))
    assert (rows[0], cols[0]) == (0, 0)
    assert not g.contains(*g.cell_of(np.array([[1.0 + 1e-6, 2.0]])))[0]


def test_to_map_and_from_map_are_inverse():
    g = OccupancyGrid(np.zeros((3, 3), dtype=np.int8), 0.05, (-1.2, 0.4, 0.7))
    p = np.random.default_rng(0).uniform(-3, 3, (50, 2))
    assert np.allclose(g.from_map(g.to_map(p)), p, atol=1e-12)


def test_equality_and_counts():
    data = np.array([[0, 100, -1], [37, 0, 0]], dtype=np.int8)
    a = OccupancyGrid(data, 0.05, (0.0, 0.0, 0.0))
    assert a == OccupancyGrid(data.copy(), 0.05, (0.0, 0.0, 0.0))
    assert a != OccupancyGrid(data, 0.05, (0.0, 0.0, 0.1))
    assert a.counts() == {"free": 3, "occupied": 1, "partial": 1, "unknown": 1}
    assert np.allclose(a.coverage(), [[0, 1, 0], [0.37, 0, 0]])
    with pytest.raises(ValueError):
        a.data[0, 0] = 5  # read-only: a grid does not change under its distance field


@pytest.mark.parametrize(("data", "resolution", "origin", "words"), [
    (np.zeros((2, 2), dtype=np.int8), 0.0, (0, 0, 0), "resolution > 0"),
    (np.zeros((2, 2), dtype=np.int8), 0.05, (0, math.nan, 0), "3 finite numbers"),
    (np.array([[0, 101]]), 0.05, (0, 0, 0), "-1 or 0..100"),
    (np.array([[0.5]]), 0.05, (0, 0, 0), "integer"),
    (np.zeros((0, 3), dtype=np.int8), 0.05, (0, 0, 0), "2-D array"),
])
def test_bad_grids_are_refused(data, resolution, origin, words):
    with pytest.raises(InputError, match=words):
        OccupancyGrid(data, resolution, origin)
