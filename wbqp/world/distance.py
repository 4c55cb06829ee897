"""The map's signed distance field: built once per map, looked up (with its gradient) at any points.

**The zero level is the obstacles' boundary, not their cell centres.** Each cell value is read as the share c of
the cell an obstacle covers (:meth:`OccupancyGrid.coverage`: occupied 1, free and unknown 0, nav2's partial values
between). The boundary is a set of segments, in cell units:

* in a partly covered cell (0 < c < 1): a straight edge with unit normal n (pointing into the obstacle, the
  direction of the coverage gradient, from the 3 x 3 Sobel filter with weights 1, sqrt 2, 1) at signed distance
  d0 = :func:`edge_offset` (n, c) from the cell centre along n, clipped to the cell (the anti-aliased distance
  transform's edge estimate, Gustavson & Strand 2011: exact for a straight edge with the right normal). Without a
  gradient (an obstacle thinner than a cell, alone) the segment is the centre point;
* between a fully covered cell and a free 4-neighbour: their shared side. A map of occupied and free cells only
  (nav2's ``trinary`` maps) so has the boundary of the union of its occupied squares: a wall is where its cells
  end, not half a cell inside.

The field is sampled at the cell centres: |D| is the distance to the nearest segment (among those of the boundary
cells in the 3 x 3 block around the nearest boundary cell, found by ``scipy.ndimage.distance_transform_edt``), the
sign negative inside obstacles (c > 1/2). Between centres D is bilinear, which is exact beside a straight boundary
(where the distance is linear); its gradient is the bilinear interpolant's.

A map without any boundary (no obstacle) has D = the map's diagonal everywhere (minus inside a fully occupied one):
farther than any obstacle it could hold.

**Outside the map** (beyond its outer edges) the distance is +inf and the gradient 0: the map says nothing there.
Between the outermost cell centres and the map's edge the nearest centre's row or column is used (constant
outwards, zero gradient across the edge).

Units: metres; gradients are unit-free (m/m), in the world frame.
"""

from __future__ import annotations

import math

import numpy as np
from scipy import ndimage

from wbqp.jit import kernel
from wbqp.world.grid import OccupancyGrid

_SQRT2 = math.sqrt(2.0)


def edge_offset(nx: np.ndarray, ny: np.ndarray, c: np.ndarray) -> np.ndarray:
    """Signed distance [cells] from a cell's centre to a straight edge with unit normal (nx, ny) (into the covered
    side) that covers the share ``c`` of the unit cell: the edge is at centre + d0 n.

    By symmetry take g1 = max(|nx|, |ny|), g2 = min(...); the covered part is a triangle for c < a1 = g2 / (2 g1),
    a trapezoid up to 1 - a1, and the complement of a triangle above::

        d0 = (g1 + g2) / 2 - sqrt(2 g1 g2 c)             c < a1
        d0 = (1/2 - c) g1                                 a1 <= c <= 1 - a1
        d0 = -(g1 + g2) / 2 + sqrt(2 g1 g2 (1 - c))      c > 1 - a1
    """
    ax, ay = np.abs(nx), np.abs(ny)
    g1, g2 = np.maximum(ax, ay), np.minimum(ax, ay)
    with np.errstate(divide="ignore", invalid="ignore"):
        a1 = np.where(g1 > 0.0, 0.5 * g2 / g1, 0.0)
    low = 0.5 * (g1 + g2) - np.sqrt(2.0 * g1 * g2 * c)
    mid = (0.5 - c) * g1
    high = -0.5 * (g1 + g2) + np.sqrt(2.0 * g1 * g2 * np.maximum(1.0 - c, 0.0))
    return np.where(c < a1, low, np.where(c <= 1.0 - a1, mid, high))


def boundary_segments(cover: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """The boundary of the coverage ``cover`` (rows, cols) as up to 5 segments per boundary cell (module docstring).

    Returns (rows, cols, a, b, valid) of the n boundary cells: their indices (n,), segment ends a, b (n, 5, 2) in
    cell units (x = column + 1/2 at a cell's centre, y = row + 1/2) and which of the 5 are segments (n, 5): slot 0
    a partial cell's edge, slots 1-4 the sides towards the -x, +x, -y, +y neighbours.
    """
    nrows, ncols = cover.shape
    full = cover >= 1.0
    empty = cover <= 0.0
    partial = ~full & ~empty
    nb_empty = np.zeros((4, nrows, ncols), dtype=bool)  # the -x, +x, -y, +y neighbour is free (a border is not)
    nb_empty[0, :, 1:] = empty[:, :-1]
    nb_empty[1, :, :-1] = empty[:, 1:]
    nb_empty[2, 1:, :] = empty[:-1, :]
    nb_empty[3, :-1, :] = empty[1:, :]
    sided = full[None] & nb_empty
    rows, cols = np.nonzero(partial | sided.any(axis=0))
    n = rows.shape[0]
    cx, cy = cols + 0.5, rows + 0.5
    a = np.zeros((n, 5, 2))
    b = np.zeros((n, 5, 2))
    valid = np.zeros((n, 5), dtype=bool)
    # partial cells: Sobel gradient of the coverage (x along columns, y along rows) at the boundary cells
    p = np.pad(cover, 1, mode="edge")
    r, c = rows + 1, cols + 1
    gx = (p[r - 1, c + 1] + _SQRT2 * p[r, c + 1] + p[r + 1, c + 1]) - (p[r - 1, c - 1] + _SQRT2 * p[r, c - 1]
                                                                     + p[r + 1, c - 1])
    gy = (p[r + 1, c - 1] + _SQRT2 * p[r + 1, c] + p[r + 1, c + 1]) - (p[r - 1, c - 1] + _SQRT2 * p[r - 1, c]
                                                                     + p[r - 1, c + 1])
    g = np.hypot(gx, gy)
    part = partial[rows, cols]
    has = part & (g > 1e-9)
    nx = np.where(has, gx / np.where(has, g, 1.0), 0.0)
    ny = np.where(has, gy / np.where(has, g, 1.0), 0.0)
    d0 = np.where(has, edge_offset(nx, ny, cover[rows, cols]), 0.0)
    qx, qy = d0 * nx, d0 * ny  # the edge point nearest the centre, relative to it
    tx, ty = -ny, nx  # along the edge
    lo, hi = _clip_line(qx, qy, tx, ty)
    lo, hi = np.where(has, lo, 0.0), np.where(has, hi, 0.0)
    a[:, 0, 0], a[:, 0, 1] = cx + qx + lo * tx, cy + qy + lo * ty
    b[:, 0, 0], b[:, 0, 1] = cx + qx + hi * tx, cy + qy + hi * ty
    valid[:, 0] = part
    sides = (((-0.5, -0.5), (-0.5, 0.5)), ((0.5, -0.5), (0.5, 0.5)),
             ((-0.5, -0.5), (0.5, -0.5)), ((-0.5, 0.5), (0.5, 0.5)))
    for k, ((ax, ay), (bx, by)) in enumerate(sides):
        valid[:, k + 1] = sided[k, rows, cols]
        a[:, k + 1, 0], a[:, k + 1, 1] = cx + ax, cy + ay
        b[:, k + 1, 0], b[:, k + 1, 1] = cx + bx, cy + by
    return rows, cols, a, b, valid


def _clip_line(qx: np.ndarray, qy: np.ndarray, tx: np.ndarray, ty: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Parameter range [lo, hi] of the line q + s t (unit t) inside the cell square |x|, |y| <= 1/2 (slabs)."""
    lo = np.full(qx.shape, -np.inf)
    hi = np.full(qx.shape, np.inf)
    for q, t in ((qx, tx), (qy, ty)):
        flat = np.abs(t) < 1e-12
        with np.errstate(divide="ignore", invalid="ignore"):
            s1 = (-0.5 - q) / t
            s2 = (0.5 - q) / t
        lo = np.where(flat, lo, np.maximum(lo, np.minimum(s1, s2)))
        hi = np.where(flat, hi, np.minimum(hi, np.maximum(s1, s2)))
    bad = ~(hi >= lo) | ~np.isfinite(lo) | ~np.isfinite(hi)
    return np.where(bad, 0.0, lo), np.where(bad, 0.0, hi)


def signed_distance(cover: np.ndarray) -> np.ndarray:
    """Signed distance [cells] at every cell centre of the coverage ``cover`` (rows, cols) to its boundary
    (module docstring): negative inside (c > 1/2). +inf (outside) and -inf (inside) when there is no boundary."""
    nrows, ncols = cover.shape
    rows, cols, a, b, valid = boundary_segments(cover)
    inside = cover > 0.5
    if rows.shape[0] == 0:
        return np.where(inside, -np.inf, np.inf)
    index = np.full((nrows, ncols), -1, dtype=np.int64)  # boundary cell -> its row in a, b, valid
    index[rows, cols] = np.arange(rows.shape[0])
    _, (ni, nj) = ndimage.distance_transform_edt(index < 0, return_indices=True)
    out = np.empty((nrows, ncols))
    nearest_segment(ni.astype(np.int64), nj.astype(np.int64), index, a, b, valid, out)
    return np.where(inside, -out, out)


@kernel
def nearest_segment(ni: np.ndarray, nj: np.ndarray, index: np.ndarray, a: np.ndarray, b: np.ndarray,
                    valid: np.ndarray, out: np.ndarray) -> None:
    """``out[i, j]`` = distance [cells] from the centre (j + 1/2, i + 1/2) of each cell to the nearest segment of
    the boundary cells in the 3 x 3 block around its nearest boundary cell (ni[i, j], nj[i, j]); ``index`` maps a
    cell to its row in ``a``, ``b`` (n, 5, 2) and ``valid`` (n, 5), -1 for other cells.

    Point-segment distance: t = clip((p - a).(b - a) / |b - a|^2, 0, 1), d = |p - a - t (b - a)|.
    """
    nrows, ncols = ni.shape
    for i in range(nrows):
        for j in range(ncols):
            px = j + 0.5
            py = i + 0.5
            best = math.inf
            for di in range(-1, 2):
                ci = ni[i, j] + di
                if ci < 0 or ci >= nrows:
                    continue
                for dj in range(-1, 2):
                    cj = nj[i, j] + dj
                    if cj < 0 or cj >= ncols:
                        continue
                    h = index[ci, cj]
                    if h < 0:
                        continue
                    for k in range(5):
                        if not valid[h, k]:
                            continue
                        ax, ay = a[h, k, 0], a[h, k, 1]
                        abx, aby = b[h, k, 0] - ax, b[h, k, 1] - ay
                        apx, apy = px - ax, py - ay
                        den = abx * abx + aby * aby
                        t = (apx * abx + apy * aby) / den if den > 0.0 else 0.0
                        t = min(max(t, 0.0), 1.0)
                        ex, ey = apx - t * abx, apy - t * aby
                        best = min(best, math.sqrt(ex * ex + ey * ey))
            out[i, j] = best


class DistanceField:
    """The signed distance field of an :class:`OccupancyGrid` (module docstring), built once.

    :meth:`lookup` gives D and its world gradient at points; kernels read the field through :attr:`arrays`
    (the samples and the map geometry, the arguments of :func:`sample` after the point).
    """

    def __init__(self, grid: OccupancyGrid):
        self.grid = grid
        diagonal = math.hypot(*grid.size)
        values = signed_distance(grid.coverage()) * grid.resolution  # [m] at the cell centres
        self.values = np.nan_to_num(values, posinf=diagonal, neginf=-diagonal)
        self.values.setflags(write=False)
        ox, oy, yaw = grid.origin
        #: (values, origin x [m], origin y [m], cos yaw, sin yaw, 1 / resolution [1/m]): :func:`sample`'s field
        #: arguments
        self.arrays = (self.values, ox, oy, math.cos(yaw), math.sin(yaw), 1.0 / grid.resolution)

    @property
    def resolution(self) -> float:
        return self.grid.resolution

    def lookup(self, points: np.ndarray, out: np.ndarray | None = None) -> np.ndarray:
        """(n, 3) rows (D [m], dD/dx, dD/dy) at the world points (n, 2); fills ``out`` (n, 3) when given."""
        pts = np.ascontiguousarray(points, dtype=float)
        res = out if out is not None else np.empty((pts.shape[0], 3))
        lookup_points(*self.arrays, pts, res)
        return res

    def distance(self, points: np.ndarray) -> np.ndarray:
        """D [m] (n,) at the world points (n, 2)."""
        return self.lookup(points)[:, 0].copy()


@kernel
def sample(values: np.ndarray, ox: float, oy: float, c: float, s: float, inv_res: float,
           x: float, y: float) -> tuple[float, float, float]:
    """(D [m], dD/dx, dD/dy) of the field ``values`` (rows, cols) at the world point (x, y) (module docstring);
    (c, s) = (cos, sin) of the map's yaw, ``inv_res`` = 1 / resolution.

    Map coordinates (u, v) = Rz(yaw)^T (p - o); lattice coordinates fx = u / res - 1/2, fy = v / res - 1/2 (cell
    centre (i, j) at (fx, fy) = (j, i)); with j = floor(fx), tx = fx - j (likewise i, ty) and f_ab = values[i + a,
    j + b]::

        D = (1 - ty) ((1 - tx) f00 + tx f01) + ty ((1 - tx) f10 + tx f11)
        dD/du = ((1 - ty) (f01 - f00) + ty (f11 - f10)) / res,  dD/dv = (row1 - row0) / res

    and the world gradient Rz(yaw) (dD/du, dD/dv).
    """
    rows, cols = values.shape
    dx, dy = x - ox, y - oy
    u = c * dx + s * dy
    v = -s * dx + c * dy
    fx = u * inv_res - 0.5
    fy = v * inv_res - 0.5
    if not (-0.5 <= fx <= cols - 0.5 and -0.5 <= fy <= rows - 0.5):  # outside the map; also NaN
        return math.inf, 0.0, 0.0
    kx = 1.0
    ky = 1.0
    if fx <= 0.0:
        fx, kx = 0.0, 0.0
    elif fx >= cols - 1:
        fx, kx = float(cols - 1), 0.0
    if fy <= 0.0:
        fy, ky = 0.0, 0.0
    elif fy >= rows - 1:
        fy, ky = float(rows - 1), 0.0
    j = min(int(fx), max(cols - 2, 0))
    i = min(int(fy), max(rows - 2, 0))
    j1 = min(j + 1, cols - 1)
    i1 = min(i + 1, rows - 1)
    tx = fx - j
    ty = fy - i
    f00 = values[i, j]
    f01 = values[i, j1]
    f10 = values[i1, j]
    f11 = values[i1, j1]
    row0 = f00 + tx * (f01 - f00)
    row1 = f10 + tx * (f11 - f10)
    d = row0 + ty * (row1 - row0)
    du = kx * ((1.0 - ty) * (f01 - f00) + ty * (f11 - f10)) * inv_res
    dv = ky * (row1 - row0) * inv_res
    return d, c * du - s * dv, s * du + c * dv


@kernel
def lookup_points(values: np.ndarray, ox: float, oy: float, c: float, s: float, inv_res: float,
                  points: np.ndarray, out: np.ndarray) -> None:
    """:func:`sample` at each world point (n, 2) into ``out`` (n, 3) = (D, dD/dx, dD/dy)."""
    for k in range(points.shape[0]):
        d, gx, gy = sample(values, ox, oy, c, s, inv_res, points[k, 0], points[k, 1])
        out[k, 0] = d
        out[k, 1] = gx
        out[k, 2] = gy
