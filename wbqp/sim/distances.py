"""Ground-truth distances between the robot and the scene, for metrics (independent of the scanner).

Two measures, both signed (negative = penetration depth) and in metres:

* **Footprint clearance** (2D, :class:`FootprintClearance`): the base footprint (rectangle or circle in
  ``base_link``, placed at the base pose x, y, yaw) against the cross-section of every primitive whose z-range meets
  the base height band [z_low, z_high] (default :data:`BASE_BAND`: from the floor to just above the HSR's round
  base, so table legs count and table tops do not). Exact signed distances, one compiled loop over the obstacles
  (:func:`_footprint_distances`, :mod:`wbqp.jit`): circle-circle |c1 - c2| - r1 - r2; circle-rectangle the
  point-rectangle distance of :func:`~wbqp.world.geometry.point_rectangle_sdf` (c) - r; rectangle-rectangle
  :func:`rectangle_rectangle_sdf`.
* **Collision-geometry distances** (3D, :class:`CollisionDistances`): every collision shape of the robot
  (pinocchio GeometryModel) against every scene primitive as a coal shape (Box, Cylinder), computed by coal through
  ``pinocchio.computeDistance``; the minimum is reported per link group: ``base`` (shapes whose parent joint is not
  moved by any arm joint, e.g. the youBot's ``arm_link_0`` mount) and ``arm`` (the others), with the link and the
  obstacle names and the two nearest points in the world. Every shape counts at any height. The minimum is exact
  but culled by bounding volumes: the gap between two world-axis-aligned bounding boxes is a lower bound of the
  shapes' distance, so the pairs are visited in the order of that bound and coal is asked only while the bound is
  below the best distance found (a mesh query costs milliseconds, a box gap a few microseconds; the gaps and the
  visiting order are compiled kernels, :func:`_pair_bounds` and :func:`_visit_order`).

The experiments' ground truth (:func:`ground_truth_clearance`) is coal's, per group, with the footprint's distance
over :data:`BASE_BAND` as a second measure of the base (the smaller one counts).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np

from wbqp.jit import kernel
from wbqp.robots.spec import Footprint
from wbqp.world.geometry import add_scene_geometry
from wbqp.world.scene import Scene

#: Default height band [m] above the floor that the base footprint occupies for :class:`FootprintClearance` (a
#: robot's own band is :func:`base_band`).
BASE_BAND = (0.0, 0.25)


def _rect_corners(center: np.ndarray, half: np.ndarray, yaw: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Corner coordinates x, y (m, 4), counter-clockwise, of rectangles with centres (m, 2), half sizes (m, 2),
    yaw (m,)."""
    ux = half[:, :1] * _SIGNS_X
    uy = half[:, 1:] * _SIGNS_Y
    c, s = np.cos(yaw)[:, None], np.sin(yaw)[:, None]
    return center[:, :1] + c * ux - s * uy, center[:, 1:] + s * ux + c * uy


_SIGNS_X = np.array([[1.0, -1.0, -1.0, 1.0]])
_SIGNS_Y = np.array([[1.0, 1.0, -1.0, -1.0]])


def rectangle_rectangle_sdf(a_center: np.ndarray, a_half: np.ndarray, a_yaw: float, b_center: np.ndarray,
                            b_half: np.ndarray, b_yaw: np.ndarray) -> np.ndarray:
    """Signed distance between one rectangle A and m rectangles B (centres (m, 2), half sizes (m, 2), yaw (m,)).

    Separated: the distance between convex polygons is attained at a vertex of one of them, so it is
    min(min_i sdf_B(a_i), min_j sdf_A(b_j)). Overlapping (separating-axis test over the four edge normals):
    minus the penetration depth, -min over the axes n of the overlap min(max_A - min_B, max_B - min_A) of the
    projections on n (exact for convex polygons in 2D). Computed by :func:`_rectangle_footprint_sdf`.
    """
    b = _RectangleSet(np.asarray(b_center, dtype=float).reshape(-1, 2), np.asarray(b_half, dtype=float).reshape(-1, 2),
                      np.asarray(b_yaw, dtype=float).reshape(-1))
    out = np.empty(b.cx.shape[0])
    a_center, a_half = np.asarray(a_center, dtype=float), np.asarray(a_half, dtype=float)
    _rectangle_footprint_sdf(float(a_center[0]), float(a_center[1]), float(a_half[0]), float(a_half[1]),
                             float(a_yaw), b.cx, b.cy, b.hx, b.hy, b.cos, b.sin, b.x, b.y, b.lo, b.hi,
                             np.empty((2, 4)), out)
    return out


class _RectangleSet:
    """m rectangles with the quantities :func:`_rectangle_footprint_sdf` needs, computed once: centres, half
    sizes, cos/sin of the yaws (m,), corners x, y (m, 4) and the corners' extent along the rectangle's own two
    axes, lo/hi (m, 2)."""

    def __init__(self, center: np.ndarray, half: np.ndarray, yaw: np.ndarray):
        self.cx, self.cy = center[:, 0].copy(), center[:, 1].copy()
        self.hx, self.hy = half[:, 0].copy(), half[:, 1].copy()
        cos, sin = np.cos(yaw[:, None]), np.sin(yaw[:, None])
        self.cos, self.sin = cos[:, 0].copy(), sin[:, 0].copy()
        self.x, self.y = _rect_corners(center, half, yaw)  # (m, 4)
        px, py = cos * self.x + sin * self.y, cos * self.y - sin * self.x
        self.lo = np.column_stack((px.min(axis=1), py.min(axis=1)))
        self.hi = np.column_stack((px.max(axis=1), py.max(axis=1)))


@kernel
def _point_rectangle(px: float, py: float, cx: float, cy: float, hx: float, hy: float, c: float, s: float) -> float:
    """:func:`~wbqp.world.geometry.point_rectangle_sdf` of one point and one rectangle (c, s: cos and sin of its
    yaw), the same equations."""
    rx = px - cx
    ry = py - cy
    dx = abs(c * rx + s * ry) - hx
    dy = abs(c * ry - s * rx) - hy
    return math.hypot(max(dx, 0.0), max(dy, 0.0)) + min(max(dx, dy), 0.0)


@kernel
def _rectangle_footprint_sdf(ax0: float, ay0: float, hx: float, hy: float, yaw: float, cx: np.ndarray,
                             cy: np.ndarray, bhx: np.ndarray, bhy: np.ndarray, bcos: np.ndarray, bsin: np.ndarray,
                             bx: np.ndarray, by: np.ndarray, blo: np.ndarray, bhi: np.ndarray, work: np.ndarray,
                             out: np.ndarray) -> None:
    """:func:`rectangle_rectangle_sdf` of rectangle A (centre (ax0, ay0), half sizes (hx, hy), ``yaw``) against the
    m rectangles of a :class:`_RectangleSet` (its arrays), into ``out`` (m,); ``work`` (2, 4) holds A's corners."""
    c = math.cos(yaw)
    s = math.sin(yaw)
    ax = work[0]
    ay = work[1]
    for j in range(4):  # A's corners, counter-clockwise (the signs of _SIGNS_X, _SIGNS_Y)
        ux = hx if j == 0 or j == 3 else -hx
        uy = hy if j < 2 else -hy
        ax[j] = ax0 + c * ux - s * uy
        ay[j] = ay0 + s * ux + c * uy
    for i in range(out.shape[0]):
        a_to_b = math.inf
        b_to_a = math.inf
        for j in range(4):
            a_to_b = min(a_to_b, _point_rectangle(ax[j], ay[j], cx[i], cy[i], bhx[i], bhy[i], bcos[i], bsin[i]))
            b_to_a = min(b_to_a, _point_rectangle(bx[i, j], by[i, j], ax0, ay0, hx, hy, c, s))
        overlap = math.inf
        for axis in range(2):  # A's edge normals (c, s), (-s, c): project B's corners
            nx = c if axis == 0 else -s
            ny = s if axis == 0 else c
            pa_lo = math.inf
            pa_hi = -math.inf
            pb_lo = math.inf
            pb_hi = -math.inf
            for j in range(4):
                pa = nx * ax[j] + ny * ay[j]
                pb = nx * bx[i, j] + ny * by[i, j]
                pa_lo, pa_hi = min(pa_lo, pa), max(pa_hi, pa)
                pb_lo, pb_hi = min(pb_lo, pb), max(pb_hi, pb)
            overlap = min(overlap, min(pa_hi - pb_lo, pb_hi - pa_lo))
        for axis in range(2):  # B's edge normals: project A's corners
            nx = bcos[i] if axis == 0 else -bsin[i]
            ny = bsin[i] if axis == 0 else bcos[i]
            pa_lo = math.inf
            pa_hi = -math.inf
            for j in range(4):
                pa = nx * ax[j] + ny * ay[j]
                pa_lo, pa_hi = min(pa_lo, pa), max(pa_hi, pa)
            overlap = min(overlap, min(pa_hi - blo[i, axis], bhi[i, axis] - pa_lo))
        out[i] = -overlap if overlap > 0.0 else min(a_to_b, b_to_a)


@dataclass(frozen=True)
class Clearance:
    """Signed distances [m] from the footprint to each obstacle cross-section (``names`` in the same order), and
    the smallest (``inf`` with no obstacle in the band)."""

    distances: np.ndarray
    names: tuple[str, ...]

    @property
    def min_distance(self) -> float:
        return float(self.distances.min()) if self.distances.size else float("inf")

    @property
    def nearest(self) -> str | None:
        return self.names[int(np.argmin(self.distances))] if self.distances.size else None


class FootprintClearance:
    """2D signed clearance between a base footprint and a scene's cross-section over a height band.

    :meth:`min_distance` is the per-tick form (the ground truth of every closed-loop tick): one compiled call
    (:func:`_footprint_distances`) into a buffer kept between calls."""

    def __init__(self, footprint: Footprint, scene: Scene, band: tuple[float, float] = BASE_BAND):
        self.footprint = footprint
        self.band = band
        self.section = scene.cross_section(*band)
        sec = self.section
        self._rects = _RectangleSet(sec.rect_center, sec.rect_half, sec.rect_yaw)
        self._circ = (sec.circ_center[:, 0].copy(), sec.circ_center[:, 1].copy(), sec.circ_radius.copy())
        if footprint.kind == "circle":
            self._params = (CIRCLE, float(footprint.radius), float(footprint.radius))
        else:
            self._params = (RECTANGLE, footprint.size[0] / 2, footprint.size[1] / 2)
        self._center = (float(footprint.center[0]), float(footprint.center[1]))
        self._work = np.empty((2, 4))
        self._out = np.empty(len(sec.names))

    def _evaluate(self, x: float, y: float, yaw: float) -> float:
        r, (ccx, ccy, cr) = self._rects, self._circ
        kind, a, b = self._params
        return _footprint_distances(float(x), float(y), float(yaw), kind, self._center[0], self._center[1], a, b,
                                    r.cx, r.cy, r.hx, r.hy, r.cos, r.sin, r.x, r.y, r.lo, r.hi, ccx, ccy, cr,
                                    self._work, self._out)

    def __call__(self, x: float, y: float, yaw: float) -> Clearance:
        """Clearance with ``base_link`` at (x, y [m], yaw [rad]) in the world."""
        self._evaluate(x, y, yaw)
        return Clearance(self._out.copy(), self.section.names)

    def min_distance(self, x: float, y: float, yaw: float) -> float:
        """The smallest signed distance [m] with ``base_link`` at (x, y [m], yaw [rad]) (``inf`` without obstacles
        in the band): ``self(x, y, yaw).min_distance`` without allocating."""
        return self._evaluate(x, y, yaw)


#: footprint kinds of :func:`_footprint_distances`
RECTANGLE, CIRCLE = 0, 1


@kernel
def _footprint_distances(x: float, y: float, yaw: float, kind: int, fcx: float, fcy: float, a: float, b: float,
                         cx: np.ndarray, cy: np.ndarray, bhx: np.ndarray, bhy: np.ndarray, bcos: np.ndarray,
                         bsin: np.ndarray, bx: np.ndarray, by: np.ndarray, blo: np.ndarray, bhi: np.ndarray,
                         ccx: np.ndarray, ccy: np.ndarray, cr: np.ndarray, work: np.ndarray,
                         out: np.ndarray) -> float:
    """Signed distances [m] of the footprint (``kind`` RECTANGLE: half sizes a, b; CIRCLE: radius a; centre (fcx,
    fcy) in ``base_link``) with ``base_link`` at (x, y, yaw) to the m rectangles (a :class:`_RectangleSet`'s arrays)
    then the k circles (centres ccx, ccy, radii cr) of a cross-section, into ``out`` (m + k,); returns their
    minimum (``inf`` for none, NaN if one is NaN). Rectangle footprint: :func:`_rectangle_footprint_sdf` and the
    point-rectangle distance of each circle's centre minus its radius; circle footprint: the point-rectangle
    distance of its centre minus its radius, and |c1 - c2| - r1 - r2."""
    c = math.cos(yaw)
    s = math.sin(yaw)
    ox = x + c * fcx - s * fcy
    oy = y + s * fcx + c * fcy
    m = cx.shape[0]
    if kind == CIRCLE:
        for i in range(m):
            out[i] = _point_rectangle(ox, oy, cx[i], cy[i], bhx[i], bhy[i], bcos[i], bsin[i]) - a
        for i in range(ccx.shape[0]):
            out[m + i] = math.hypot(ccx[i] - ox, ccy[i] - oy) - cr[i] - a
    else:
        _rectangle_footprint_sdf(ox, oy, a, b, yaw, cx, cy, bhx, bhy, bcos, bsin, bx, by, blo, bhi, work, out[:m])
        for i in range(ccx.shape[0]):
            out[m + i] = _point_rectangle(ccx[i], ccy[i], ox, oy, a, b, c, s) - cr[i]
    best = math.inf
    for i in range(out.shape[0]):
        if out[i] < best or math.isnan(out[i]):
            best = out[i]
    return best


@dataclass(frozen=True)
class GroupDistance:
    """The closest pair of one link group: signed distance [m] (negative = penetration), the robot link and the
    obstacle, and the nearest points on each in the world frame."""

    group: str
    distance: float
    link: str
    obstacle: str
    point_robot: np.ndarray
    point_obstacle: np.ndarray


def _world_aabb(center: np.ndarray, half: np.ndarray, T: np.ndarray, out_lo: np.ndarray, out_hi: np.ndarray
                ) -> None:
    """World axis-aligned boxes of local boxes (centres (n, 3), half sizes (n, 3)) placed at the homogeneous
    transforms T (n, 4, 4): centre R c + t, half sizes |R| h."""
    R = T[:, :3, :3]
    c = np.einsum("nij,nj->ni", R, center) + T[:, :3, 3]
    h = np.einsum("nij,nj->ni", np.abs(R), half)
    np.subtract(c, h, out=out_lo)
    np.add(c, h, out=out_hi)


@kernel
def _pair_bounds(T: np.ndarray, center: np.ndarray, half: np.ndarray, obs_lo: np.ndarray, obs_hi: np.ndarray,
                 work: np.ndarray, out: np.ndarray) -> None:
    """Lower bounds ``out`` (n, m) [m] of the distances between n local boxes (centres, half sizes (n, 3)) placed
    at the homogeneous transforms T (n, 4, 4) and m world-axis-aligned boxes [obs_lo, obs_hi] (m, 3): the gap
    between their world-axis-aligned boxes (:func:`_world_aabb`: centre R c + t, half sizes |R| h), |max(lo_o -
    hi, lo - hi_o, 0)|."""
    lo = work[0]  # (2, 3): the placed box's world bounds (no allocation a call)
    hi = work[1]
    for i in range(T.shape[0]):
        for a in range(3):  # 3-term sums in the order of numpy's einsum here, (x0 + x2) + x1
            c = T[i, a, 0] * center[i, 0] + T[i, a, 2] * center[i, 2] + T[i, a, 1] * center[i, 1] + T[i, a, 3]
            h = abs(T[i, a, 0]) * half[i, 0] + abs(T[i, a, 2]) * half[i, 2] + abs(T[i, a, 1]) * half[i, 1]
            lo[a] = c - h
            hi[a] = c + h
        for k in range(obs_lo.shape[0]):
            gx = max(max(obs_lo[k, 0] - hi[0], lo[0] - obs_hi[k, 0]), 0.0)
            gy = max(max(obs_lo[k, 1] - hi[1], lo[1] - obs_hi[k, 1]), 0.0)
            gz = max(max(obs_lo[k, 2] - hi[2], lo[2] - obs_hi[k, 2]), 0.0)
            out[i, k] = math.sqrt(gx * gx + gz * gz + gy * gy)


@kernel
def _visit_order(bounds: np.ndarray, pairs: np.ndarray, sub: np.ndarray, order: np.ndarray,
                 scratch: np.ndarray) -> None:
    """The bounds of ``pairs`` (flat indices into ``bounds``) into ``sub`` and their ascending order into
    ``order``, ties by position (a stable bottom-up merge sort through ``scratch``)."""
    n = pairs.shape[0]
    for k in range(n):
        sub[k] = bounds[pairs[k]]
        order[k] = k
    width = 1
    src, dst = order, scratch
    swapped = False
    while width < n:
        for lo in range(0, n, 2 * width):
            mid = min(lo + width, n)
            hi = min(lo + 2 * width, n)
            i, j = lo, mid
            for k in range(lo, hi):
                if i < mid and (j >= hi or sub[src[i]] <= sub[src[j]]):
                    dst[k] = src[i]
                    i += 1
                else:
                    dst[k] = src[j]
                    j += 1
        src, dst = dst, src
        swapped = not swapped
        width *= 2
    if swapped:  # element by element: a slice assignment compiles numba's shape-error message (2.7 s, measured)
        for k in range(order.shape[0]):
            order[k] = scratch[k]


class CollisionDistances:
    """3D distances between a :class:`~wbqp.robots.RobotModel`'s collision shapes and a scene, with coal.

    Build once per (robot, scene); :meth:`__call__` and :meth:`group_minima` evaluate a configuration with the
    bounding-box culling of the module doc; :meth:`pair_distances` asks coal for every pair (the reference). Holds
    its own pinocchio data, so the robot's ``pin_data`` is left untouched.
    """

    def __init__(self, robot: Any, scene: Scene):
        import pinocchio as pin

        self._pin = pin
        self.robot = robot
        model = robot.pin_model
        self.geom_model = robot.collision_model.copy()
        n_robot = self.geom_model.ngeoms
        arm_ids = {model.getJointId(n) for n in robot.arm_joints}
        self.groups: list[str] = []
        self.links: list[str] = []
        for obj in self.geom_model.geometryObjects:
            moved_by_arm = any(j in arm_ids for j in model.supports[obj.parentJoint])
            self.groups.append("arm" if moved_by_arm else "base")
            self.links.append(model.frames[obj.parentFrame].name)
        self.obstacles = add_scene_geometry(self.geom_model, scene)
        n_obs = len(self.obstacles)
        for i in range(n_robot):  # pair index i * n_obstacles + k
            for k in range(n_obs):
                self.geom_model.addCollisionPair(pin.CollisionPair(i, n_robot + k))
        self.geom_data = self.geom_model.createData()
        self._data = model.createData()
        centers, halves = [], []
        for obj in self.geom_model.geometryObjects:
            obj.geometry.computeLocalAABB()
            box = obj.geometry.aabb_local
            lo, hi = np.array(box.min_), np.array(box.max_)
            centers.append((lo + hi) / 2)
            halves.append((hi - lo) / 2)
        self._center, self._half = np.array(centers).reshape(-1, 3), np.array(halves).reshape(-1, 3)
        self._center_robot, self._half_robot = self._center[:n_robot].copy(), self._half[:n_robot].copy()
        self._box = np.empty((2, 3))
        self._obs_lo, self._obs_hi = np.empty((n_obs, 3)), np.empty((n_obs, 3))
        placements = [self.geom_model.geometryObjects[n_robot + k].placement.homogeneous for k in range(n_obs)]
        _world_aabb(self._center[n_robot:], self._half[n_robot:], np.array(placements).reshape(-1, 4, 4),
                    self._obs_lo, self._obs_hi)
        self._T = np.empty((n_robot, 4, 4))
        #: the robot shapes' world placements: live proxies of geom_data.oMg's elements (indexing the vector from
        #: Python costs a microsecond per element; updateGeometryPlacements writes them in place)
        self._placements = list(self.geom_data.oMg)[:n_robot]
        self._rows = {g: np.array([i for i, gi in enumerate(self.groups) if gi == g], dtype=int)
                      for g in ("base", "arm")}
        self._bound = np.empty((n_robot, n_obs))
        #: per group: its pair indices (i * n_obstacles + k, row-major over its shapes) and the buffers of
        #: :func:`_visit_order` (the bounds of those pairs, their visiting order, scratch)
        self._visit = {}
        for g, rows in self._rows.items():
            pairs = (rows[:, None] * n_obs + np.arange(n_obs)[None, :]).reshape(-1).astype(np.int64)
            self._visit[g] = (pairs, np.empty(pairs.size), np.empty(pairs.size, np.int64),
                              np.empty(pairs.size, np.int64))
        #: coal queries of the last evaluation (for the benchmark)
        self.queries = 0

    def _place(self, q: np.ndarray) -> None:
        pin = self._pin
        pin.forwardKinematics(self.robot.pin_model, self._data, self.robot.to_pin(np.asarray(q, dtype=float)))
        pin.updateGeometryPlacements(self.robot.pin_model, self._data, self.geom_model, self.geom_data)

    def pair_distances(self, q: np.ndarray) -> np.ndarray:
        """Signed distances (n_robot_shapes, n_obstacles) [m] at the public configuration ``q``, every pair by
        coal."""
        pin = self._pin
        pin.computeDistances(self.robot.pin_model, self._data, self.geom_model, self.geom_data,
                             self.robot.to_pin(np.asarray(q, dtype=float)))
        results = self.geom_data.distanceResults
        return np.array([r.min_distance for r in results]).reshape(len(self.groups), len(self.obstacles))

    def _bounds(self) -> np.ndarray:
        """Lower bounds (n_robot_shapes, n_obstacles) [m] of the pair distances at the placed configuration: the
        gap between the world-axis-aligned boxes (0 where they overlap), into a buffer kept between calls."""
        for i, M in enumerate(self._placements):
            self._T[i] = M.homogeneous
        _pair_bounds(self._T, self._center_robot, self._half_robot, self._obs_lo, self._obs_hi, self._box, self._bound)
        return self._bound

    def _group_min(self, bounds: np.ndarray, group: str) -> tuple[float, int]:
        """(smallest signed distance [m], its pair index) of one link group, exact, visiting pairs by bound (in
        the order of a stable sort, :func:`_visit_order`)."""
        pairs, sub, order, scratch = self._visit[group]
        if pairs.size == 0:
            return float("inf"), -1
        _visit_order(bounds.reshape(-1), pairs, sub, order, scratch)
        best, best_pair = float("inf"), -1
        for flat in order:
            bound = sub[flat]
            if bound > 0.0 and bound >= best:  # overlapping boxes bound no penetration depth: always asked
                break
            pair = int(pairs[flat])
            d = self._pin.computeDistance(self.geom_model, self.geom_data, pair).min_distance
            self.queries += 1
            if d < best:
                best, best_pair = float(d), pair
        return best, best_pair

    def has_group(self, group: str) -> bool:
        """Whether the robot has collision shapes in ``group`` (``base`` or ``arm``)."""
        return bool(self._rows[group].size)

    def group_minima(self, q: np.ndarray) -> tuple[float, float]:
        """(base, arm) smallest signed distances [m] at ``q`` (``inf`` for an empty group or scene)."""
        self._place(q)
        bounds = self._bounds()
        self.queries = 0
        return self._group_min(bounds, "base")[0], self._group_min(bounds, "arm")[0]

    def __call__(self, q: np.ndarray) -> dict[str, GroupDistance]:
        """The closest pair of each link group present (``base``, ``arm``) at ``q``; empty for an empty scene."""
        result: dict[str, GroupDistance] = {}
        if not self.obstacles:
            return result
        self._place(q)
        bounds = self._bounds()
        self.queries = 0
        n_obs = len(self.obstacles)
        for group in ("base", "arm"):
            d, pair = self._group_min(bounds, group)
            if pair < 0:
                continue
            res = self.geom_data.distanceResults[pair]
            i, k = divmod(pair, n_obs)
            result[group] = GroupDistance(group, d, self.links[i], self.obstacles[k],
                                          np.array(res.getNearestPoint1()), np.array(res.getNearestPoint2()))
        return result


def ground_truth_clearance(robot: Any, scene: Scene) -> Any:
    """Per-tick ground truth for the experiments: ``clearance(q) -> (base, arm)`` [m], signed: coal's ``base`` and
    ``arm`` groups, every collision shape of the robot against every primitive of the scene at any height, and the
    robot's footprint (the one its YAML declares, which the base dampers protect) over :data:`BASE_BAND`: the base
    clearance is the smaller of the two. So a base whose URDF holds only an arm's mount at its root (a Panda on a
    0.60 x 0.50 m planar base: the root ``panda_link0`` is a 0.2 m mesh) is measured by its footprint, and a slab
    through the HSR's torso at 0.4 m, above the footprint band, by coal."""
    coll = CollisionDistances(robot, scene)
    foot = FootprintClearance(robot.footprint, scene)
    shapes = coll.has_group("base")

    def clearance(q: np.ndarray) -> tuple[float, float]:
        base, arm = coll.group_minima(q)
        floor = foot.min_distance(q[0], q[1], q[2])
        return (min(base, floor) if shapes else floor), arm

    return clearance
