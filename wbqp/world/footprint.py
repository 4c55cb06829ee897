"""The base's 2-D footprint against points in the plane: signed distance, closest footprint point and normal, the
bounding radius, the points inside it (the robot seeing itself), and the reduction to the closest point of each
footprint sector (the base dampers' rows, ``wbqp.tasks.base_obstacle_damper``; the obstacle grid's query,
``wbqp.scan.obstacle_grid``).

Points are (k, 2) arrays in ``base_link`` or in the world (odom) frame as each function says; a base pose is
q[:3] = (x, y, yaw), and p_base = R(yaw)^T (p_world - (x, y)).
"""

from __future__ import annotations

import math

import numpy as np

from wbqp.jit import kernel
from wbqp.robots.spec import Footprint

_RECTANGLES: dict[tuple[float, float], tuple[np.ndarray, np.ndarray]] = {}


def _rectangle_constants(fp: Footprint) -> tuple[np.ndarray, np.ndarray]:
    """(-h, h) of a rectangle footprint, h its half sizes (computed once per size: hashing the size tuple costs
    a tenth of hashing the dataclass)."""
    got = _RECTANGLES.get(fp.size)
    if got is None:
        h = np.array([fp.size[0] / 2.0, fp.size[1] / 2.0])
        got = _RECTANGLES[tuple(fp.size)] = (-h, h)
    return got


def footprint_distance(points_b: np.ndarray, fp: Footprint) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Signed distance of points (k, 2) in ``base_link`` to the footprint, the closest footprint points (k, 2) and
    unit normals (k, 2) from the obstacle towards the robot (both in ``base_link``).

    Rectangle (half sizes h): c = clip(p - centre, -h, h) outside; inside, the projection onto the nearest edge;
    n = (c - p)/|c - p| outside, (p - c)/|p - c| inside (both equal minus the outward normal of the nearest
    edge). Circle (radius r): d = |p - centre| - r, c = centre + r u, n = -u, u = (p - centre)/|p - centre|.
    The one footprint distance of wbqp: the base dampers' rows, their reduction and the obstacle grid's footprint
    clearing.
    """
    rel = points_b - np.asarray(fp.center)
    if fp.kind == "circle":
        rho = np.maximum(np.hypot(rel[:, 0], rel[:, 1]), 1e-12)
        u = rel / rho[:, None]
        return rho - fp.radius, fp.radius * u + np.asarray(fp.center), -u
    lo, h = _rectangle_constants(fp)
    c = np.maximum(rel, lo)
    np.minimum(c, h, out=c)
    diff = c - rel
    dist = np.hypot(diff[:, 0], diff[:, 1])
    if dist.shape[0] and dist.min() >= 1e-12:  # every point outside (the usual case): n = (c - p) / d
        diff /= dist[:, None]
        if fp.center != (0.0, 0.0):
            c += np.asarray(fp.center)
        return dist, c, diff
    qxy = np.abs(rel) - h
    inside = (qxy[:, 0] < 0.0) & (qxy[:, 1] < 0.0)
    # inside: push the nearer axis onto its edge
    xnear = inside & (qxy[:, 0] >= qxy[:, 1])
    ynear = inside & ~xnear
    sgn = np.where(rel >= 0.0, 1.0, -1.0)
    c[xnear, 0] = sgn[xnear, 0] * h[0]
    c[ynear, 1] = sgn[ynear, 1] * h[1]
    diff = c - rel
    dist = np.hypot(diff[:, 0], diff[:, 1])
    on_edge = dist < 1e-12
    n = np.where(inside[:, None], -diff, diff) / np.maximum(dist, 1e-12)[:, None]
    if np.any(on_edge):  # on the boundary: minus the outward normal of the nearer edge
        ex = qxy[:, 0] >= qxy[:, 1]
        n_edge = np.where(ex[:, None], [[-1.0, 0.0]] * sgn[:, :1], [[0.0, -1.0]] * sgn[:, 1:])
        n[on_edge] = n_edge[on_edge]
    d = np.where(inside, -dist, dist)
    return d, c + np.asarray(fp.center), n


def sector_reduce(points_b: np.ndarray, d: np.ndarray, center: np.ndarray, sectors: int,
                  limit: float = math.inf) -> np.ndarray:
    """Indices of the closest point (smallest ``d``, only points with d < ``limit`` count) in each of ``sectors``
    equal angular sectors around ``center`` (base_link), sorted by sector; sectors without such points are skipped.
    The resolver passes the closest *footprint* points, so that a sector is a part of the footprint (a corner, the
    middle of a side): a wall along the side of a rectangle then keeps one row at the front corner and one at the
    rear corner, and turning the base cannot swing the unconstrained corner into it.

    Vectorised over the points within ``limit``: sorted by (sector, distance, index), the first of each sector (the
    first of equal distances)."""
    near = np.flatnonzero(d < limit)  # only these can be a sector's row
    if near.shape[0] == 0:
        return near
    ang = np.arctan2(points_b[near, 1] - center[1], points_b[near, 0] - center[0])
    ang += math.pi
    ang *= sectors / (2.0 * math.pi)
    sec = ang.astype(np.intp)
    np.minimum(sec, sectors - 1, out=sec)
    order = np.lexsort((d[near], sec))  # by sector, then distance, then index (stable): a sector's first is its row
    sec = sec[order]
    first = np.flatnonzero(np.diff(sec, prepend=-1))
    return near[order[first]]


def footprint_radius(fp: Footprint) -> float:
    """Radius [m] of the smallest circle about the base origin containing the footprint."""
    cx, cy = abs(fp.center[0]), abs(fp.center[1])
    if fp.kind == "circle":
        return math.hypot(cx, cy) + fp.radius
    return math.hypot(cx + fp.size[0] / 2.0, cy + fp.size[1] / 2.0)


def own_points(q: np.ndarray, points_w: np.ndarray, fp: Footprint) -> np.ndarray:
    """Mask (k,) of the world points (k, 2) inside the footprint at the base pose q[:3] (the robot seeing itself,
    :class:`BeamGeometry`); a radius test first, the footprint distance only for the points within reach."""
    rel = points_w - q[:2]
    r = footprint_radius(fp)
    near = np.einsum("ij,ij->i", rel, rel) < r * r
    own = np.zeros(points_w.shape[0], bool)
    if near.any():
        c, s = math.cos(q[2]), math.sin(q[2])
        own[near] = footprint_distance(rel[near] @ np.array([[c, -s], [s, c]]), fp)[0] < 0.0
    return own


@kernel
def own_mask(q: np.ndarray, points_w: np.ndarray, kind: int, cx: float, cy: float, a: float, b: float,
             reach: float, out: np.ndarray) -> int:
    """:func:`own_points` in one pass into ``out`` (>= k,) bool for the footprint as :func:`footprint_params` and
    ``reach`` its :func:`footprint_radius`; returns the number of points inside."""
    c, s = math.cos(q[2]), math.sin(q[2])
    count = 0
    for i in range(points_w.shape[0]):
        rx = points_w[i, 0] - q[0]
        ry = points_w[i, 1] - q[1]
        inside = False
        if rx * rx + ry * ry < reach * reach:
            inside = point_footprint(rx * c + ry * s, -rx * s + ry * c, kind, cx, cy, a, b)[0] < 0.0
        out[i] = inside
        if inside:
            count += 1
    return count


def points_in_base(q: np.ndarray, points_w: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """(the world points (k, 2) in ``base_link`` of the base pose q[:3], R(yaw) (2, 2))."""
    c, s = math.cos(q[2]), math.sin(q[2])
    rot = np.array([[c, -s], [s, c]])
    return (points_w - q[:2]) @ rot, rot


def sector_points(q: np.ndarray, points_w: np.ndarray, fp: Footprint, d_i: float, sectors: int) -> np.ndarray:
    """The closest world point (k <= ``sectors``, 2) of each footprint sector (:func:`sector_reduce` over the
    closest footprint points) among the world points ``points_w`` (k, 2) within ``d_i`` [m] of the footprint at the
    base pose q[:3], in sector order: the points the base dampers' rows are written on."""
    if points_w.shape[0] == 0:
        return points_w[:0]
    pb, _ = points_in_base(q, points_w)
    d, cb, _ = footprint_distance(pb, fp)
    if d.min() >= d_i:
        return points_w[:0]
    return points_w[sector_reduce(cb, d, fp.center, sectors, d_i)]


#: footprint kinds of the scalar kernels (:func:`point_footprint`)
RECTANGLE, CIRCLE = 0, 1


def footprint_params(fp: Footprint) -> tuple[int, float, float, float, float]:
    """(kind, centre x, centre y, a, b) of ``fp`` for the scalar kernels: a rectangle's half sizes (a, b), a circle's
    radius (a, b = a)."""
    cx, cy = float(fp.center[0]), float(fp.center[1])
    if fp.kind == "circle":
        return CIRCLE, cx, cy, float(fp.radius), float(fp.radius)
    return RECTANGLE, cx, cy, 0.5 * float(fp.size[0]), 0.5 * float(fp.size[1])


@kernel
def point_footprint(px: float, py: float, kind: int, cx: float, cy: float, a: float,
                    b: float) -> tuple[float, float, float, float, float]:
    """:func:`footprint_distance` of one point (px, py) in ``base_link`` (the footprint as
    :func:`footprint_params`): (signed distance, closest footprint point x, y, normal x, y), the same equations."""
    rx = px - cx
    ry = py - cy
    if kind == CIRCLE:
        rho = max(math.hypot(rx, ry), 1e-12)
        ux = rx / rho
        uy = ry / rho
        return rho - a, a * ux + cx, a * uy + cy, -ux, -uy
    qx = min(max(rx, -a), a)
    qy = min(max(ry, -b), b)
    dx = qx - rx
    dy = qy - ry
    dist = math.hypot(dx, dy)
    if dist >= 1e-12:  # outside
        return dist, qx + cx, qy + cy, dx / dist, dy / dist
    ex = abs(rx) - a
    ey = abs(ry) - b
    inside = ex < 0.0 and ey < 0.0
    sx = 1.0 if rx >= 0.0 else -1.0
    sy = 1.0 if ry >= 0.0 else -1.0
    if inside:  # push the nearer axis onto its edge
        if ex >= ey:
            qx = sx * a
        else:
            qy = sy * b
    dx = qx - rx
    dy = qy - ry
    dist = math.hypot(dx, dy)
    if dist < 1e-12:  # on the boundary: minus the outward normal of the nearer edge
        if ex >= ey:
            nx, ny = -sx, 0.0
        else:
            nx, ny = 0.0, -sy
    elif inside:
        nx, ny = -dx / dist, -dy / dist
    else:
        nx, ny = dx / max(dist, 1e-12), dy / max(dist, 1e-12)
    return (-dist if inside else dist), qx + cx, qy + cy, nx, ny
