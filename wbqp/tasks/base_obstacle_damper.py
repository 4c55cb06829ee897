"""Base-obstacle velocity dampers from scanner points against the footprint (SPEC 5).

For an obstacle point p (world) at signed distance d from the footprint (negative inside), with closest footprint
point c and unit normal n pointing from the obstacle to the robot (n = (c - p) / |c - p| outside), the distance
rate is d' = n^T J_c qd, J_c the 2 x nv Jacobian of the body point c (base rotation included):
J_c qd = [xdot - yawdot r_y, ydot + yawdot r_x], r = R(yaw) c_b the world offset of c from the base origin.
The velocity damper keeps d above the safety distance d_s::

    n^T J_c qd >= -xi (d - d_s) / (d_i - d_s)      for every row with d < d_i (influence distance)

written as G qd <= h with G = -n^T J_c, h = xi (d - d_s) / (d_i - d_s). Rows are reduced to one per angular
sector around the footprint centre (the closest point of each sector).
"""

from __future__ import annotations

import math

import numpy as np

from wbqp.errors import InputError
from wbqp.robots.spec import Footprint
from wbqp.tasks.base import Inequality, TickContext


def footprint_distance(points_b: np.ndarray, fp: Footprint) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Signed distance of points (k, 2) in ``base_link`` to the footprint, the closest footprint points (k, 2) and
    unit normals (k, 2) from the obstacle towards the robot (both in ``base_link``).

    Rectangle (half sizes h): c = clip(p - centre, -h, h) outside; inside, the projection onto the nearest edge;
    n = (c - p)/|c - p| outside, (p - c)/|p - c| inside (both equal minus the outward normal of the nearest
    edge). Circle (radius r): d = |p - centre| - r, c = centre + r u, n = -u, u = (p - centre)/|p - centre|.
    """
    rel = points_b - np.asarray(fp.center)
    if fp.kind == "circle":
        rho = np.maximum(np.hypot(rel[:, 0], rel[:, 1]), 1e-12)
        u = rel / rho[:, None]
        return rho - fp.radius, fp.radius * u + np.asarray(fp.center), -u
    h = np.array([fp.size[0] / 2.0, fp.size[1] / 2.0])
    qxy = np.abs(rel) - h
    inside = (qxy[:, 0] < 0.0) & (qxy[:, 1] < 0.0)
    c = np.clip(rel, -h, h)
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


def sector_reduce(points_b: np.ndarray, d: np.ndarray, center: np.ndarray, sectors: int) -> np.ndarray:
    """Indices of the closest point (smallest ``d``) in each of ``sectors`` equal angular sectors around
    ``center`` (base_link), sorted by sector; sectors without points are skipped."""
    ang = np.arctan2(points_b[:, 1] - center[1], points_b[:, 0] - center[0])
    sec = np.minimum(((ang + math.pi) * (sectors / (2.0 * math.pi))).astype(np.intp), sectors - 1)
    order = np.lexsort((d, sec))
    _, first = np.unique(sec[order], return_index=True)
    return order[first]


def damper_rows(q: np.ndarray, points_w: np.ndarray, fp: Footprint, d_s: float, d_i: float, xi: float,
                sectors: int, G: np.ndarray, h: np.ndarray, base_col: int = 0) -> tuple[Inequality, float]:
    """Velocity-damper rows (module docstring) for the world points ``points_w`` (k, 2) at the base pose q[:3].

    Writes up to ``sectors`` rows into ``G`` (columns base_col..base_col + 2 are xdot, ydot, yawdot) and ``h``;
    returns (the rows as views, the smallest signed distance seen [m], inf without points).
    """
    if points_w.shape[0] == 0:
        return Inequality(G[:0], h[:0]), math.inf
    c, s = math.cos(q[2]), math.sin(q[2])
    dx = points_w[:, 0] - q[0]
    dy = points_w[:, 1] - q[1]
    pb = np.empty((points_w.shape[0], 2))
    pb[:, 0] = c * dx + s * dy
    pb[:, 1] = -s * dx + c * dy
    d, cb, nb = footprint_distance(pb, fp)
    d_min = float(d.min())
    near = d < d_i
    if not np.any(near):
        return Inequality(G[:0], h[:0]), d_min
    pb, d, cb, nb = pb[near], d[near], cb[near], nb[near]
    keep = sector_reduce(pb, d, np.asarray(fp.center), sectors)
    k = keep.shape[0]
    d, cb, nb = d[keep], cb[keep], nb[keep]
    nwx = c * nb[:, 0] - s * nb[:, 1]
    nwy = s * nb[:, 0] + c * nb[:, 1]
    rx = c * cb[:, 0] - s * cb[:, 1]
    ry = s * cb[:, 0] + c * cb[:, 1]
    Gk = G[:k]
    Gk[:] = 0.0
    Gk[:, base_col] = -nwx
    Gk[:, base_col + 1] = -nwy
    Gk[:, base_col + 2] = -(nwy * rx - nwx * ry)
    h[:k] = xi * (d - d_s) / (d_i - d_s)
    return Inequality(Gk, h[:k]), d_min


class BaseObstacleDamper:
    """The base-obstacle constraint of SPEC 5 over the scanner points of the tick (:func:`damper_rows`).

    Parameters: ``d_s`` safety distance [m], ``d_i`` influence distance [m] (> d_s), ``xi`` damper gain [m/s]
    (approach speed allowed at d_i), ``sectors`` rows at most. ``d_min`` holds the smallest distance of the tick.
    """

    def __init__(self, robot, cols: slice, *, d_s: float = 0.05, d_i: float = 0.3, xi: float = 0.2,
                 sectors: int = 8, name: str = "base_obstacles"):
        if (cols.start or 0) != 0:
            raise InputError(f"constraint {name}: the base is locked, base-obstacle rows have no variable")
        if not 0.0 <= d_s < d_i:
            raise InputError(f"constraint {name}: need 0 <= d_s < d_i, got d_s={d_s}, d_i={d_i}")
        if xi <= 0 or sectors < 1:
            raise InputError(f"constraint {name}: need xi > 0 and sectors >= 1, got xi={xi}, sectors={sectors}")
        self.name, self.footprint = name, robot.footprint
        self.d_s, self.d_i, self.xi, self.max_rows = float(d_s), float(d_i), float(xi), int(sectors)
        n = len(range(*cols.indices(robot.nv)))
        self._G = np.zeros((self.max_rows, n))
        self._h = np.zeros(self.max_rows)
        self.d_min = math.inf

    def inequality(self, ctx: TickContext) -> Inequality:
        ineq, self.d_min = damper_rows(ctx.q, ctx.inp.obstacle_points, self.footprint, self.d_s, self.d_i, self.xi,
                                       self.max_rows, self._G, self._h)
        return ineq
