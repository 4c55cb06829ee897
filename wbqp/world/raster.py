"""Rasterisation of a scene's cross-section (what a planar laser at one height can see) into an occupancy grid.

The cross-section is any object with the arrays of :meth:`wbqp.world.scene.Scene.cross_section`: rotated rectangles
``rect_center`` (m, 2), ``rect_half`` (m, 2) [m], ``rect_yaw`` (m,) [rad] and circles ``circ_center`` (k, 2),
``circ_radius`` (k,) [m], in the world frame.

Each cell stores the share of its area that the union of the shapes covers, in percent (0 free, 100 occupied, the
values between for the cells an obstacle's boundary crosses), so that :class:`~wbqp.world.distance.DistanceField`
can put the boundary where it is inside the cell instead of on a cell edge. The share is integrated along
``sublines`` horizontal lines per cell row (midpoint rule in y): on each line the union of the shapes is a set of
exact x-intervals (a line meets a convex shape in one interval), and a cell's covered length is the union's length
inside [x_j, x_j+1]. A straight boundary makes the covered length linear in y inside a cell except where it crosses
a cell corner column, so the share is exact to O((res / sublines)^2) there; the stored percent rounds it to 1/200
of a cell (0.1 mm at 2 cm, 0.25 mm at 5 cm).
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from wbqp.errors import InputError
from wbqp.world.grid import OCCUPIED, OccupancyGrid

#: lines per cell row along which the covered share is integrated
SUBLINES = 16


def section_bounds(section: Any) -> tuple[float, float, float, float] | None:
    """(x_min, y_min, x_max, y_max) [m] of the shapes of ``section``; None when it holds none."""
    boxes = []
    if len(section.rect_center):
        c, s = np.cos(section.rect_yaw), np.sin(section.rect_yaw)
        hx, hy = section.rect_half[:, 0], section.rect_half[:, 1]
        ex, ey = np.abs(c) * hx + np.abs(s) * hy, np.abs(s) * hx + np.abs(c) * hy  # half extents of the rotated box
        boxes.append(np.column_stack((section.rect_center[:, 0] - ex, section.rect_center[:, 1] - ey,
                                      section.rect_center[:, 0] + ex, section.rect_center[:, 1] + ey)))
    if len(section.circ_center):
        r = section.circ_radius
        boxes.append(np.column_stack((section.circ_center[:, 0] - r, section.circ_center[:, 1] - r,
                                      section.circ_center[:, 0] + r, section.circ_center[:, 1] + r)))
    if not boxes:
        return None
    b = np.concatenate(boxes)
    return float(b[:, 0].min()), float(b[:, 1].min()), float(b[:, 2].max()), float(b[:, 3].max())


def rasterise(section: Any, resolution: float, *, margin: float = 0.5, sublines: int = SUBLINES) -> OccupancyGrid:
    """The occupancy grid (module docstring) of ``section`` at ``resolution`` [m/cell], covering its shapes plus
    ``margin`` [m] on every side; origin yaw 0, origin corner on a multiple of the resolution."""
    if not (math.isfinite(resolution) and resolution > 0.0):
        raise InputError(f"rasterise: expected a resolution > 0 [m/cell], got {resolution}")
    if not (math.isfinite(margin) and margin >= 0.0):
        raise InputError(f"rasterise: expected a margin >= 0 [m], got {margin}")
    bounds = section_bounds(section)
    if bounds is None:
        raise InputError("rasterise: the cross-section holds no obstacle (nothing the laser could see)")
    x0 = math.floor((bounds[0] - margin) / resolution) * resolution
    y0 = math.floor((bounds[1] - margin) / resolution) * resolution
    cols = max(1, math.ceil((bounds[2] + margin - x0) / resolution - 1e-9))
    rows = max(1, math.ceil((bounds[3] + margin - y0) / resolution - 1e-9))
    cover = coverage(section, x0, y0, resolution, rows, cols, sublines)
    data = np.rint(cover * OCCUPIED).astype(np.int8)
    return OccupancyGrid(data, resolution, (round(x0, 9), round(y0, 9), 0.0))


def coverage(section: Any, x0: float, y0: float, res: float, rows: int, cols: int,
             sublines: int = SUBLINES) -> np.ndarray:
    """(rows, cols) share in [0, 1] of each cell of the axis-aligned grid with lower-left corner (x0, y0) [m] and
    resolution ``res`` covered by the union of the shapes (module docstring)."""
    out = np.zeros((rows, cols))
    edges = x0 + np.arange(cols + 1) * res
    # lines per chunk, so that the (lines, edges, events) work array stays near 4 M entries
    events = 2 * (len(section.rect_center) + len(section.circ_center))
    chunk_rows = max(1, int(4_000_000 // max(1, sublines * (cols + 1) * max(events - 1, 1))))
    for r0 in range(0, rows, chunk_rows):
        r1 = min(rows, r0 + chunk_rows)
        ys = y0 + (np.arange(r0 * sublines, r1 * sublines) + 0.5) * (res / sublines)
        lo, hi = _line_intervals(section, ys)
        length = _covered_length(lo, hi, edges)  # (lines, cols) [m]
        out[r0:r1] = length.reshape(r1 - r0, sublines, cols).mean(axis=1) / res
    np.clip(out, 0.0, 1.0, out=out)
    return out


def _line_intervals(section: Any, ys: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """(lo, hi) (lines, shapes): the x-interval [m] of each horizontal line y = ``ys`` inside each shape; lo > hi
    when the line misses it.

    Rectangle (centre c, half sizes h, yaw a): with dx = x - c_x, dy = y - c_y the point is inside when
    |cos a dx + sin a dy| <= h_x and |-sin a dx + cos a dy| <= h_y, two slabs in dx. Circle (centre c, radius r):
    dx in [-w, w], w = sqrt(r^2 - dy^2).
    """
    parts_lo, parts_hi = [], []
    if len(section.rect_center):
        c, s = np.cos(section.rect_yaw), np.sin(section.rect_yaw)
        dy = ys[:, None] - section.rect_center[None, :, 1]
        lo = np.full(dy.shape, -np.inf)
        hi = np.full(dy.shape, np.inf)
        for slope, offset, half in ((c, s * dy, section.rect_half[:, 0]), (-s, c * dy, section.rect_half[:, 1])):
            flat = np.abs(slope) < 1e-12  # the slab does not depend on x: all or nothing
            with np.errstate(divide="ignore", invalid="ignore"):
                a = (-half - offset) / slope
                b = (half - offset) / slope
            out = flat & (np.abs(offset) > half)
            lo = np.where(flat, np.where(out, np.inf, lo), np.maximum(lo, np.minimum(a, b)))
            hi = np.where(flat, np.where(out, -np.inf, hi), np.minimum(hi, np.maximum(a, b)))
        parts_lo.append(lo + section.rect_center[None, :, 0])
        parts_hi.append(hi + section.rect_center[None, :, 0])
    if len(section.circ_center):
        dy = ys[:, None] - section.circ_center[None, :, 1]
        w2 = section.circ_radius[None, :] ** 2 - dy * dy
        w = np.sqrt(np.maximum(w2, 0.0))
        inside = w2 > 0.0
        parts_lo.append(np.where(inside, section.circ_center[None, :, 0] - w, np.inf))
        parts_hi.append(np.where(inside, section.circ_center[None, :, 0] + w, -np.inf))
    return np.concatenate(parts_lo, axis=1), np.concatenate(parts_hi, axis=1)


def _covered_length(lo: np.ndarray, hi: np.ndarray, edges: np.ndarray) -> np.ndarray:
    """(lines, cells) length [m] of the union of the intervals [lo, hi] (lines, shapes) inside each cell
    [edges[j], edges[j + 1]].

    The interval ends sorted along the line with +1 at a start and -1 at an end give, by their running sum, the
    number of shapes over each piece between consecutive ends; F(x), the covered length left of x, is the sum of
    clip(x - start, 0, piece length) over the covered pieces, and a cell's share is F(x_j+1) - F(x_j).
    """
    empty = ~(hi > lo)
    left = edges[0]
    lo = np.where(empty, left, lo)
    hi = np.where(empty, left, hi)
    ends = np.concatenate((lo, hi), axis=1)
    step = np.concatenate((np.ones(lo.shape), -np.ones(hi.shape)), axis=1)
    order = np.argsort(ends, axis=1, kind="stable")
    ends = np.take_along_axis(ends, order, axis=1)
    count = np.cumsum(np.take_along_axis(step, order, axis=1), axis=1)
    start, stop = ends[:, :-1], ends[:, 1:]
    piece = np.where(count[:, :-1] > 0.5, stop - start, 0.0)  # (lines, pieces)
    F = np.clip(edges[None, :, None] - start[:, None, :], 0.0, piece[:, None, :]).sum(axis=2)  # (lines, edges)
    return np.diff(F, axis=1)
