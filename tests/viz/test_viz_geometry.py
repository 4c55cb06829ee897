"""Pure helpers of the viewer: frame sampling, decimation, tube meshes, trail chunks."""

from __future__ import annotations

import itertools

import numpy as np

from wbqp.viz.drawing import _chunks
from wbqp.viz.geometry import decimate_path, frame_indices, tube_mesh, view_box


def test_frame_indices_cover_the_run_and_end_on_the_last_tick():
    t = np.arange(0.0, 2.005, 0.01)
    idx, times = frame_indices(t, 20.0)
    assert idx[0] == 0 and idx[-1] == t.size - 1
    assert np.all(np.diff(idx) > 0)
    assert times.size == 41
    assert np.all(t[idx] <= times + 1e-9)
    assert np.allclose(t[idx], times, atol=0.01)


def test_frame_indices_single_tick():
    idx, times = frame_indices(np.array([3.0]), 20.0)
    assert idx.tolist() == [0] and times.tolist() == [3.0]


def test_decimate_path_spacing_and_endpoints():
    pts = np.column_stack([np.linspace(0, 1, 1001), np.zeros(1001), np.zeros(1001)])
    keep = decimate_path(pts, 0.05)
    assert keep[0] == 0 and keep[-1] == 1000
    steps = np.linalg.norm(np.diff(pts[keep], axis=0), axis=1)
    assert np.all(steps[:-1] >= 0.05 - 1e-12)
    assert 19 <= keep.size <= 22
    still = np.zeros((50, 3))
    assert decimate_path(still, 0.01).tolist() == [0, 49]


def test_tube_mesh_rings_lie_at_the_radius_around_the_path():
    s = np.linspace(0, np.pi, 30)
    pts = np.column_stack([np.cos(s), np.sin(s), 0.2 * s])
    v, f = tube_mesh(pts, 0.01, sides=6)
    assert v.shape == (30 * 6, 3) and f.shape == (29 * 12, 3)
    assert f.max() == v.shape[0] - 1 and f.dtype == np.uint32
    d = np.linalg.norm(v.reshape(30, 6, 3) - pts[:, None, :], axis=2)
    assert np.allclose(d, 0.01)
    vertical = np.column_stack([np.zeros(5), np.zeros(5), np.linspace(0, 1, 5)])
    v2, _ = tube_mesh(vertical, 0.02)
    assert np.all(np.isfinite(v2))
    assert tube_mesh(np.zeros((4, 3)), 0.01)[1].shape == (0, 3)


def test_chunks_join_and_cover_every_kept_point():
    t = np.linspace(0, 10, 1001)
    keep = np.arange(0, 1001, 7)
    chunks = _chunks(t, keep, 10)
    assert len(chunks) == 10
    for a, b in itertools.pairwise(chunks):
        assert a[-1] == b[0]
    assert np.array_equal(np.unique(np.concatenate(chunks)), keep)


def test_view_box_ignores_nan_rows():
    c, r = view_box(np.array([[0, 0, 0], [2, 0, 0], [np.nan, 1, 1]]))
    assert np.allclose(c, [1, 0, 0]) and np.isclose(r, 1.0)
