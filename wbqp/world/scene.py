"""Scenes: boxes, cylinders and tables in the world frame, read from YAML.

World frame: z up, **the floor is the plane z = 0**. Robots are placed accordingly: a robot's ``base_link`` sits
``base_height`` above the floor (youBot 0.0815 m, whose floor is at z = -0.0815 in its own ``base_link``; HSR 0).

YAML format (units: metres, radians)::

    obstacles:
      - {type: box, center: [x, y, z], size: [sx, sy, sz], yaw: a, name: wall_left}   # yaw optional, default 0
      - {type: cylinder, center: [x, y, z], radius: r, height: h}                    # vertical axis, centred
      - {type: table, center: [x, y], size: [sx, sy], height: h, leg_radius: r,
         thickness: t, yaw: a}                                                        # thickness, yaw optional

A wall is a box. A table is a top slab of thickness ``t`` (default :data:`TABLE_TOP_THICKNESS`) whose upper face
is at z = h, and four cylindrical legs of radius r from the floor (z = 0) to the underside of the top (z = h - t),
inset so that each leg touches two edges of the top: leg centres at (+-(sx/2 - r), +-(sy/2 - r)) in the table's
frame. ``name`` is optional (default ``<type><index>``, e.g. ``table2``) and must be unique; a table's parts are
named ``<name>/top`` and ``<name>/leg0`` ... ``<name>/leg3``.

Every geometric consumer (scanner, distances, viewer) works on :meth:`Scene.primitives`, where tables are already
split into one box and four cylinders.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from wbqp.config import Node, load_yaml

#: Thickness [m] of a table's top slab when the YAML does not give ``thickness``.
TABLE_TOP_THICKNESS = 0.03

_COMMON = ("type", "name")


@dataclass(frozen=True)
class Box:
    """A box of full edge lengths ``size`` (sx, sy, sz) [m] centred at ``center`` (x, y, z), rotated by ``yaw`` [rad]
    about the vertical axis."""

    center: tuple[float, float, float]
    size: tuple[float, float, float]
    yaw: float = 0.0
    name: str = "box"

    @property
    def z_range(self) -> tuple[float, float]:
        return self.center[2] - self.size[2] / 2, self.center[2] + self.size[2] / 2


@dataclass(frozen=True)
class Cylinder:
    """A vertical cylinder of ``radius`` and ``height`` [m] whose centre (mid-height) is ``center`` (x, y, z)."""

    center: tuple[float, float, float]
    radius: float
    height: float
    name: str = "cylinder"

    @property
    def z_range(self) -> tuple[float, float]:
        return self.center[2] - self.height / 2, self.center[2] + self.height / 2


@dataclass(frozen=True)
class Table:
    """A table standing on the floor: top slab (upper face at ``height``) plus four legs (see the module doc)."""

    center: tuple[float, float]
    size: tuple[float, float]
    height: float
    leg_radius: float
    thickness: float = TABLE_TOP_THICKNESS
    yaw: float = 0.0
    name: str = "table"

    @property
    def z_range(self) -> tuple[float, float]:
        return 0.0, self.height

    def parts(self) -> tuple[Box | Cylinder, ...]:
        """The top (a :class:`Box`) and the four legs (:class:`Cylinder`), in the world frame."""
        (cx, cy), (sx, sy), h, r, t = self.center, self.size, self.height, self.leg_radius, self.thickness
        top = Box((cx, cy, h - t / 2), (sx, sy, t), self.yaw, f"{self.name}/top")
        c, s = math.cos(self.yaw), math.sin(self.yaw)
        ax, ay = sx / 2 - r, sy / 2 - r
        legs = []
        for i, (ux, uy) in enumerate(((ax, ay), (-ax, ay), (-ax, -ay), (ax, -ay))):
            centre = (cx + c * ux - s * uy, cy + s * ux + c * uy, (h - t) / 2)
            legs.append(Cylinder(centre, r, h - t, f"{self.name}/leg{i}"))
        return (top, *legs)


Obstacle = Box | Cylinder | Table


@dataclass(frozen=True)
class CrossSection:
    """What a horizontal slice of the scene contains, as arrays (one row per primitive).

    Rectangles: centres ``rect_center`` (m, 2), half edge lengths ``rect_half`` (m, 2), orientation ``rect_yaw`` (m,)
    [rad]. Circles: centres ``circ_center`` (k, 2), radii ``circ_radius`` (k,). Names in ``rect_names``/``circ_names``.
    """

    rect_center: np.ndarray
    rect_half: np.ndarray
    rect_yaw: np.ndarray
    rect_names: tuple[str, ...]
    circ_center: np.ndarray
    circ_radius: np.ndarray
    circ_names: tuple[str, ...]

    @property
    def names(self) -> tuple[str, ...]:
        """Rectangle names then circle names (the order of every per-primitive result)."""
        return self.rect_names + self.circ_names

    def __len__(self) -> int:
        return len(self.rect_names) + len(self.circ_names)

    def containing(self, x: float, y: float) -> tuple[str, ...]:
        """The names of the primitives whose slice contains the point (x, y) [m] (boundary included): a rectangle
        when |R(-yaw) (p - c)| <= h in both axes, a circle when |p - c| <= r."""
        rel = np.array([x, y]) - self.rect_center
        c, s = np.cos(self.rect_yaw), np.sin(self.rect_yaw)
        local = np.abs(np.column_stack((c * rel[:, 0] + s * rel[:, 1], c * rel[:, 1] - s * rel[:, 0])))
        in_rect = np.all(local <= self.rect_half, axis=1)
        in_circ = np.hypot(x - self.circ_center[:, 0], y - self.circ_center[:, 1]) <= self.circ_radius
        return tuple(n for n, k in zip(self.names, np.concatenate([in_rect, in_circ]), strict=True) if k)


@dataclass(frozen=True)
class Scene:
    """An ordered collection of obstacles in the world frame (floor at z = 0)."""

    obstacles: tuple[Obstacle, ...] = ()
    file: Path | None = field(default=None, compare=False)

    @classmethod
    def from_yaml(cls, path: str | Path) -> Scene:
        """Read a scene file (a mapping with an optional list ``obstacles``; an empty world is ``obstacles: []``, an
        empty file an error: a file cut to nothing would read the same)."""
        return cls.from_node(load_yaml(path, empty_hint="a scene with no obstacles is written 'obstacles: []'"))

    @classmethod
    def from_dict(cls, data: dict[str, Any], file: str | Path | None = None) -> Scene:
        """Build a scene from an already parsed mapping; ``file`` only names the source in error messages."""
        return cls.from_node(Node(data, file, ""))

    @classmethod
    def from_node(cls, node: Node) -> Scene:
        """Build a scene from a config node (a scene file, or the ``scene:`` section of an experiment)."""
        node.check_keys(["obstacles", "name", "description"])
        obstacles: list[Obstacle] = []
        seen: set[str] = set()
        for i, child in enumerate(node.children("obstacles", [])):
            kind = child.string("type", choices=list(_PARSERS))
            ob = _PARSERS[kind](child, child.string("name", f"{kind}{i}"))
            if ob.name in seen:
                raise child.error("name", f"a unique obstacle name, got {ob.name!r} twice")
            seen.add(ob.name)
            obstacles.append(ob)
        return cls(tuple(obstacles), node.file)

    def primitives(self) -> tuple[Box | Cylinder, ...]:
        """Every obstacle as boxes and cylinders (tables split into top and legs), in scene order."""
        out: list[Box | Cylinder] = []
        for ob in self.obstacles:
            out.extend(ob.parts() if isinstance(ob, Table) else (ob,))
        return tuple(out)

    def cross_section(self, z_low: float, z_high: float | None = None) -> CrossSection:
        """The primitives whose closed z-range [z_min, z_max] meets the closed band [z_low, z_high] (a plane when
        ``z_high`` is None), projected on the x-y plane: boxes become rotated rectangles, cylinders circles."""
        z_high = z_low if z_high is None else z_high
        rects = [p for p in self.primitives() if isinstance(p, Box) and _meets(p.z_range, z_low, z_high)]
        circs = [p for p in self.primitives() if isinstance(p, Cylinder) and _meets(p.z_range, z_low, z_high)]
        return CrossSection(
            rect_center=np.array([b.center[:2] for b in rects], dtype=float).reshape(-1, 2),
            rect_half=np.array([(b.size[0] / 2, b.size[1] / 2) for b in rects], dtype=float).reshape(-1, 2),
            rect_yaw=np.array([b.yaw for b in rects], dtype=float),
            rect_names=tuple(b.name for b in rects),
            circ_center=np.array([c.center[:2] for c in circs], dtype=float).reshape(-1, 2),
            circ_radius=np.array([c.radius for c in circs], dtype=float),
            circ_names=tuple(c.name for c in circs),
        )


def _meets(z_range: tuple[float, float], z_low: float, z_high: float) -> bool:
    return z_range[0] <= z_high and z_range[1] >= z_low


def _positive_vector(node: Node, key: str, n: int) -> tuple[float, ...]:
    vec = node.vector(key, n)
    if np.any(vec <= 0):
        raise node.error(key, f"expected {n} positive lengths [m], got {vec.tolist()}")
    node.check_range(key, vec, "length")
    return tuple(float(v) for v in vec)


def _box(node: Node, name: str) -> Box:
    node.check_keys([*_COMMON, "center", "size", "yaw"])
    return Box(tuple(node.vector("center", 3, quantity="position").tolist()), _positive_vector(node, "size", 3),
               node.number("yaw", 0.0, quantity="angle"), name)


def _cylinder(node: Node, name: str) -> Cylinder:
    node.check_keys([*_COMMON, "center", "radius", "height"])
    return Cylinder(tuple(node.vector("center", 3, quantity="position").tolist()),
                    node.number("radius", min=0.0, strict_min=True, quantity="length"),
                    node.number("height", min=0.0, strict_min=True, quantity="length"), name)


def _table(node: Node, name: str) -> Table:
    node.check_keys([*_COMMON, "center", "size", "height", "leg_radius", "thickness", "yaw"])
    center = tuple(node.vector("center", 2, quantity="position").tolist())
    size = _positive_vector(node, "size", 2)
    height = node.number("height", min=0.0, strict_min=True, quantity="length")
    leg_radius = node.number("leg_radius", min=0.0, strict_min=True, quantity="length")
    thickness = node.number("thickness", TABLE_TOP_THICKNESS, min=0.0, strict_min=True, quantity="length")
    if thickness >= height:
        raise node.error("thickness", f"a top thickness below the height {height}, got {thickness}")
    if 2 * leg_radius > min(size):
        raise node.error("leg_radius", f"legs that fit under the top (2 r <= {min(size)}), got r = {leg_radius}")
    return Table(center, size, height, leg_radius, thickness, node.number("yaw", 0.0, quantity="angle"), name)


_PARSERS = {"box": _box, "cylinder": _cylinder, "table": _table}
