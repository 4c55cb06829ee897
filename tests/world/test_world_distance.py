"""The map's distance field against the exact distance to the shapes it was rasterised from.

Tolerances (stated per region, as fractions of the resolution ``res``; measured figures in the comments):

* beside straight faces (the nearest surface point on a face, 2 cells or more from its corners, and no other
  shape within 3 cells of as near), outside, up to 0.1 m away: mean error within 0.01 res (no wall is shifted),
  99 % within 0.1 res, all within 0.2 res (measured at 2 cm: mean 0.00, p99 0.05, max 0.16 res);
* beside a round pillar (radius 0.12 m): 99 % within 0.15 res (measured 0.08 res at 2 cm);
* everywhere outside up to 0.1 m, convex corners and the medial axes between two shapes included: within 0.5 res
  (measured 0.36 res at a corner, whose cell holds one straight edge; 0.25 res on a medial axis, where the field is
  the minimum of two distances and bilinear interpolation across the kink under-estimates it).
"""

from __future__ import annotations

import math
from types import SimpleNamespace

import numpy as np
import pytest

from wbqp.jit import reference
from wbqp.world import distance as dist_module
from wbqp.world.distance import DistanceField, edge_offset, lookup_points, nearest_segment, signed_distance
from wbqp.world.grid import OccupancyGrid
from wbqp.world.raster import coverage, rasterise

RECTS = [((0.013, -0.021), (0.37, 0.22), 0.3), ((1.213, 0.9), (0.05, 0.6), 0.0), ((-0.7, -0.6), (0.2, 0.3), -0.8)]
CIRCLES = [((-0.8, 0.9), 0.12)]


def section(rects=RECTS, circles=CIRCLES) -> SimpleNamespace:
    return SimpleNamespace(
        rect_center=np.array([r[0] for r in rects], dtype=float).reshape(-1, 2),
        rect_half=np.array([r[1] for r in rects], dtype=float).reshape(-1, 2),
        rect_yaw=np.array([r[2] for r in rects], dtype=float),
        circ_center=np.array([c[0] for c in circles], dtype=float).reshape(-1, 2),
        circ_radius=np.array([c[1] for c in circles], dtype=float))


def box_distance(p: np.ndarray, centre, half, yaw) -> tuple[np.ndarray, np.ndarray]:
    """Exact signed distance to a rotated box, and whether the nearest point is on a face 2 cells or more from
    its corners (filled by the caller's res via ``face_margin``)."""
    c, s = math.cos(yaw), math.sin(yaw)
    d = p - centre
    u = np.stack([c * d[:, 0] + s * d[:, 1], -s * d[:, 0] + c * d[:, 1]], 1)
    q = np.abs(u) - half
    out = np.hypot(np.maximum(q[:, 0], 0), np.maximum(q[:, 1], 0)) + np.minimum(np.maximum(q[:, 0], q[:, 1]), 0)
    return out, q


def exact(p: np.ndarray, res: float):
    """(signed distance, region) with region 0 face, 1 circle, 2 corner, 3 other (medial axes: module docstring)."""
    best = np.full(len(p), np.inf)
    second = np.full(len(p), np.inf)
    region = np.full(len(p), 3)
    for centre, half, yaw in RECTS:
        d, q = box_distance(p, centre, half, yaw)
        closer = d < best
        second = np.where(closer, best, np.minimum(second, d))
        best = np.where(closer, d, best)
        face = ((q[:, 0] > 0) & (q[:, 1] < -2 * res)) | ((q[:, 1] > 0) & (q[:, 0] < -2 * res))
        corner = (q[:, 0] > -3 * res) & (q[:, 1] > -3 * res) & (np.hypot(np.maximum(q[:, 0], 0),
                                                                        np.maximum(q[:, 1], 0)) < 3 * res)
        region = np.where(closer, np.where(face, 0, np.where(corner, 2, 3)), region)
    for centre, r in CIRCLES:
        d = np.hypot(p[:, 0] - centre[0], p[:, 1] - centre[1]) - r
        closer = d < best
        second = np.where(closer, best, np.minimum(second, d))
        best = np.where(closer, d, best)
        region = np.where(closer, 1, region)
    return best, np.where(second - best < 3 * res, 3, region)


@pytest.mark.parametrize("res", [0.02, 0.05])
def test_the_field_matches_the_exact_distance(res):
    field = DistanceField(rasterise(section(), res))
    p = np.random.default_rng(0).uniform([-1.4, -1.2], [1.7, 1.9], (200_000, 2))
    d_true, region = exact(p, res)
    err = field.distance(p) - d_true
    outside = (d_true > 0.0) & (d_true < 0.1)
    face = outside & (region == 0)
    assert abs(err[face].mean()) <= 0.01 * res
    assert np.percentile(np.abs(err[face]), 99) <= 0.1 * res
    assert np.abs(err[face]).max() <= 0.2 * res
    if res == 0.02:  # a 0.12 m pillar is 2.4 cells of 5 cm: only the fine map resolves it and its corners
        circle = outside & (region == 1)
        assert np.percentile(np.abs(err[circle]), 99) <= 0.15 * res
        assert np.abs(err[outside]).max() <= 0.5 * res


def test_a_coarse_map_does_not_shift_a_wall_off_the_cell_grid():
    # a wall face at x = 0.513, 1.3 mm inside a 5 cm cell: the zero level sits at the face, not at a cell edge
    # (0.5) or centre (0.525)
    field = DistanceField(rasterise(section([((1.013, 0.0), (0.5, 1.0), 0.0)], []), 0.05))
    x = np.linspace(0.3, 0.6, 3001)
    d = field.distance(np.column_stack((x, np.zeros_like(x))))
    crossing = x[np.argmin(np.abs(d))]
    assert abs(crossing - 0.513) < 2e-4
    assert np.allclose(np.diff(d[(x > 0.35) & (x < 0.5)]) / np.diff(x)[0], -1.0, atol=1e-6)  # slope -1 outside


def test_an_occupied_and_free_map_has_its_zero_level_on_the_cell_edges():
    data = np.zeros((10, 10), dtype=np.int8)
    data[3:7, 4:8] = 100
    g = OccupancyGrid(data, 0.1, (0.0, 0.0, 0.0))
    field = DistanceField(g)
    # the block spans x in [0.4, 0.8], y in [0.3, 0.7]
    pts = np.array([[0.4, 0.5], [0.35, 0.5], [0.45, 0.5], [0.6, 0.7], [0.1, 0.5], [0.55, 0.45]])
    assert np.allclose(field.distance(pts), [0.0, 0.05, -0.05, 0.0, 0.3, -0.15], atol=1e-12)


@pytest.mark.parametrize("yaw", [0.0, 0.3, 0.7])
def test_gradient_is_the_outward_normal_beside_faces(yaw):
    # bilinear interpolation of samples that are right to 0.05 res: the gradient is a Jacobian good to a few
    # degrees (measured at 2 cm: at most 3.2 deg, 1.2 deg on average, norm within 4.8 %); exact for an axis-aligned
    # face
    field = DistanceField(rasterise(section([((0.0, 0.0), (0.5, 0.4), yaw)], []), 0.02))
    c, s = math.cos(yaw), math.sin(yaw)
    t = np.linspace(-0.3, 0.3, 601)
    for offset in (0.005, 0.01, 0.04, 0.09):
        # points beside the +x face at distance ``offset``: p = R (0.5 + offset, t)
        local = np.column_stack((np.full_like(t, 0.5 + offset), t))
        p = local @ np.array([[c, s], [-s, c]])
        look = field.lookup(p)
        assert np.abs(look[:, 0] - offset).max() < 0.001
        cos_angle = (look[:, 1] * c + look[:, 2] * s) / np.hypot(look[:, 1], look[:, 2])
        angle = np.degrees(np.arccos(np.clip(cos_angle, -1.0, 1.0)))
        assert angle.max() < 4.0 and angle.mean() < 1.5
        assert np.abs(np.hypot(look[:, 1], look[:, 2]) - 1.0).max() < 0.05


def test_outside_the_map_is_infinitely_far_with_no_gradient():
    g = rasterise(section(), 0.05)
    field = DistanceField(g)
    w, h = g.size
    ox, oy, _ = g.origin
    outside = np.array([[ox - 0.01, oy + 1.0], [ox + w + 0.001, oy + 1.0], [ox + 1.0, oy + h + 1.0], [np.nan, 0.0]])
    look = field.lookup(outside)
    assert np.all(np.isinf(look[:, 0])) and np.all(look[:, 1:] == 0.0)
    # between the last centre and the edge the nearest centre's value holds, with no gradient across the edge
    edge = np.array([[ox + 0.001, oy + 1.0], [ox + 0.024, oy + 1.0]])
    look = field.lookup(edge)
    assert look[0, 0] == look[1, 0] and look[0, 1] == 0.0


def test_an_empty_map_is_far_from_everything():
    g = OccupancyGrid(np.zeros((5, 8), dtype=np.int8), 0.1)
    assert np.allclose(DistanceField(g).distance(np.array([[0.3, 0.2]])), math.hypot(0.8, 0.5))


def test_edge_offset_gives_the_covered_share_back():
    # the share of the unit cell on the +n side of the edge at centre + d0 n equals c (integrated numerically)
    rng = np.random.default_rng(1)
    u = (np.arange(400) + 0.5) / 400 - 0.5
    X, Y = np.meshgrid(u, u)
    for _ in range(30):
        a = rng.uniform(0, 2 * math.pi)
        n = np.array([math.cos(a), math.sin(a)])
        c = rng.uniform(0.02, 0.98)
        d0 = float(edge_offset(n[0:1], n[1:2], np.array([c]))[0])
        share = np.mean(X * n[0] + Y * n[1] >= d0)
        assert abs(share - c) < 0.01


def test_coverage_is_the_exact_area():
    sec = section([((0.1, 0.2), (0.3, 0.15), 0.4)], [((1.0, 0.0), 0.2)])
    cov = coverage(sec, -1.0, -1.0, 0.02, 100, 150)
    assert abs(cov.sum() * 0.02 ** 2 - (0.6 * 0.3 + math.pi * 0.04)) < 2e-5


def test_jit_and_reference_agree():
    g = rasterise(section(), 0.05)
    cover = g.coverage()
    with_jit = signed_distance(cover)
    rows, cols, a, b, valid = dist_module.boundary_segments(cover)
    index = np.full(cover.shape, -1, dtype=np.int64)
    index[rows, cols] = np.arange(rows.shape[0])
    from scipy import ndimage

    _, (ni, nj) = ndimage.distance_transform_edt(index < 0, return_indices=True)
    out = np.empty(cover.shape)
    reference(nearest_segment)(ni.astype(np.int64), nj.astype(np.int64), index, a, b, valid, out)
    assert np.allclose(np.where(cover > 0.5, -out, out), with_jit, rtol=0, atol=1e-12)
    field = DistanceField(g)
    p = np.random.default_rng(2).uniform(-1.5, 2.0, (500, 2))
    ref = np.empty((500, 3))
    reference(lookup_points)(*field.arrays, p, ref)
    assert np.allclose(field.lookup(p), ref, rtol=0, atol=1e-12)
