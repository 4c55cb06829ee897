"""Arm-obstacle velocity dampers against a known scene (a map), wbqp's addition to SPEC 5.

SPEC 5 constrains only the base, from the laser scan; a planar base laser cannot see a table top, so nothing kept the
arm's links out of it (the HSR's upper arm met the high table in ``hsr_pick_place``). With the scene known (the
experiment's map, in the odom frame the controller believes), every collision shape of the robot that an arm joint
moves is kept away from every scene primitive by the same velocity damper as the base's, written on the separating
plane of each close pair (shape, primitive):

    d_k' = -n^T J_s qd >= -xi (d_k - d_s) / (d_i - d_s),      d_k = n^T (p_o - s)  for each support point s,

with coal's signed distance d of the pair, its witness points p_r (robot) and p_o (obstacle) and its unit normal n
from the robot shape towards the obstacle (n^T (p_o - p_r) = d, also when they overlap). The support points s are the
robot witness p_r (d_k = d) and the shape's points that are extreme towards the plane: a box's 8 vertices, 4 points on
each rim of a cylinder (towards n, opposite and at +-90 degrees); a sphere or another shape has the witness alone. A
single witness is not enough: a box or cylinder face parallel to the obstacle's has no unique witness point, and the
QP then turns a corner into the obstacle while the witness row allows it (measured: the HSR's palm went 7 cm into a
table it was pushed against). J_s is the 3 x nv world-aligned Jacobian of the point s fixed to the shape's parent
joint: J_s = J_v - [s - o]x J_w (o the joint origin). Rows G qd <= h with G = n^T J_s and
h = xi (d_k - d_s) / (d_i - d_s); the ``max_rows`` with the smallest d_k below d_i. Pairs whose bounding spheres are
farther apart than d_i are skipped before coal is called.

The rows are ``relaxable``: the resolver's slack fallback relaxes them when they cannot all be met (a link starting
inside d_s), like the base dampers. Without a scene (``set_scene`` never called, or an empty scene) there are no
rows. The distances use the believed configuration: odometry drift moves the map relative to the true robot, so
d_s must cover it (docs/qp.md).

What the base laser sees (``source`` "scan" or "both"; for robots without a map): a planar laser measures where
an obstacle crosses its plane, not how tall it is, so each scan point (the base dampers' points of the tick:
the obstacle grid's points near the base: the context's ``scan_points``) stands for a vertical prism from the
floor to ``scan_height`` [m] (a wall, a box, a table leg), modelled as a vertical segment (a capsule of radius
``SCAN_RADIUS``) from z = 0 to z = ``scan_height``: a link is kept d_s away from every such segment near it by the
same rows (witness and support points). Per shape, the ``SCAN_PER_SHAPE`` segments nearest by a bounding-sphere
test within d_i are measured with coal, and the closest of them gives the shape's rows (the support points cover
the rest of a flat obstacle's face). An obstacle lower than ``scan_height`` then also blocks the arm above it
(sound, not tight); one taller than it is not guarded above ``scan_height``.

With ``source`` "both" and a known map, a scan point that a map primitive explains needs no prism: the point lies
within ``map_tolerance`` [m] of the primitive's cross-section at the laser's height (a rotated rectangle for a box, a
circle for a cylinder; :meth:`Scene.cross_section`), so the laser saw that primitive, and the map gives its true
height (its own rows keep the arm away from it: a 0.25 m wall no longer blocks the arm reaching over it). A point no
primitive explains (an obstacle missing from the map, a person) keeps the conservative prism. The tolerance covers
the scan's noise and the odometry drift between the believed hits and the map (both in the believed odom frame).
"""

from __future__ import annotations

import math

import numpy as np
import pinocchio as pin

#: the sources of the arm rows: the known scene (map), the laser's points as vertical prisms, or both
SOURCES = ("scene", "scan", "both")
#: radius [m] of the capsule that stands for one scan point's prism
SCAN_RADIUS = 0.005
#: scan prisms measured per robot shape and tick (the nearest by a bounding-sphere test); the closest one gives
#: the shape's rows (its witness and support points)
SCAN_PER_SHAPE = 3
#: default distance [m] within which a map primitive's cross-section at the laser's height explains a scan point
MAP_TOLERANCE = 0.03
#: the most rows ``max_rows`` may ask for (every link against every obstacle of a big scene)
MAX_ROWS = 10_000

from wbqp.errors import InputError
from wbqp.tasks.base import DamperInfo, Inequality, RowConstraint, TickContext, n_columns
from wbqp.tasks.base_obstacle_damper import damper_gain
from wbqp.tasks.manipulability_task import cross_columns


def _radius(shape) -> float:
    """Radius of a sphere about the shape's origin containing it (its local AABB's half diagonal)."""
    shape.computeLocalAABB()
    box = shape.aabb_local
    corner = np.maximum(np.abs(np.asarray(box.min_)), np.abs(np.asarray(box.max_)))
    return float(np.linalg.norm(corner))


class ArmObstacleDamper(DamperInfo, RowConstraint):
    """The arm-obstacle constraint over a known scene (module docstring).

    Parameters: ``d_s`` safety distance [m], ``d_i`` influence distance [m] (> d_s), ``xi`` damper gain [m/s]
    (approach speed allowed at d_i), ``max_rows`` rows at most (the closest pairs), ``links`` the links whose shapes
    count (default: every shape an arm joint moves), ``source`` and ``scan_height`` [m] (module docstring). The
    scan points of the tick are the context's ``scan_points`` (those of the base damper, which comes first in
    precedence) when set, else the resolver input's ``obstacle_points``; with a scan source, ``scan_reach`` says how
    far from the base they are read (:meth:`horizon` + d_i + the prism's radius), for the base damper's
    obstacle grid.
    ``d_min`` holds the smallest distance of the tick (inf without candidate pairs); ``closest`` its (link,
    obstacle) names.

    YAML section ``arm_obstacles``: the parameters above and ``relaxable`` (default true).
    """

    kind = "arm_obstacles"
    keys = ("d_s", "d_i", "xi", "max_rows", "links", "source", "scan_height", "map_tolerance", "relaxable")
    precedence = 50
    relaxable = True
    info_key = "d_arm"  #: the resolver reports d_min as info["d_arm"]

    @classmethod
    def from_node(cls, node, robot, cols: slice, built: list) -> ArmObstacleDamper:
        from wbqp.errors import InputError as _InputError

        node.check_keys(cls.keys)
        d_s = node.number("d_s", 0.02, quantity="length")
        d_i = node.number("d_i", 0.15, quantity="length")
        if d_i <= d_s:
            raise node.error("d_i", f"a distance > d_s = {d_s}")
        links = node.strings("links") if "links" in node else None
        try:
            return cls(robot, cols, d_s=d_s, d_i=d_i, xi=node.number("xi", 0.1, min=0, strict_min=True, quantity="speed"),
                       max_rows=node.integer("max_rows", 12, min=1, max=MAX_ROWS), links=links,
                       source=node.string("source", "scene", choices=SOURCES),
                       scan_height=node.number("scan_height", 1.0, min=0, strict_min=True, quantity="length"),
                       map_tolerance=node.number("map_tolerance", MAP_TOLERANCE, quantity="length"),
                       relaxable=node.boolean("relaxable", True))
        except _InputError as exc:
            raise node.error("links" if "links" in str(exc) else None, str(exc)) from None

    def __init__(self, robot, cols: slice, *, d_s: float = 0.02, d_i: float = 0.15, xi: float = 0.1,
                 max_rows: int = 12, links: list[str] | None = None, source: str = "scene",
                 scan_height: float = 1.0, map_tolerance: float = MAP_TOLERANCE,
                 relaxable: bool = True, name: str = "arm_obstacles"):
        if not 0.0 <= d_s < d_i:
            raise InputError(f"constraint {name}: need 0 <= d_s < d_i, got d_s={d_s}, d_i={d_i}")
        if xi <= 0 or max_rows < 1:
            raise InputError(f"constraint {name}: need xi > 0 and max_rows >= 1, got xi={xi}, max_rows={max_rows}")
        if source not in SOURCES or not scan_height > 0.0:
            raise InputError(f"constraint {name}: need source in {SOURCES} and scan_height > 0, got {source!r}, "
                             f"{scan_height}")
        if not map_tolerance >= 0.0:
            raise InputError(f"constraint {name}: need map_tolerance >= 0, got {map_tolerance}")
        self.source, self.scan_height = source, float(scan_height)
        self.relaxable = bool(relaxable)
        self.map_tolerance = float(map_tolerance)
        self._section = None  # the map's cross-section at the laser's height (source "both" with a map)
        self.name, self.robot, self.cols = name, robot, cols
        self.d_s, self.d_i, self.xi, self.max_rows = float(d_s), float(d_i), float(xi), int(max_rows)
        self._gain = damper_gain(self.xi, self.d_s, self.d_i)
        self._kind: list[str] = []
        model = robot.pin_model
        arm_ids = {model.getJointId(j) for j in robot.arm_joints}
        known = {model.frames[o.parentFrame].name for o in robot.collision_model.geometryObjects}
        if links is not None:
            unknown = sorted(set(links) - known)
            if unknown:
                raise InputError(f"constraint {name}: links {unknown} have no collision shape "
                                 f"(links with shapes: {', '.join(sorted(known))})")
        self._shapes = [i for i, o in enumerate(robot.collision_model.geometryObjects)
                        if any(j in arm_ids for j in model.supports[o.parentJoint])
                        and (links is None or model.frames[o.parentFrame].name in links)]
        if not self._shapes:
            raise InputError(f"constraint {name}: the robot has no collision shape moved by an arm joint")
        n = n_columns(robot, cols)
        self._G = np.zeros((self.max_rows, n))
        self._h = np.zeros(self.max_rows)
        self.d_min = math.inf
        self.closest: tuple[str, str] | None = None
        self._pairs: list[int] = []
        #: the rows of the last tick: (d_k, shape index, support point (world), normal) each
        self.support: list[tuple[float, int, np.ndarray, np.ndarray]] = []
        self.scene = None
        self._gm = None
        if source != "scene":
            import coal

            self._prism = coal.Capsule(SCAN_RADIUS, self.scan_height)
            self._prism_req = coal.DistanceRequest()
            self._build(None)
            self.scan_reach = self.horizon() + self.d_i + SCAN_RADIUS  # the obstacle grid gives what rows reach

    def horizon(self) -> float:
        """An upper bound [m] of the distance from the base origin of any point of the damper's shapes, over every
        arm configuration: per shape, the lengths of the joint offsets along its chain (plus a prismatic joint's
        largest travel), its placement on its joint and its bounding radius."""
        robot = self.robot
        model = robot.pin_model
        gm = robot.collision_model.geometryObjects
        q_abs = np.maximum(np.abs(np.nan_to_num(robot.q_lower, posinf=0.0, neginf=0.0)),
                           np.abs(np.nan_to_num(robot.q_upper, posinf=0.0, neginf=0.0)))
        arm = {model.getJointId(j): 3 + k for k, j in enumerate(robot.arm_joints)}
        best = 0.0
        for i in self._shapes:
            o = gm[i]
            total = float(np.linalg.norm(o.placement.translation)) + _radius(o.geometry)
            for j in model.supports[o.parentJoint]:
                if j == 0 or model.joints[j].idx_v < 3:  # the universe and the planar base (the origin itself)
                    continue
                total += float(np.linalg.norm(model.jointPlacements[j].translation))
                if j in arm and model.joints[j].shortname().startswith("JointModelP"):
                    total += float(q_abs[arm[j]])
            best = max(best, total)
        return best

    # ------------------------------------------------------------------------------------------- the map
    def set_scene(self, scene, localised: bool = False) -> None:
        """Build the geometry for ``scene`` (:class:`~wbqp.world.Scene`, odom frame; None or empty: no rows from a
        map). With ``source`` "scan" the scene is not used unless the robot localises in it (``localised``: it is
        the robot's map): then the damper works as with "both", the map's primitives with their true height for
        the scan points they explain, prisms for the others."""
        use = self.source != "scan" or localised
        self._build(scene if use else None, both=self.source == "both" or (self.source == "scan" and localised))

    def _build(self, scene, both: bool = False) -> None:
        """The robot shapes and the scene's primitives as a pinocchio geometry model, with their pairs."""
        import coal

        from wbqp.world.geometry import add_scene_geometry

        robot = self.robot
        self.scene = scene
        self._section = _laser_section(robot, scene) if both else None
        prims = list(scene.primitives()) if scene is not None else []
        gm = pin.GeometryModel()
        src = robot.collision_model.geometryObjects
        for i in self._shapes:
            gm.addGeometryObject(src[i].copy())
        self._links = [robot.pin_model.frames[src[i].parentFrame].name for i in self._shapes]
        self._obstacles = add_scene_geometry(gm, scene)
        ns = len(self._shapes)
        for i in range(ns):  # pair index i * n_obstacles + k
            for k in range(len(prims)):
                gm.addCollisionPair(pin.CollisionPair(i, ns + k))
        self._gm, self._gd = gm, gm.createData()
        self._joint = [o.parentJoint for o in gm.geometryObjects[:ns]]
        self._r_shape = np.array([_radius(o.geometry) for o in gm.geometryObjects[:ns]])
        self._r_obs = np.array([_radius(o.geometry) for o in gm.geometryObjects[ns:]])
        self._c_obs = np.array([p.center for p in prims], dtype=float).reshape(-1, 3)
        self._pairs = list(range(ns * len(prims)))
        self._reach = self._r_shape[:, None] + self._r_obs[None, :] + self.d_i  # centre distance beyond: skip
        self._kind, self._box_vertices = [], []
        signs = np.array([[sx, sy, sz] for sx in (-1, 1) for sy in (-1, 1) for sz in (-1, 1)], dtype=float)
        for o in gm.geometryObjects[:ns]:
            g = o.geometry
            kind = "box" if isinstance(g, coal.Box) else ("cylinder" if isinstance(g, coal.Cylinder) else "other")
            self._kind.append(kind)
            self._box_vertices.append(signs * np.asarray(g.halfSide) if kind == "box" else None)

    # ---------------------------------------------------------------------------------------- each tick
    def pair_distances(self) -> list[tuple[float, int, np.ndarray, np.ndarray, np.ndarray]]:
        """(d, pair index, robot witness p_r, obstacle witness p_o, unit normal robot -> obstacle) of the candidate
        pairs within d_i at the configuration of the robot's last ``update``, closest first."""
        robot = self.robot
        gm, gd = self._gm, self._gd
        pin.updateGeometryPlacements(robot.pin_model, robot.pin_data, gm, gd)
        ns, no = len(self._shapes), len(self._obstacles)
        c = np.array([gd.oMg[i].translation for i in range(ns)])
        dist = np.linalg.norm(c[:, None, :] - self._c_obs[None, :, :], axis=2)
        out = []
        for i, k in zip(*np.nonzero(dist < self._reach)):
            pair = int(i) * no + int(k)
            res = pin.computeDistance(gm, gd, pair)
            d = float(res.min_distance)
            if d < self.d_i:
                out.append((d, pair, np.array(res.getNearestPoint1()), np.array(res.getNearestPoint2()),
                            np.array(res.normal)))
        out.sort(key=lambda t: t[0])
        return out

    def support_points(self, i: int, n: np.ndarray) -> np.ndarray:
        """The points (m, 3), world, of robot shape ``i`` (its index among the damper's shapes) that are extreme
        towards a plane of normal ``n`` (module docstring); (0, 3) for a sphere or another shape."""
        M = self._gd.oMg[i]
        geom = self._gm.geometryObjects[i].geometry
        R, t = M.rotation, M.translation
        if self._kind[i] == "box":
            return self._box_vertices[i] @ R.T + t
        if self._kind[i] == "cylinder":
            nl = R.T @ n
            u = nl[:2] / max(float(np.hypot(nl[0], nl[1])), 1e-300)
            if not np.all(np.isfinite(u)) or float(np.hypot(u[0], u[1])) < 0.5:
                u = np.array([1.0, 0.0])  # the axis along n: the rims are parallel to the plane
            ring = np.array([u, -u, [-u[1], u[0]], [u[1], -u[0]]]) * geom.radius
            h = geom.halfLength
            local = np.vstack([np.c_[ring, np.full(4, h)], np.c_[ring, np.full(4, -h)]])
            return local @ R.T + t
        return np.zeros((0, 3))

    def scan_distances(self, points: np.ndarray) -> list[tuple[float, int, np.ndarray, np.ndarray, np.ndarray]]:
        """(d, shape index, robot witness, obstacle witness, unit normal robot -> obstacle) of the robot shapes
        against the scan prisms at the world points (k, 2) (module docstring), within d_i, at the geometry
        placements of the last update."""
        import coal

        if points.shape[0] == 0:
            return []
        gd, gm = self._gd, self._gm
        ns = len(self._shapes)
        c = np.array([gd.oMg[i].translation for i in range(ns)])
        centre = c[:, :2].mean(axis=0)  # one circle about every shape first: most scan points are far from the arm
        reach = float((np.hypot(*(c[:, :2] - centre).T) + self._r_shape).max()) + self.d_i + SCAN_RADIUS
        rel = points - centre
        points = points[np.einsum("ij,ij->i", rel, rel) < reach * reach]
        if points.shape[0] == 0:
            return []
        dh = np.hypot(c[:, None, 0] - points[None, :, 0], c[:, None, 1] - points[None, :, 1])
        dz = np.maximum(0.0, np.maximum(c[:, 2] - self.scan_height, -c[:, 2]))
        bound = np.hypot(dh, dz[:, None]) - self._r_shape[:, None] - SCAN_RADIUS
        out = []
        half = self.scan_height / 2.0
        for i in range(ns):
            near = np.flatnonzero(bound[i] < self.d_i)
            if near.shape[0] == 0:
                continue
            near = near[np.argsort(bound[i, near])[:SCAN_PER_SHAPE]]
            M = gd.oMg[i]
            tf = coal.Transform3s(M.rotation, M.translation)
            geom = gm.geometryObjects[i].geometry
            best, best_res = self.d_i, None
            for j in near:
                res = coal.DistanceResult()
                tp = coal.Transform3s(np.eye(3), np.array([points[j, 0], points[j, 1], half]))
                d = float(coal.distance(geom, tf, self._prism, tp, self._prism_req, res))
                if d < best:
                    best, best_res = d, res
            if best_res is not None:
                out.append((best, i, np.array(best_res.getNearestPoint1()), np.array(best_res.getNearestPoint2()),
                            np.array(best_res.normal)))
        return out

    def inequality(self, ctx: TickContext) -> Inequality:
        self.d_min, self.closest, self.support = math.inf, None, []
        scan = self.source != "scene"
        if not self._pairs and not scan:
            return Inequality(self._G[:0], self._h[:0])
        robot = self.robot
        data = robot.pin_data
        no = len(self._obstacles)
        # (d, shape, p_r, p_o, n, obstacle name) of every close pair: map primitives, then scan prisms
        pairs = [(d, pair // no, p_r, p_o, n, self._obstacles[pair % no])
                 for d, pair, p_r, p_o, n in (self.pair_distances() if self._pairs else [])]
        if scan:
            if not self._pairs:
                pin.updateGeometryPlacements(robot.pin_model, data, self._gm, self._gd)
            pts = ctx.scan_points if ctx.scan_points is not None else ctx.obstacle_points
            if self._section is not None and pts.shape[0]:
                pts = pts[~explained(pts, self._section, self.map_tolerance)]
            pairs += [(d, i, p_r, p_o, n, "scan") for d, i, p_r, p_o, n in self.scan_distances(pts)]
            pairs.sort(key=lambda t: t[0])
        if pairs:
            d, i, _, _, _, obstacle = pairs[0]
            self.d_min = d
            self.closest = (self._links[i], obstacle)
        cand = []  # (d_k, shape, point, normal) over the support points of every close pair
        for d, i, p_r, p_o, n, _ in pairs:
            cand.append((d, i, p_r, n))
            pts = self.support_points(i, n)
            if pts.shape[0]:
                dk = (p_o - pts) @ n
                for j in np.flatnonzero(dk < self.d_i):
                    if float(np.abs(pts[j] - p_r).max()) > 1e-9:
                        cand.append((float(dk[j]), i, pts[j], n))
        cand.sort(key=lambda t: t[0])
        cand = self.support = cand[:self.max_rows]
        k = len(cand)
        if k:  # G_r = n^T J_s = [n; off x n]^T [J_v; J_w], J_s = J_v - [off]x J_w (v_s = v_o + w x off)
            jids = [self._joint[c[1]] for c in cand]
            J = np.stack([robot.joint_jacobian_cached(j) for j in jids])  # (k, 6, nv)
            nrm = np.array([c[3] for c in cand])
            off = np.array([c[2] for c in cand]) - np.array([data.oMi[j].translation for j in jids])
            w = np.concatenate([nrm, cross_columns(off.T, nrm.T).T], axis=1)
            self._G[:k] = np.einsum("kc,kcn->kn", w, J)[:, self.cols]
            np.subtract([c[0] for c in cand], self.d_s, out=self._h[:k])
            self._gain = damper_gain(self.xi, self.d_s, self.d_i, ctx.dt)
            self._h[:k] *= self._gain
        return Inequality(self._G[:k], self._h[:k])


def _laser_section(robot, scene):
    """The map's cross-section (:class:`~wbqp.world.scene.CrossSection`) at the height of the robot's base laser, or
    None without a scanner, a map, or a primitive at that height."""
    if scene is None or robot.scanner is None:
        return None
    from wbqp.robots.scanner import scanner_mount

    section = scene.cross_section(scanner_mount(robot).z)
    return section if len(section) else None


def explained(points: np.ndarray, section, tol: float) -> np.ndarray:
    """Mask (k,) of the world points (k, 2) within ``tol`` [m] of a shape of the cross-section ``section`` (rotated
    rectangles, circles; inside counts): the points a map primitive explains (module docstring)."""
    from wbqp.world.geometry import point_rectangle_sdf

    px, py = points[:, :1], points[:, 1:]
    out = np.zeros(points.shape[0], bool)
    if section.rect_center.shape[0]:
        c, h = section.rect_center, section.rect_half
        d = point_rectangle_sdf(px, py, c[:, 0], c[:, 1], h[:, 0], h[:, 1], section.rect_yaw)
        out |= (d <= tol).any(axis=1)
    if section.circ_center.shape[0]:
        c = section.circ_center
        d = np.hypot(px - c[:, 0], py - c[:, 1]) - section.circ_radius
        out |= (d <= tol).any(axis=1)
    return out
