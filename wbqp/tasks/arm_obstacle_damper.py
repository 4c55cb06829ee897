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
h = xi (d_k - d_s) / (d_i - d_s); the ``max_rows`` with the smallest d_k below d_i.

Broad phase: only the pairs that can come within d_i this tick reach coal. Each robot shape lies in the sphere of its
bounding radius about its origin; a compiled kernel places these spheres (the arm's own forward kinematics from the
public q, :func:`arm_placements`) and measures each against each scene primitive as it is (the exact distance from a
point to a box or a vertical cylinder) and against each scan prism; a pair whose sphere is farther than
d_i + ``BROAD_MARGIN`` goes no further, as its shapes are at least that far apart. The margin covers coal's tolerance
and the round-off of the two kinematics: a pair coal would find within d_i is never dropped (the kernel's
kinematics is checked against pinocchio's when the damper is built; a robot whose arm joints it does not model
skips the cut and sends every pair to coal). ``broad_phase`` False sends every pair to coal (the reference the
tests compare with). The support points, the candidates' order and the rows are a kernel too
(:func:`support_rows`), over buffers allocated when the scene is set.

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
#: [m] added to d_i in the broad phase (module docstring): coal's distance tolerance and the round-off of the
#: kernel's kinematics, far below it
BROAD_MARGIN = 1e-3
#: the joint models the broad phase's kinematics knows: revolute (axis), prismatic (axis)
_REVOLUTE = {"JointModelRX": (1.0, 0.0, 0.0), "JointModelRY": (0.0, 1.0, 0.0), "JointModelRZ": (0.0, 0.0, 1.0),
             "JointModelRUBX": (1.0, 0.0, 0.0), "JointModelRUBY": (0.0, 1.0, 0.0),
             "JointModelRUBZ": (0.0, 0.0, 1.0)}
_PRISMATIC = {"JointModelPX": (1.0, 0.0, 0.0), "JointModelPY": (0.0, 1.0, 0.0), "JointModelPZ": (0.0, 0.0, 1.0)}
#: joint types of :func:`arm_placements` (a prismatic joint is the remaining case)
_PLANAR, _REV, _PRIS, _SKIP = 0, 1, 2, 3

from wbqp.errors import InputError
from wbqp.jit import kernel
from wbqp.tasks.base import DamperInfo, Inequality, RowConstraint, TickContext, n_columns
from wbqp.tasks.base_obstacle_damper import damper_gain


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
    obstacle) names. ``broad_phase`` False: every pair reaches coal (module docstring).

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
                 relaxable: bool = True, broad_phase: bool = True, name: str = "arm_obstacles"):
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
        if cols.step not in (None, 1):
            raise InputError(f"constraint {name}: the QP columns must be a contiguous slice, got {cols}")
        self._col0 = cols.start or 0
        self._G = np.zeros((self.max_rows, n))
        self._h = np.zeros(self.max_rows)
        self.d_min = math.inf
        self.closest: tuple[str, str] | None = None
        self.broad_phase = bool(broad_phase)
        self._pairs: list[int] = []
        self._k = self._n = 0  # rows and close pairs of the last tick
        self.scene = None
        self._gm = None
        self._fk = _kinematics(robot, self._shapes)
        pin_v = robot.to_pin_v(np.arange(robot.nv, dtype=float))  # public column c sits at pin_v == c
        self._vmap = np.array([int(np.flatnonzero(pin_v == c)[0]) for c in range(robot.nv)], dtype=np.int64)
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
        self._obs = _obstacle_table(prims)
        no = len(prims)
        self._pairs = list(range(ns * no))
        self._kind, self._box_vertices = [], []
        self._shape_kind = np.zeros(ns, dtype=np.int64)  # 0 box, 1 cylinder, 2 other (support_rows)
        self._shape_size = np.zeros((ns, 3))  # box half sides; cylinder radius, half length
        signs = np.array([[sx, sy, sz] for sx in (-1, 1) for sy in (-1, 1) for sz in (-1, 1)], dtype=float)
        for i, o in enumerate(gm.geometryObjects[:ns]):
            g = o.geometry
            kind = "box" if isinstance(g, coal.Box) else ("cylinder" if isinstance(g, coal.Cylinder) else "other")
            self._kind.append(kind)
            self._box_vertices.append(signs * np.asarray(g.halfSide) if kind == "box" else None)
            if kind == "box":
                self._shape_size[i] = np.asarray(g.halfSide)
            elif kind == "cylinder":
                self._shape_kind[i] = 1
                self._shape_size[i, :2] = g.radius, g.halfLength
            else:
                self._shape_kind[i] = 2
        # the tick's buffers: the shapes' placements, the broad phase's survivors, the close pairs (scene pairs, then
        # one per shape from the scan), their candidates (witness + at most 8 support points each), the rows' order
        cap = ns * no + ns
        self._sR, self._st = np.zeros((ns, 3, 3)), np.zeros((ns, 3))
        self._survivors = np.zeros(max(ns * no, 1), dtype=np.int64)
        self._near = np.zeros(ns, dtype=np.uint8)
        self._scan_idx = np.zeros(SCAN_PER_SHAPE, dtype=np.int64)
        self._pd, self._ps, self._pk = np.zeros(cap), np.zeros(cap, dtype=np.int64), np.zeros(cap, dtype=np.int64)
        self._pw = np.zeros((cap, 9))  # p_r, p_o, n
        self._porder = np.zeros(cap, dtype=np.int64)
        self._cd, self._cs = np.zeros(9 * cap), np.zeros(9 * cap, dtype=np.int64)
        self._cp, self._cn = np.zeros((9 * cap, 3)), np.zeros((9 * cap, 3))
        self._order = np.zeros(self.max_rows, dtype=np.int64)
        model = robot.pin_model
        self._sup = np.zeros((ns, robot.nv), dtype=np.uint8)  # public columns that move shape i's joint
        for i, j in enumerate(self._joint):
            moving = {model.joints[a].idx_v + b for a in model.supports[j] if a > 0 for b in range(model.joints[a].nv)}
            self._sup[i] = [int(v) in moving for v in self._vmap]
        self._k = self._n = 0
        self._warm_up()

    def _warm_up(self) -> None:
        """Call each kernel of the tick once with its argument types and nothing to do, so that it is compiled (or
        loaded from the cache) now, not in the first tick where a pair comes near."""
        pin.updateGeometryPlacements(self.robot.pin_model, self.robot.pin_data, self._gm, self._gd)
        none = np.zeros((0, 2))
        scene_candidates(self._st, self._r_shape, self._obs, -math.inf, self._survivors)
        scan_near(self._st, self._r_shape, none, self.scan_height, -math.inf, self._near)
        scan_nearest(self._gd.oMg[0].translation, 0.0, none, self.scan_height, -math.inf, self._scan_idx)
        support_rows(0, self._pd, self._ps, self._pw, self._shape_kind, self._shape_size, self._sR, self._st, self.d_i,
                     self.d_s, self._gain, self.robot.pin_data.J, self._vmap, self._sup, self._col0, self._porder,
                     self._cd, self._cs, self._cp, self._cn, self._order, self._G, self._h)

    # ---------------------------------------------------------------------------------------- each tick
    def _place(self, q: np.ndarray) -> bool:
        """The shapes' placements at ``q`` into ``_sR``, ``_st``: the broad phase's kinematics, or pinocchio's
        geometry placements when the kernel does not model the arm (then True: ``_gd`` is up to date)."""
        if self._fk is not None:
            arm_placements(q, *self._fk, self._sR, self._st)
            return False
        return self._place_pin()

    def _place_pin(self) -> bool:
        """Pinocchio's geometry placements at the robot's last ``update`` into ``_gd`` and ``_sR``, ``_st``."""
        pin.updateGeometryPlacements(self.robot.pin_model, self.robot.pin_data, self._gm, self._gd)
        for i in range(len(self._shapes)):
            M = self._gd.oMg[i]
            self._sR[i], self._st[i] = M.rotation, M.translation
        return True

    def _scene_pairs(self, placed: bool) -> tuple[int, bool]:
        """The scene pairs within d_i into the pair buffers (from slot 0, broad phase then coal); (count, whether
        the geometry placements are up to date)."""
        m = scene_candidates(self._st, self._r_shape, self._obs, self.d_i + BROAD_MARGIN if self.broad_phase
                             else math.inf, self._survivors)
        if m == 0:
            return 0, placed
        gm, gd = self._gm, self._gd
        if not placed:
            pin.updateGeometryPlacements(self.robot.pin_model, self.robot.pin_data, gm, gd)
        no = len(self._obstacles)
        n = 0
        for pair in self._survivors[:m].tolist():
            res = pin.computeDistance(gm, gd, pair)
            d = res.min_distance
            if d < self.d_i:
                self._pd[n], self._ps[n], self._pk[n] = d, pair // no, pair % no
                w = self._pw[n]
                w[:3], w[3:6], w[6:] = res.getNearestPoint1(), res.getNearestPoint2(), res.normal
                n += 1
        return n, True

    def _scan_pairs(self, points: np.ndarray, n: int, placed: bool) -> int:
        """The closest scan prism within d_i of each robot shape (module docstring) into the pair buffers from slot
        ``n``; returns the new count. The broad phase keeps the shapes whose sphere comes within d_i + margin of a
        prism; for those, the ``SCAN_PER_SHAPE`` prisms nearest by the sphere bound at pinocchio's placement are
        measured with coal."""
        import coal

        ns = len(self._shapes)
        if self.broad_phase:
            if scan_near(self._st, self._r_shape, points, self.scan_height, self.d_i + BROAD_MARGIN,
                         self._near) == 0:
                return n
        else:
            self._near[:] = 1
        gd, gm = self._gd, self._gm
        if not placed:
            pin.updateGeometryPlacements(self.robot.pin_model, self.robot.pin_data, gm, gd)
        half = self.scan_height / 2.0
        for i in range(ns):
            if not self._near[i]:
                continue
            M = gd.oMg[i]
            R, t = M.rotation, M.translation
            m = scan_nearest(t, float(self._r_shape[i]), points, self.scan_height, self.d_i, self._scan_idx)
            if m == 0:
                continue
            tf = coal.Transform3s(R, t)
            geom = gm.geometryObjects[i].geometry
            best, best_res = self.d_i, None
            for j in self._scan_idx[:m].tolist():
                res = coal.DistanceResult()
                tp = coal.Transform3s(np.eye(3), np.array([points[j, 0], points[j, 1], half]))
                d = float(coal.distance(geom, tf, self._prism, tp, self._prism_req, res))
                if d < best:
                    best, best_res = d, res
            if best_res is not None:
                self._pd[n], self._ps[n], self._pk[n] = best, i, -1
                w = self._pw[n]
                w[:3], w[3:6], w[6:] = best_res.getNearestPoint1(), best_res.getNearestPoint2(), best_res.normal
                n += 1
        return n

    def _pair_list(self, n: int, offset: int = 0) -> list[tuple[float, int, np.ndarray, np.ndarray, np.ndarray]]:
        """Pairs 0..n-1 of the buffers as (d, index, p_r, p_o, n) tuples, closest first (equal d: in order); the
        index is the shape's times the obstacles' count plus the obstacle's, or the shape's for a scan pair."""
        no = len(self._obstacles)
        out = [(float(self._pd[a]), int(self._ps[a]) * no + int(self._pk[a]) if self._pk[a] >= 0 else int(self._ps[a]),
                self._pw[a, :3].copy(), self._pw[a, 3:6].copy(), self._pw[a, 6:].copy()) for a in range(n)]
        out.sort(key=lambda t: t[0])
        return out

    def pair_distances(self) -> list[tuple[float, int, np.ndarray, np.ndarray, np.ndarray]]:
        """(d, pair index, robot witness p_r, obstacle witness p_o, unit normal robot -> obstacle) of the scene pairs
        within d_i at the configuration of the robot's last ``update``, closest first."""
        if not self._pairs:
            return []
        n, _ = self._scene_pairs(self._place_pin())
        return self._pair_list(n)

    def scan_distances(self, points: np.ndarray) -> list[tuple[float, int, np.ndarray, np.ndarray, np.ndarray]]:
        """(d, shape index, robot witness, obstacle witness, unit normal robot -> obstacle) of the robot shapes
        against the scan prisms at the world points (k, 2) (module docstring), within d_i, at the configuration of
        the robot's last ``update``."""
        if points.shape[0] == 0:
            return []
        return self._pair_list(self._scan_pairs(np.ascontiguousarray(points, dtype=float), 0, self._place_pin()))

    def support_points(self, i: int, n: np.ndarray) -> np.ndarray:
        """The points (m, 3), world, of robot shape ``i`` (its index among the damper's shapes) that are extreme
        towards a plane of normal ``n`` (module docstring) at pinocchio's geometry placement (updated by the last
        tick or distance query); (0, 3) for a sphere or another shape. :func:`support_rows` is its kernel."""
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

    @property
    def support(self) -> list[tuple[float, int, np.ndarray, np.ndarray]]:
        """The rows of the last tick: (d_k, shape index, support point (world), normal) each, in row order."""
        return [(float(self._cd[c]), int(self._cs[c]), self._cp[c].copy(), self._cn[c].copy())
                for c in self._order[:self._k].tolist()]

    def inequality(self, ctx: TickContext) -> Inequality:
        self.d_min, self.closest, self._k, self._n = math.inf, None, 0, 0
        scan = self.source != "scene"
        if not self._pairs and not scan:
            return Inequality(self._G[:0], self._h[:0])
        placed = self._place(ctx.q)
        n = 0
        if self._pairs:
            n, placed = self._scene_pairs(placed)
        if scan:
            pts = ctx.scan_points if ctx.scan_points is not None else ctx.obstacle_points
            if self._section is not None and pts.shape[0]:
                pts = pts[~explained(pts, self._section, self.map_tolerance)]
            if pts.shape[0]:
                n = self._scan_pairs(pts, n, placed)
        self._n = n
        if n == 0:
            return Inequality(self._G[:0], self._h[:0])
        self._gain = gain = damper_gain(self.xi, self.d_s, self.d_i, ctx.dt)
        k, best = support_rows(n, self._pd, self._ps, self._pw, self._shape_kind, self._shape_size, self._sR,
                               self._st, self.d_i, self.d_s, gain, self.robot.pin_data.J, self._vmap, self._sup,
                               self._col0, self._porder, self._cd, self._cs, self._cp, self._cn, self._order,
                               self._G, self._h)
        self._k = k
        self.d_min = float(self._pd[best])
        ob = int(self._pk[best])
        self.closest = (self._links[int(self._ps[best])], self._obstacles[ob] if ob >= 0 else "scan")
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


# ------------------------------------------------------------------------------------ the broad phase's tables
def _obstacle_table(prims) -> np.ndarray:
    """(m, 9) per scene primitive: kind (0 box, 1 vertical cylinder), centre (3), cos and sin of its yaw, half
    sizes (box: 3 half edges; cylinder: radius, 0, half height)."""
    from wbqp.world.scene import Cylinder

    out = np.zeros((len(prims), 9))
    for k, p in enumerate(prims):
        out[k, 1:4] = p.center
        if isinstance(p, Cylinder):
            out[k, 0], out[k, 4], out[k, 6], out[k, 8] = 1.0, 1.0, p.radius, p.height / 2.0
        else:
            out[k, 4], out[k, 5] = math.cos(p.yaw), math.sin(p.yaw)
            out[k, 6:9] = np.asarray(p.size, dtype=float) / 2.0
    return out


def _kinematics(robot, shapes: list[int]):
    """The tables of :func:`arm_placements` for the robot's collision shapes ``shapes`` (jint, jf, sj, sf and its
    two work arrays), or None when a joint that moves them is not one it models (planar root, revolute, prismatic)
    or its placements differ from pinocchio's by more than 1e-9 at random configurations."""
    model = robot.pin_model
    public = {name: k for k, name in enumerate(robot.joint_names)}
    objs = [robot.collision_model.geometryObjects[i] for i in shapes]
    needed = {j for o in objs for j in model.supports[o.parentJoint] if j > 0}
    nj = model.njoints
    jint = np.zeros((nj, 3), dtype=np.int64)
    jint[:, 1] = _SKIP
    jf = np.zeros((nj, 15))
    for j in sorted(needed):
        jm, M = model.joints[j], model.jointPlacements[j]
        kind = jm.shortname()
        jint[j, 0] = model.parents[j]
        jf[j, :9], jf[j, 9:12] = M.rotation.ravel(), M.translation
        if kind == "JointModelComposite" and model.parents[j] == 0 and jm.idx_q == 0 and jm.nq == 3:
            jint[j, 1:] = _PLANAR, 0
            continue
        if model.names[j] not in public:
            return None
        if kind in _REVOLUTE or kind in ("JointModelRevoluteUnaligned", "JointModelRevoluteUnboundedUnaligned"):
            jint[j, 1] = _REV
            jf[j, 12:] = _REVOLUTE.get(kind) or jm.extract().axis
        elif kind in _PRISMATIC or kind == "JointModelPrismaticUnaligned":
            jint[j, 1] = _PRIS
            jf[j, 12:] = _PRISMATIC.get(kind) or jm.extract().axis
        else:
            return None
        jint[j, 2] = public[model.names[j]]
    sj = np.array([o.parentJoint for o in objs], dtype=np.int64)
    sf = np.array([np.r_[o.placement.rotation.ravel(), o.placement.translation] for o in objs])
    oR, ot = np.zeros((nj, 3, 3)), np.zeros((nj, 3))
    oR[0] = np.eye(3)
    tables = (jint, jf, sj, sf, oR, ot)
    data = model.createData()
    rng = np.random.default_rng(0)
    sR, st = np.zeros((len(objs), 3, 3)), np.zeros((len(objs), 3))
    for _ in range(3):
        q = robot.random_configuration(rng, base_box=3.0)
        pin.forwardKinematics(model, data, robot.to_pin(q))
        arm_placements(q, *tables, sR, st)
        for i, o in enumerate(objs):
            M = data.oMi[o.parentJoint] * o.placement
            if np.abs(M.rotation - sR[i]).max() > 1e-9 or np.abs(M.translation - st[i]).max() > 1e-9:
                return None
    return tables


# ------------------------------------------------------------------------------------------ compiled kernels
@kernel
def arm_placements(q: np.ndarray, jint: np.ndarray, jf: np.ndarray, sj: np.ndarray, sf: np.ndarray,
                   oR: np.ndarray, ot: np.ndarray, sR: np.ndarray, st: np.ndarray) -> None:
    """The world placements (sR (m, 3, 3), st (m, 3)) of the shapes at the public configuration q: per joint j in
    model order (parents first; row 0 the world, oR[0] = I), oM_j = oM_parent * placement_j * motion(q), the motion a
    planar root (x, y, yaw: translation (x, y, 0), then a turn about z), a turn about the unit axis (Rodrigues) or
    a shift along it; then oM_shape = oM_joint * placement_shape. ``jint`` (nj, 3): parent, type (planar 0, revolute 1,
    prismatic 2, not needed 3), public index of q; ``jf`` (nj, 15): placement rotation (row-major), translation, axis;
    ``sj`` the shapes' joints, ``sf`` (m, 12) their placements (rotation row-major, translation)."""
    for j in range(1, jint.shape[0]):
        typ = jint[j, 1]
        if typ == _SKIP:
            continue
        p = jint[j, 0]
        for a in range(3):
            ot[j, a] = ot[p, a] + oR[p, a, 0] * jf[j, 9] + oR[p, a, 1] * jf[j, 10] + oR[p, a, 2] * jf[j, 11]
            for b in range(3):
                oR[j, a, b] = oR[p, a, 0] * jf[j, b] + oR[p, a, 1] * jf[j, 3 + b] + oR[p, a, 2] * jf[j, 6 + b]
        iq = jint[j, 2]
        if typ == _PLANAR:
            x, y = q[iq], q[iq + 1]
            for a in range(3):
                ot[j, a] += oR[j, a, 0] * x + oR[j, a, 1] * y
            _turn(oR, j, 0.0, 0.0, 1.0, q[iq + 2])
        elif typ == _REV:
            _turn(oR, j, jf[j, 12], jf[j, 13], jf[j, 14], q[iq])
        else:
            x = q[iq]
            for a in range(3):
                ot[j, a] += x * (oR[j, a, 0] * jf[j, 12] + oR[j, a, 1] * jf[j, 13] + oR[j, a, 2] * jf[j, 14])
    for i in range(sj.shape[0]):
        j = sj[i]
        for a in range(3):
            st[i, a] = ot[j, a] + oR[j, a, 0] * sf[i, 9] + oR[j, a, 1] * sf[i, 10] + oR[j, a, 2] * sf[i, 11]
            for b in range(3):
                sR[i, a, b] = oR[j, a, 0] * sf[i, b] + oR[j, a, 1] * sf[i, 3 + b] + oR[j, a, 2] * sf[i, 6 + b]


@kernel
def _turn(oR: np.ndarray, j: int, ax: float, ay: float, az: float, angle: float) -> None:
    """oR[j] <- oR[j] R(axis, angle) (Rodrigues, unit axis)."""
    c, s = math.cos(angle), math.sin(angle)
    t = 1.0 - c
    r00, r01, r02 = c + t * ax * ax, t * ax * ay - s * az, t * ax * az + s * ay
    r10, r11, r12 = t * ax * ay + s * az, c + t * ay * ay, t * ay * az - s * ax
    r20, r21, r22 = t * ax * az - s * ay, t * ay * az + s * ax, c + t * az * az
    for a in range(3):
        x0, x1, x2 = oR[j, a, 0], oR[j, a, 1], oR[j, a, 2]
        oR[j, a, 0] = x0 * r00 + x1 * r10 + x2 * r20
        oR[j, a, 1] = x0 * r01 + x1 * r11 + x2 * r21
        oR[j, a, 2] = x0 * r02 + x1 * r12 + x2 * r22


@kernel
def scene_candidates(st: np.ndarray, r: np.ndarray, obs: np.ndarray, limit: float, out: np.ndarray) -> int:
    """The pairs (shape i, primitive k) whose shape sphere (centre st[i], radius r[i]) is nearer than ``limit`` to
    the primitive (``obs``: :func:`_obstacle_table`; the exact distance from the centre to the box or the vertical
    cylinder, 0 inside), as i * m + k into ``out`` in that order; returns their count."""
    m = obs.shape[0]
    n = 0
    for i in range(st.shape[0]):
        for k in range(m):
            dx = st[i, 0] - obs[k, 1]
            dy = st[i, 1] - obs[k, 2]
            ez = max(abs(st[i, 2] - obs[k, 3]) - obs[k, 8], 0.0)
            if obs[k, 0] == 0.0:
                ex = max(abs(obs[k, 4] * dx + obs[k, 5] * dy) - obs[k, 6], 0.0)
                ey = max(abs(-obs[k, 5] * dx + obs[k, 4] * dy) - obs[k, 7], 0.0)
                dist = math.sqrt(ex * ex + ey * ey + ez * ez)
            else:
                er = max(math.sqrt(dx * dx + dy * dy) - obs[k, 6], 0.0)
                dist = math.sqrt(er * er + ez * ez)
            if dist - r[i] < limit:
                out[n] = i * m + k
                n += 1
    return n


@kernel
def scan_near(st: np.ndarray, r: np.ndarray, points: np.ndarray, height: float, limit: float,
              near: np.ndarray) -> int:
    """near[i] = 1 when the sphere of shape i (centre st[i], radius r[i]) comes nearer than ``limit`` to the prism
    (vertical segment from z = 0 to ``height``, radius SCAN_RADIUS) of a scan point (k, 2), else 0; returns the
    count of 1."""
    count = 0
    for i in range(st.shape[0]):
        near[i] = 0
        cz = st[i, 2]
        dz = max(0.0, max(cz - height, -cz))
        lim = limit + r[i] + SCAN_RADIUS
        lim2 = lim * lim - dz * dz
        if lim <= 0.0 or lim2 <= 0.0:
            continue
        for j in range(points.shape[0]):
            dx = st[i, 0] - points[j, 0]
            dy = st[i, 1] - points[j, 1]
            if dx * dx + dy * dy < lim2:
                near[i] = 1
                count += 1
                break
    return count


@kernel
def scan_nearest(c: np.ndarray, r: float, points: np.ndarray, height: float, d_i: float, idx: np.ndarray) -> int:
    """The scan points (k, 2) whose prism's bound b = hypot(hypot(dx, dy), dz) - r - SCAN_RADIUS from the shape
    sphere (centre c, radius r; dz from the segment [0, height]) is below d_i, the len(idx) smallest b into ``idx``
    in increasing order (equal b: the first point first); returns their count."""
    dz = max(0.0, max(c[2] - height, -c[2]))
    K = idx.shape[0]
    k = 0
    worst = math.inf
    for j in range(points.shape[0]):
        b = math.hypot(math.hypot(c[0] - points[j, 0], c[1] - points[j, 1]), dz) - r - SCAN_RADIUS
        if not b < d_i or (k == K and not b < worst):
            continue
        pos = k if k < K else K - 1
        while pos > 0 and _scan_bound(c, r, points, idx[pos - 1], dz) > b:
            idx[pos] = idx[pos - 1]
            pos -= 1
        idx[pos] = j
        if k < K:
            k += 1
        worst = _scan_bound(c, r, points, idx[k - 1], dz)
    return k


@kernel
def _scan_bound(c: np.ndarray, r: float, points: np.ndarray, j: int, dz: float) -> float:
    return math.hypot(math.hypot(c[0] - points[j, 0], c[1] - points[j, 1]), dz) - r - SCAN_RADIUS


@kernel
def support_rows(n: int, pd: np.ndarray, ps: np.ndarray, pw: np.ndarray, kind: np.ndarray, size: np.ndarray,
                 sR: np.ndarray, st: np.ndarray, d_i: float, d_s: float, gain: float, J: np.ndarray,
                 vmap: np.ndarray, sup: np.ndarray, col0: int, porder: np.ndarray, cd: np.ndarray, cs: np.ndarray,
                 cp: np.ndarray, cn: np.ndarray, order: np.ndarray, G: np.ndarray, h: np.ndarray) -> tuple[int, int]:
    """The rows of the n close pairs (pd distance, ps shape, pw (p_r, p_o, normal)) into G, h; returns (rows, the
    closest pair). The pairs in order of d (equal d: in order, ``porder``); per pair its candidates (``cd``, ``cs``,
    ``cp``, ``cn``: d_k, shape, point, normal): the witness (d_k = d), then the shape's support points towards the
    plane (:meth:`ArmObstacleDamper.support_points` at the placement sR, st; ``kind`` 0 box of half sides ``size``,
    1 cylinder of radius and half length ``size[:2]``, 2 none) with d_k = n^T (p_o - s) < d_i, other than the
    witness (1e-9); the len(order) smallest d_k (equal: in order) into ``order``. Row: G = n^T J_s over the QP columns
    from ``col0``, J_s = [v_0 + w x s] of the world Jacobian J (pinocchio's, at the world origin; public column c is
    J[:, vmap[c]]) on the columns that move the shape (``sup``); h = (d_k - d_s) gain."""
    for a in range(n):
        porder[a] = a
        pos = a
        while pos > 0 and pd[porder[pos - 1]] > pd[a]:
            porder[pos] = porder[pos - 1]
            pos -= 1
        porder[pos] = a
    m = 0
    for a in range(n):
        p = porder[a]
        i = ps[p]
        nx, ny, nz = pw[p, 6], pw[p, 7], pw[p, 8]
        cd[m] = pd[p]
        cs[m] = i
        for e in range(3):
            cp[m, e] = pw[p, e]
            cn[m, e] = pw[p, 6 + e]
        m += 1
        if kind[i] == 0:
            for v in range(8):
                lx = size[i, 0] if v >= 4 else -size[i, 0]
                ly = size[i, 1] if (v // 2) % 2 == 1 else -size[i, 1]
                lz = size[i, 2] if v % 2 == 1 else -size[i, 2]
                m = _candidate(m, i, lx, ly, lz, sR, st, pw, p, nx, ny, nz, d_i, cd, cs, cp, cn)
        elif kind[i] == 1:
            lx = sR[i, 0, 0] * nx + sR[i, 1, 0] * ny + sR[i, 2, 0] * nz
            ly = sR[i, 0, 1] * nx + sR[i, 1, 1] * ny + sR[i, 2, 1] * nz
            norm = max(math.hypot(lx, ly), 1e-300)
            ux, uy = lx / norm, ly / norm
            if not (math.isfinite(ux) and math.isfinite(uy)) or math.hypot(ux, uy) < 0.5:
                ux, uy = 1.0, 0.0  # the axis along n: the rims are parallel to the plane
            rad, hl = size[i, 0], size[i, 1]
            for z in (hl, -hl):
                m = _candidate(m, i, ux * rad, uy * rad, z, sR, st, pw, p, nx, ny, nz, d_i, cd, cs, cp, cn)
                m = _candidate(m, i, -ux * rad, -uy * rad, z, sR, st, pw, p, nx, ny, nz, d_i, cd, cs, cp, cn)
                m = _candidate(m, i, -uy * rad, ux * rad, z, sR, st, pw, p, nx, ny, nz, d_i, cd, cs, cp, cn)
                m = _candidate(m, i, uy * rad, -ux * rad, z, sR, st, pw, p, nx, ny, nz, d_i, cd, cs, cp, cn)
    K = order.shape[0]
    k = 0
    for c in range(m):
        v = cd[c]
        if k == K and not v < cd[order[K - 1]]:
            continue
        pos = k if k < K else K - 1
        while pos > 0 and cd[order[pos - 1]] > v:
            order[pos] = order[pos - 1]
            pos -= 1
        order[pos] = c
        if k < K:
            k += 1
    for row in range(k):
        c = order[row]
        i = cs[c]
        sx, sy, sz = cp[c, 0], cp[c, 1], cp[c, 2]
        nx, ny, nz = cn[c, 0], cn[c, 1], cn[c, 2]
        mx, my, mz = sy * nz - sz * ny, sz * nx - sx * nz, sx * ny - sy * nx  # s x n: n^T (w x s) = w^T (s x n)
        for col in range(G.shape[1]):
            pc = col0 + col
            if sup[i, pc]:
                u = vmap[pc]
                G[row, col] = (nx * J[0, u] + ny * J[1, u] + nz * J[2, u]) + (mx * J[3, u] + my * J[4, u] + mz * J[5, u])
            else:
                G[row, col] = 0.0
        h[row] = (cd[c] - d_s) * gain
    return k, porder[0]


@kernel
def _candidate(m: int, i: int, lx: float, ly: float, lz: float, sR: np.ndarray, st: np.ndarray, pw: np.ndarray,
               p: int, nx: float, ny: float, nz: float, d_i: float, cd: np.ndarray, cs: np.ndarray, cp: np.ndarray,
               cn: np.ndarray) -> int:
    """Candidate m of :func:`support_rows`: the point (lx, ly, lz) of shape i placed in the world, kept when its
    d_k = n^T (p_o - s) is below d_i and it is not the witness p_r (1e-9); returns the next free slot."""
    sx = sR[i, 0, 0] * lx + sR[i, 0, 1] * ly + sR[i, 0, 2] * lz + st[i, 0]
    sy = sR[i, 1, 0] * lx + sR[i, 1, 1] * ly + sR[i, 1, 2] * lz + st[i, 1]
    sz = sR[i, 2, 0] * lx + sR[i, 2, 1] * ly + sR[i, 2, 2] * lz + st[i, 2]
    dk = (pw[p, 3] - sx) * nx + (pw[p, 4] - sy) * ny + (pw[p, 5] - sz) * nz
    if not dk < d_i:
        return m
    if max(abs(sx - pw[p, 0]), max(abs(sy - pw[p, 1]), abs(sz - pw[p, 2]))) <= 1e-9:
        return m
    cd[m] = dk
    cs[m] = i
    cp[m, 0], cp[m, 1], cp[m, 2] = sx, sy, sz
    cn[m, 0], cn[m, 1], cn[m, 2] = nx, ny, nz
    return m + 1
