"""Build the meshcat scene of one or more runs: robots, obstacles, paths, trails, scan hits, markers, animation.

Everything is drawn under the meshcat path ``/wbqp``, translated by minus the centre of the robots' motion (tool
and base paths) so that the camera (which meshcat's orbit controls aim at the world origin) looks at the runs::

    /wbqp/floor, /wbqp/grid             floor slab and grid around the motion and the obstacles
    /wbqp/obstacles/<name>              scene primitives (tables split into top and legs)
    /wbqp/run<i>/robot/j<joint>/<geom>  URDF visual geometry, grouped by pinocchio joint (one animated node per joint)
    /wbqp/run<i>/planned                planned tool path (tube, light colour)
    /wbqp/run<i>/trail/<k>              executed tool path in chunks that appear as the run reaches them
    /wbqp/run<i>/base_trail/<k>         executed base path on the floor, chunked the same way
    /wbqp/run<i>/scan/<k>               scan hits, chunk k visible from scan_t[k] to the next drawn scan
    /wbqp/run<i>/start, goal            spheres at the first planned point and at the goal

The animation is one meshcat ``set_animation`` command whose clips have ``fps = speed``: a key at run time t
[s after the first tick] plays at t / speed. Track values are sent as float32 typed arrays (three.js
``KeyframeTrack`` JSON with ``times``/``values``), about 4 bytes per number. The first run is opaque, the others
translucent; run i uses colour pair :data:`PALETTE` [i mod 4] (executed, planned).
"""

from __future__ import annotations

import functools
from collections.abc import Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from wbqp.robots.frames import yaw_matrix
from wbqp.robots.scanner import scanner_mount
from wbqp.viz.geometry import decimate_path, frame_indices, tube_mesh, view_box
from wbqp.viz.playback import Playback

#: (executed, planned) colours of run i, as 0xRRGGBB.
PALETTE = ((0x1F77B4, 0x9ECAE9), (0xD62728, 0xF7A6A6), (0x2CA02C, 0xA8DCA0), (0x9467BD, 0xCFB8E4))
SCAN_COLOR = 0xD91ABF
OBSTACLE_COLOR = 0x9A8878
FLOOR_COLOR = 0xEEEEEE
GRID_COLOR = 0xD4D4D4
#: Opacity of every robot after the first.
GHOST_OPACITY = 0.4
ROOT = "wbqp"
#: Smallest half diagonal [m] the camera frames; direction (world axes) from the motion's centre to the camera.
MIN_VIEW_RADIUS = 0.8
CAMERA_DIRECTION = np.array([-0.4, -0.75, 0.85])
#: Spacing [m] of the points kept along drawn paths.
PATH_STEP = 0.015


@dataclass
class Legend:
    """One legend line: the run's label and its two colours (CSS hex)."""

    label: str
    executed: str
    planned: str


@dataclass
class SceneSummary:
    """What :func:`draw_runs` drew: duration [s] (longest run), animation frames, legend and notes (one per run)."""

    duration: float
    frames: int
    fps: float
    speed: float
    legend: list[Legend] = field(default_factory=list)
    notes: list[list[str]] = field(default_factory=list)


class Animation:
    """A meshcat animation built from whole tracks (``times`` (F,) [s], ``values`` (F, d) float32), not key by key.

    ``lower()`` gives what :class:`meshcat.commands.SetAnimation` sends: one clip per scene path.
    """

    def __init__(self, speed: float = 1.0):
        self.speed = float(speed)
        self.clips: dict[str, list[dict[str, Any]]] = {}

    def track(self, path: str, prop: str, jstype: str, times: np.ndarray, values: np.ndarray | list) -> None:
        """Add a track on ``prop`` (``position``: vector3, ``quaternion`` xyzw, ``visible``: bool)."""
        import umsgpack

        def packed(a: np.ndarray) -> umsgpack.Ext:
            return umsgpack.Ext(0x17, np.ascontiguousarray(a, dtype=np.float32).tobytes())

        vals = list(values) if jstype == "bool" else packed(np.asarray(values).reshape(-1))
        self.clips.setdefault(path, []).append(
            {"name": "." + prop, "type": jstype, "times": packed(np.asarray(times, dtype=float)), "values": vals})

    def lower(self) -> list[dict[str, Any]]:
        return [{"path": path, "clip": {"fps": self.speed, "name": "default", "tracks": tracks}}
                for path, tracks in self.clips.items()]


def draw_runs(vis: Any, runs: Sequence[Playback], *, fps: float = 20.0, speed: float = 1.0,
              chunk_s: float = 0.3, max_chunks: int = 60, max_scans: int = 150, max_scan_points: int = 180,
              play: bool = True) -> SceneSummary:
    """Draw ``runs`` into the meshcat visualizer ``vis`` and send their animation (``fps`` frames per run second).

    Returns a :class:`SceneSummary`. ``vis`` may talk to a live server or record into an HTML file.
    """
    import meshcat.geometry as mg
    from meshcat.commands import SetAnimation

    if not runs:
        raise ValueError("draw_runs needs at least one run")
    if speed <= 0 or fps <= 0:
        raise ValueError(f"speed and fps must be positive, got {speed}, {fps}")
    from wbqp.robots import load_robot

    robots = {name: load_robot(name) for name in dict.fromkeys(r.robot for r in runs)}
    motion = np.vstack([np.vstack([r.ee, r.planned, np.column_stack([r.q[:, :2], np.zeros(len(r.q))])])
                        for r in runs])
    everything = [motion] + [np.array(_primitive_corners(p)) for r in runs if r.scene is not None
                             for p in r.scene.primitives()]
    centre, radius = view_box(motion)
    radius = max(radius, MIN_VIEW_RADIUS)
    floor_centre, floor_radius = view_box(np.vstack(everything))
    root = vis[ROOT]
    root.set_transform(_translation(-centre))
    _draw_environment(vis, root, runs, floor_centre, max(floor_radius, radius), mg)
    _place_camera(vis, radius)

    labels = [r.label for r in runs]
    labels = [f"{lab} ({r.name})" if labels.count(lab) > 1 else lab for lab, r in zip(labels, runs)]
    anim = Animation(speed)
    summary = SceneSummary(duration=max(r.duration for r in runs), frames=0, fps=fps, speed=speed)
    for i, run in enumerate(runs):
        exe, plan = PALETTE[i % len(PALETTE)]
        node = root[f"run{i}"]
        frames = _draw_robot(node["robot"], robots[run.robot], run, anim, fps,
                             1.0 if i == 0 else GHOST_OPACITY)
        summary.frames = max(summary.frames, frames)
        chunks = int(np.clip(round(run.duration / chunk_s), 1, max_chunks))
        _draw_paths(node, run, anim, exe, plan, chunks, mg)
        if run.scan_points is not None:
            _draw_scans(node["scan"], robots[run.robot], run, anim, max_scans, max_scan_points, mg)
        summary.legend.append(Legend(labels[i], f"#{exe:06x}", f"#{plan:06x}"))
        summary.notes.append(list(run.notes))
    vis.window.send(SetAnimation(anim, play=play, repetitions=1))
    return summary


def _translation(p: np.ndarray) -> np.ndarray:
    T = np.eye(4)
    T[:3, 3] = p
    return T


def _pose(x: float, y: float, z: float, yaw: float) -> np.ndarray:
    T = np.eye(4)
    T[:3, :3] = yaw_matrix(yaw)
    T[:3, 3] = x, y, z
    return T


def _primitive_corners(p: Any) -> list[tuple[float, float, float]]:
    from wbqp.world.scene import Box

    cx, cy, cz = p.center
    if isinstance(p, Box):
        hx, hy, hz = (s / 2 for s in p.size)
        reach = float(np.hypot(hx, hy))
    else:
        reach, hz = p.radius, p.height / 2
    return [(cx - reach, cy - reach, cz - hz), (cx + reach, cy + reach, cz + hz)]


def _draw_environment(vis: Any, root: Any, runs: Sequence[Playback], centre: np.ndarray, radius: float,
                      mg: Any) -> None:
    """Floor and grid around ``centre`` (``radius`` + 0.5 m), obstacles, white background, meshcat's own grid and
    axes hidden. Grid spacing 0.5 m, 1 m for floors wider than 6 m."""
    from wbqp.world.scene import Box

    vis["/Grid"].set_property("visible", False)
    vis["/Axes"].set_property("visible", False)
    vis["/Background"].set_property("top_color", [1.0, 1.0, 1.0])
    vis["/Background"].set_property("bottom_color", [1.0, 1.0, 1.0])
    half = np.ceil((radius + 0.5) * 2) / 2
    cx, cy = np.round(centre[:2] * 2) / 2
    root["floor"].set_object(mg.Box([2 * half, 2 * half, 0.002]), mg.MeshBasicMaterial(color=FLOOR_COLOR))
    root["floor"].set_transform(_translation(np.array([cx, cy, -0.0015])))
    ticks = np.arange(-half, half + 1e-9, 0.5 if half <= 3.0 else 1.0)
    seg = []
    for v in ticks:
        seg += [[cx + v, cy - half, 0.0], [cx + v, cy + half, 0.0], [cx - half, cy + v, 0.0], [cx + half, cy + v, 0.0]]
    root["grid"].set_object(mg.LineSegments(mg.PointsGeometry(np.array(seg, dtype=np.float32).T),
                                            mg.LineBasicMaterial(color=GRID_COLOR)))
    seen: set[str] = set()
    for run in runs:
        if run.scene is None:
            continue
        for p in run.scene.primitives():
            if p.name in seen:
                continue
            seen.add(p.name)
            node = root["obstacles"][p.name]
            material = mg.MeshLambertMaterial(color=OBSTACLE_COLOR)
            if isinstance(p, Box):
                node.set_object(mg.Box(list(p.size)), material)
                node.set_transform(_pose(*p.center, p.yaw))
            else:
                node.set_object(mg.Cylinder(p.height, p.radius), material)
                T = _translation(np.array(p.center))
                T[:3, :3] = [[1.0, 0.0, 0.0], [0.0, 0.0, -1.0], [0.0, 1.0, 0.0]]  # meshcat cylinders run along y
                node.set_transform(T)


def _place_camera(vis: Any, radius: float) -> None:
    """Camera at 1.8 ``radius`` [m] from the origin (the motion's centre, see the module doc), from the -y side and
    about 45 degrees above the floor."""
    offset = 1.8 * radius * CAMERA_DIRECTION / np.linalg.norm(CAMERA_DIRECTION)
    vis["/Cameras/default/rotated/<object>"].set_property("position", [offset[0], offset[2], -offset[1]])


def _draw_robot(node: Any, robot: Any, run: Playback, anim: Animation, fps: float, opacity: float) -> int:
    """Load the URDF visual geometry under one node per pinocchio joint and animate those nodes (returns frames)."""
    import meshcat.geometry as mg
    import pinocchio as pin
    from pinocchio.visualize import MeshcatVisualizer

    model, vmodel = robot.pin_model, robot.visual_model
    loader = MeshcatVisualizer(model, None, vmodel)
    loader.viewer = node
    joints = sorted({g.parentJoint for g in vmodel.geometryObjects})
    for g in vmodel.geometryObjects:
        target = node[f"j{g.parentJoint}"][g.name]
        rgba = np.asarray(g.meshColor, dtype=float)
        mesh = _bvh_mesh(g.geometry)
        if mesh is not None:
            alpha = float(min(rgba[3], opacity))
            target.set_object(mesh, mg.MeshPhongMaterial(color=_rgb(rgba), opacity=alpha, transparent=alpha < 1.0))
            target.set_transform(g.placement.homogeneous)
            continue
        loader.viewerVisualGroupName = f"j{g.parentJoint}"
        loader.loadViewerGeometryObject(g, pin.GeometryType.VISUAL, None if opacity >= 1.0 else [*rgba[:3], opacity])
        target.set_transform(g.placement.homogeneous @ np.diag([*np.asarray(g.meshScale).reshape(3), 1.0]))
    idx, times = frame_indices(run.t, fps)
    data = model.createData()
    pos = np.empty((len(joints), idx.size, 3))
    quat = np.empty((len(joints), idx.size, 4))
    for f, k in enumerate(idx):
        pin.forwardKinematics(model, data, robot.to_pin(run.q[k]))
        for j, jid in enumerate(joints):
            M = data.oMi[jid]
            pos[j, f] = M.translation
            quat[j, f] = pin.Quaternion(M.rotation).coeffs()
    rel = times - run.t[0]
    for j, jid in enumerate(joints):
        path = node[f"j{jid}"].path.lower()
        node[f"j{jid}"].set_transform(pin.XYZQUATToSE3(np.r_[pos[j, 0], quat[j, 0]]).homogeneous)
        anim.track(path, "position", "vector3", rel, pos[j])
        anim.track(path, "quaternion", "quaternion", rel, quat[j])
    return int(idx.size)


def _rgb(rgba: np.ndarray) -> int:
    r, g, b = (round(255 * float(np.clip(c, 0.0, 1.0))) for c in rgba[:3])
    return (r << 16) | (g << 8) | b


def _bvh_mesh(geometry: Any) -> Any:
    """A meshcat triangle mesh of a coal BVH model (a URDF mesh as pinocchio loaded it, scale applied), or None
    for any other geometry. Smaller than embedding the mesh file (12 bytes per vertex and per triangle)."""
    import coal
    import meshcat.geometry as mg

    if not isinstance(geometry, coal.BVHModelBase) or geometry.num_tris == 0:
        return None
    faces = np.array([[tr[0], tr[1], tr[2]] for tr in (geometry.tri_indices(k) for k in range(geometry.num_tris))],
                     dtype=np.uint32)
    return mg.TriangularMeshGeometry(np.asarray(geometry.vertices(), dtype=np.float32), faces)


def _chunks(t: np.ndarray, keep: np.ndarray, n: int) -> list[np.ndarray]:
    """Split the kept tick indices into at most ``n`` consecutive groups of equal duration, each starting with the
    previous group's last index (so that drawn chunks join)."""
    t0, t1 = t[0], t[-1]
    if t1 <= t0:
        return [keep]
    edges = t0 + (t1 - t0) * np.arange(1, n + 1) / n
    group = np.minimum(np.searchsorted(edges, t[keep], side="left"), n - 1)
    out = []
    prev = None
    for g in np.unique(group):
        members = keep[group == g]
        out.append(members if prev is None else np.r_[prev, members])
        prev = members[-1]
    return out


def _draw_paths(node: Any, run: Playback, anim: Animation, exe: int, plan: int, chunks: int, mg: Any) -> None:
    """Planned path tube, executed tool and base trails (chunks shown as the run reaches them), start/goal."""
    if run.planned.shape[0] >= 2:
        v, f = tube_mesh(run.planned[decimate_path(run.planned, PATH_STEP)], 0.008)
        if f.size:
            node["planned"].set_object(mg.TriangularMeshGeometry(v, f), mg.MeshLambertMaterial(color=plan))
    if run.planned.shape[0]:
        node["start"].set_object(mg.Sphere(0.02), mg.MeshLambertMaterial(color=plan))
        node["start"].set_transform(_translation(run.planned[0]))
    if run.goal is not None:
        node["goal"].set_object(mg.Sphere(0.035), mg.MeshLambertMaterial(color=exe))
        node["goal"].set_transform(_translation(run.goal))
    base = np.column_stack([run.q[:, :2], np.full(len(run.q), 0.01)])
    for name, pts, radius in (("trail", run.ee, 0.012), ("base_trail", base, 0.008)):
        keep = decimate_path(pts, PATH_STEP)
        for k, members in enumerate(_chunks(run.t, keep, chunks)):
            v, f = tube_mesh(pts[members], radius)
            if not f.size:
                continue
            chunk = node[name][str(k)]
            chunk.set_object(mg.TriangularMeshGeometry(v, f), mg.MeshLambertMaterial(color=exe))
            shown = float(run.t[members[-1]] - run.t[0])
            if shown > 0:
                chunk.set_property("visible", False)
                anim.track(chunk.path.lower(), "visible", "bool", np.array([0.0, shown]), [False, True])


@functools.cache
def _plain_points_material() -> type:
    """A meshcat ``PointsMaterial`` of one colour (meshcat's own always asks for per-vertex colours)."""
    import meshcat.geometry as mg

    class PlainPointsMaterial(mg.PointsMaterial):
        def lower(self, object_data: Any) -> dict[str, Any]:
            return {**super().lower(object_data), "vertexColors": 0}

    return PlainPointsMaterial


def _draw_scans(node: Any, robot: Any, run: Playback, anim: Animation, max_scans: int, max_points: int,
                mg: Any) -> None:
    """Scan hit clouds at the scanner height (at most ``max_scans`` scans of ``max_points`` beams, evenly
    picked); cloud k is visible from scan_t[k] until the next drawn scan."""
    assert run.scan_t is not None and run.scan_points is not None
    if run.scan_t.size == 0 or robot.scanner is None:
        return
    z = scanner_mount(robot).z  # the laser's height (wbqp.robots.scanner: one place reads the mount)
    pick = np.unique(np.linspace(0, run.scan_t.size - 1, min(max_scans, run.scan_t.size)).round().astype(int))
    stride = max(1, int(np.ceil(run.scan_points.shape[1] / max_points)))
    material = _plain_points_material()(size=0.03, color=SCAN_COLOR)
    rel = run.scan_t - run.t[0]
    for n, k in enumerate(pick):
        hits = run.scan_points[k, ::stride, :2]
        hits = hits[np.all(np.isfinite(hits), axis=1)]
        if hits.shape[0] == 0:
            continue
        xyz = np.column_stack([hits, np.full(hits.shape[0], z)]).astype(np.float32).T
        cloud = node[str(n)]
        cloud.set_object(mg.PointsGeometry(xyz), material)
        start = max(float(rel[k]), 0.0)
        keys_t, shown = ([0.0], [True]) if start == 0.0 else ([0.0, start], [False, True])
        if n + 1 < pick.size:
            keys_t.append(max(float(rel[pick[n + 1]]), start + 1e-3))
            shown.append(False)
        cloud.set_property("visible", shown[0])
        anim.track(cloud.path.lower(), "visible", "bool", np.array(keys_t), shown)
