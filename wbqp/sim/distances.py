"""Ground-truth distances between the robot and the scene, for metrics (independent of the scanner).

Two measures, both signed (negative = penetration depth) and in metres:

* **Footprint clearance** (2D, :class:`FootprintClearance`): the base footprint (rectangle or circle in
  ``base_link``, placed at the base pose x, y, yaw) against the cross-section of every primitive whose z-range meets
  the base height band [z_low, z_high] (default :data:`BASE_BAND`: from the floor to just above the HSR's round
  base, so table legs count and table tops do not). Exact signed distances, vectorised over the obstacles:
  circle-circle |c1 - c2| - r1 - r2; circle-rectangle :func:`point_rectangle_sdf` (c) - r; rectangle-rectangle
  :func:`rectangle_rectangle_sdf`.
* **Collision-geometry distances** (3D, :class:`CollisionDistances`): every collision shape of the robot
  (pinocchio GeometryModel) against every scene primitive as a coal shape (Box, Cylinder), computed by coal through
  ``pinocchio.computeDistance``; the minimum is reported per link group: ``base`` (shapes whose parent joint is not
  moved by any arm joint, e.g. the youBot's ``arm_link_0`` mount) and ``arm`` (the others), with the link and the
  obstacle names and the two nearest points in the world. Every shape counts at any height. The minimum is exact
  but culled by bounding volumes: the gap between two world-axis-aligned bounding boxes is a lower bound of the
  shapes' distance, so the pairs are visited in the order of that bound and coal is asked only while the bound is
  below the best distance found (a mesh query costs milliseconds, a box gap a few microseconds).

The experiments' ground truth (:func:`ground_truth_clearance`) is coal's, per group, with the footprint's distance
over :data:`BASE_BAND` as a second measure of the base (the smaller one counts).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np

from wbqp.robots.spec import Footprint
from wbqp.world.geometry import add_scene_geometry, point_rectangle_sdf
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
    projections on n (exact for convex polygons in 2D).
    """
    return _rectangle_rectangle_sdf(np.asarray(a_center, dtype=float), np.asarray(a_half, dtype=float), a_yaw,
                                    _RectangleSet(b_center, b_half, b_yaw))


class _RectangleSet:
    """m rectangles with the quantities :func:`rectangle_rectangle_sdf` needs, computed once."""

    def __init__(self, center: np.ndarray, half: np.ndarray, yaw: np.ndarray):
        self.cx, self.cy, self.hx, self.hy = center[:, :1], center[:, 1:], half[:, :1], half[:, 1:]
        self.yaw = yaw[:, None]
        self.cos, self.sin = np.cos(self.yaw), np.sin(self.yaw)
        self.x, self.y = _rect_corners(center, half, yaw)  # (m, 4)
        self.px, self.py = self.cos * self.x + self.sin * self.y, self.cos * self.y - self.sin * self.x
        self.own_axes = ((self.px.min(axis=1), self.px.max(axis=1)), (self.py.min(axis=1), self.py.max(axis=1)))


def _rectangle_rectangle_sdf(a_center: np.ndarray, a_half: np.ndarray, a_yaw: float, b: _RectangleSet
                             ) -> np.ndarray:
    """:func:`rectangle_rectangle_sdf` against a precomputed :class:`_RectangleSet`."""
    ax, ay = _rect_corners(a_center.reshape(1, 2), a_half.reshape(1, 2), np.array([a_yaw]))  # (1, 4)
    a_to_b = point_rectangle_sdf(ax, ay, b.cx, b.cy, b.hx, b.hy, b.yaw).min(axis=1)
    b_to_a = point_rectangle_sdf(b.x, b.y, a_center[0], a_center[1], a_half[0], a_half[1], a_yaw).min(axis=1)
    ca, sa = np.cos(a_yaw), np.sin(a_yaw)
    overlap = np.full(b.x.shape[0], np.inf)
    for nx, ny in ((ca, sa), (-sa, ca)):  # A's edge normals: project B's corners
        pa, pb = nx * ax + ny * ay, nx * b.x + ny * b.y
        depth = np.minimum(pa.max() - pb.min(axis=1), pb.max(axis=1) - pa.min())
        np.minimum(overlap, depth, out=overlap)
    for (lo, hi), (nx, ny) in zip(b.own_axes, ((b.cos, b.sin), (-b.sin, b.cos))):  # B's normals: project A's
        pa = nx * ax + ny * ay
        depth = np.minimum(pa.max(axis=1) - lo, hi - pa.min(axis=1))
        np.minimum(overlap, depth, out=overlap)
    return np.where(overlap > 0.0, -overlap, np.minimum(a_to_b, b_to_a))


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
    """2D signed clearance between a base footprint and a scene's cross-section over a height band."""

    def __init__(self, footprint: Footprint, scene: Scene, band: tuple[float, float] = BASE_BAND):
        self.footprint = footprint
        self.band = band
        self.section = scene.cross_section(*band)
        self._rects = _RectangleSet(self.section.rect_center, self.section.rect_half, self.section.rect_yaw)

    def __call__(self, x: float, y: float, yaw: float) -> Clearance:
        """Clearance with ``base_link`` at (x, y [m], yaw [rad]) in the world."""
        fp, sec = self.footprint, self.section
        c, s = np.cos(yaw), np.sin(yaw)
        centre = np.array([x + c * fp.center[0] - s * fp.center[1], y + s * fp.center[0] + c * fp.center[1]])
        rc, rh, cc = sec.rect_center, sec.rect_half, sec.circ_center
        if fp.kind == "circle":
            to_rect = point_rectangle_sdf(centre[0], centre[1], rc[:, 0], rc[:, 1], rh[:, 0], rh[:, 1],
                                          sec.rect_yaw) - fp.radius
            to_circ = np.hypot(cc[:, 0] - centre[0], cc[:, 1] - centre[1]) - sec.circ_radius - fp.radius
        else:
            hx, hy = fp.size[0] / 2, fp.size[1] / 2
            to_rect = _rectangle_rectangle_sdf(centre, np.array([hx, hy]), yaw, self._rects)
            to_circ = point_rectangle_sdf(cc[:, 0], cc[:, 1], centre[0], centre[1], hx, hy, yaw) - sec.circ_radius
        return Clearance(np.concatenate((to_rect, to_circ)), sec.names)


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
        self._lo, self._hi = np.empty((n_robot, 3)), np.empty((n_robot, 3))
        self._obs_lo, self._obs_hi = np.empty((n_obs, 3)), np.empty((n_obs, 3))
        placements = [self.geom_model.geometryObjects[n_robot + k].placement.homogeneous for k in range(n_obs)]
        _world_aabb(self._center[n_robot:], self._half[n_robot:], np.array(placements).reshape(-1, 4, 4),
                    self._obs_lo, self._obs_hi)
        self._T = np.empty((n_robot, 4, 4))
        self._rows = {g: np.array([i for i, gi in enumerate(self.groups) if gi == g], dtype=int)
                      for g in ("base", "arm")}
        self._gap = np.empty((n_robot, n_obs, 3))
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
        gap between the world-axis-aligned boxes (0 where they overlap)."""
        n_robot = len(self.groups)
        for i, M in enumerate(self.geom_data.oMg[:n_robot]):
            self._T[i] = M.homogeneous
        _world_aabb(self._center[:n_robot], self._half[:n_robot], self._T, self._lo, self._hi)
        gap = self._gap
        np.subtract(self._obs_lo[None, :, :], self._hi[:, None, :], out=gap)
        np.maximum(gap, self._lo[:, None, :] - self._obs_hi[None, :, :], out=gap)
        np.maximum(gap, 0.0, out=gap)
        return np.sqrt(np.einsum("ijk,ijk->ij", gap, gap))

    def _group_min(self, bounds: np.ndarray, group: str) -> tuple[float, int]:
        """(smallest signed distance [m], its pair index) of one link group, exact, visiting pairs by bound."""
        rows = self._rows[group]
        n_obs = len(self.obstacles)
        if rows.size == 0 or n_obs == 0:
            return float("inf"), -1
        sub = bounds[rows].ravel()
        best, best_pair = float("inf"), -1
        for flat in np.argsort(sub, kind="stable"):
            if sub[flat] > 0.0 and sub[flat] >= best:  # overlapping boxes bound no penetration depth: always asked
                break
            pair = int(rows[flat // n_obs]) * n_obs + int(flat % n_obs)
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
        floor = foot(q[0], q[1], q[2]).min_distance
        return (min(base, floor) if shapes else floor), arm

    return clearance
