"""Pure array functions behind the viewer: frame sampling, path decimation, tube meshes, the camera view."""

from __future__ import annotations

import numpy as np


def frame_indices(t: np.ndarray, fps: float) -> tuple[np.ndarray, np.ndarray]:
    """Animation frames of a run sampled at ``fps`` [1/s]: (tick index of each frame (F,), frame time (F,) [s]).

    Frame k shows the last tick at or before t_0 + k / fps; the last frame is the last tick (F >= 1).
    """
    t = np.asarray(t, dtype=float)
    n = int(np.floor((t[-1] - t[0]) * fps + 1e-9)) + 1
    times = t[0] + np.arange(n) / fps
    idx = np.clip(np.searchsorted(t, times + 1e-12, side="right") - 1, 0, t.size - 1)
    if idx[-1] != t.size - 1:
        idx = np.append(idx, t.size - 1)
        times = np.append(times, t[-1])
    return idx, times


def decimate_path(points: np.ndarray, min_step: float) -> np.ndarray:
    """Indices of the points kept so that consecutive kept points are at least ``min_step`` [m] apart (greedy along
    the path); the first and last points are always kept (a standing robot gives one or two points)."""
    pts = np.asarray(points, dtype=float)
    if pts.shape[0] <= 1:
        return np.arange(pts.shape[0])
    keep = [0]
    last = pts[0]
    for i in range(1, pts.shape[0] - 1):
        if np.linalg.norm(pts[i] - last) >= min_step:
            keep.append(i)
            last = pts[i]
    if np.linalg.norm(pts[-1] - last) > 1e-9 or len(keep) == 1:
        keep.append(pts.shape[0] - 1)
    return np.asarray(keep)


def tube_mesh(points: np.ndarray, radius: float, sides: int = 6) -> tuple[np.ndarray, np.ndarray]:
    """A closed-profile tube of ``radius`` [m] along a polyline: (vertices (N * sides, 3), faces (M, 3) uint32).

    Ring i is centred at p_i in the plane normal to the tangent t_i (central differences): vertex (i, k) =
    p_i + radius (cos a_k n1_i + sin a_k n2_i), a_k = 2 pi k / sides, n1_i = unit(t_i x z) (t_i x x for a vertical
    tangent), n2_i = t_i x n1_i. Consecutive duplicate points are dropped; fewer than two points give no faces.
    """
    pts = np.asarray(points, dtype=float)
    if pts.shape[0] > 1:
        step = np.linalg.norm(np.diff(pts, axis=0), axis=1)
        pts = pts[np.concatenate(([True], step > 1e-9))]
    n = pts.shape[0]
    if n < 2:
        return np.zeros((0, 3)), np.zeros((0, 3), dtype=np.uint32)
    tang = np.gradient(pts, axis=0)
    tang /= np.linalg.norm(tang, axis=1, keepdims=True)
    ref = np.where(np.abs(tang[:, 2:3]) > 0.9, np.array([[1.0, 0.0, 0.0]]), np.array([[0.0, 0.0, 1.0]]))
    n1 = np.cross(tang, ref)
    n1 /= np.linalg.norm(n1, axis=1, keepdims=True)
    n2 = np.cross(tang, n1)
    a = 2 * np.pi * np.arange(sides) / sides
    verts = (pts[:, None, :] + radius * (np.cos(a)[None, :, None] * n1[:, None, :]
                                         + np.sin(a)[None, :, None] * n2[:, None, :])).reshape(-1, 3)
    i = np.arange(n - 1)[:, None]
    k = np.arange(sides)[None, :]
    v00 = i * sides + k
    v01 = i * sides + (k + 1) % sides
    v10 = v00 + sides
    v11 = v01 + sides
    faces = np.concatenate([np.stack([v00, v10, v11], -1).reshape(-1, 3),
                            np.stack([v00, v11, v01], -1).reshape(-1, 3)])
    return verts, faces.astype(np.uint32)


def view_box(points: np.ndarray) -> tuple[np.ndarray, float]:
    """Centre (3,) and half diagonal [m] of the axis-aligned box around ``points`` (k, 3) (finite rows only)."""
    pts = np.asarray(points, dtype=float).reshape(-1, 3)
    pts = pts[np.all(np.isfinite(pts), axis=1)]
    if pts.shape[0] == 0:
        return np.zeros(3), 1.0
    lo, hi = pts.min(axis=0), pts.max(axis=0)
    return (lo + hi) / 2, float(np.linalg.norm(hi - lo) / 2)
