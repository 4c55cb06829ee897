"""The ``localisation:`` section of an experiment (or of the ROS controller's parameters) and the localiser it builds.

YAML (every key optional, defaults shown)::

    localisation:
      enabled: false          # the thesis's robots trusted odometry: off keeps the shipped experiments' figures
      map: null               # a nav2 map_server YAML (image, resolution, origin, ...); null: the experiment's
                              # scene cut at the scanner's height and rasterised (wbqp.world.raster)
      resolution: 0.02        # [m] the raster's cell of the scene map (a map file brings its own)
      odometry_noise:         # the prediction's odometry error (wbqp.scan.localiser.OdometryNoise), base axes
        relative: [0.05, 0.05, 0.05]     # std of the velocity error relative to the motion (1)
        velocity: [0.005, 0.005, 0.01]   # std of a velocity noise per tick [m/s, m/s, rad/s]
      relocalise_cost: 1.0    # sigma^2 a point a far match must explain the scan better by to be a jump
      fault_after: 2          # scans in a row no pose near the prediction explains: a FAULT
      frozen_motion: [0.0002, 0.0005]   # [m, rad] odometry motion under unchanged ranges that makes a frozen scan
      max_scan_age: 0.5       # [s] no new scan for longer: DEGRADED, odometry only
      matcher: {huber: 0.01, truncation: 0.05, ...}   # wbqp.scan.matcher.MatcherSettings, every field

:class:`LocalisationSpec` is the section parsed (every key checked: an error names the file, the key and what was
expected); :meth:`LocalisationSpec.grid` the occupancy grid it localises in and :meth:`LocalisationSpec.localiser`
the :class:`~wbqp.scan.localiser.Localiser` on that grid's distance field, which is built once per map and
process (:func:`distance_field`).
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from wbqp.config import Node
from wbqp.errors import InputError
from wbqp.scan.localiser import Localiser, OdometryNoise
from wbqp.scan.matcher import MatcherSettings, ScanMatcher
from wbqp.scan.monitor import FROZEN_MOTION

KEYS = ("enabled", "map", "resolution", "odometry_noise", "relocalise_cost", "fault_after", "frozen_motion",
        "max_scan_age", "matcher")
#: the scene map's default cell [m]: the field is then within about 1 mm of the true distance beside faces
#: (``wbqp map``'s default, tests/world/test_world_distance.py)
RESOLUTION = 0.02
#: the quantity (:data:`wbqp.ranges.RANGES`) of each float field of MatcherSettings
_MATCHER_QUANTITIES = {"huber": "length", "truncation": "length", "coarse_truncation": "length", "sigma": "length",
                       "tolerance": "length", "coarse_tolerance": "length", "max_step": "length",
                       "min_inlier_share": "ratio", "degenerate_std": "length", "length": "length",
                       "search_radius": "length", "search_step": "length", "search_yaw": "angle",
                       "search_yaw_step": "angle"}
_MATCHER_INTEGERS = {"max_iterations": 1000, "min_points": 100_000, "search_points": 100_000}


@dataclass(frozen=True)
class LocalisationSpec:
    """The ``localisation:`` section (module docstring). ``map_file``: a nav2 map YAML, or None for the scene
    rasterised at ``resolution`` [m]."""

    enabled: bool = False
    map_file: Path | None = None
    resolution: float = RESOLUTION
    noise: OdometryNoise = field(default_factory=OdometryNoise)
    relocalise_cost: float = 1.0
    fault_after: int = 2
    frozen_motion: tuple[float, float] = FROZEN_MOTION
    max_scan_age: float = 0.5
    matcher: MatcherSettings = field(default_factory=MatcherSettings)

    @classmethod
    def from_node(cls, node: Node) -> LocalisationSpec:
        node.check_keys(KEYS)
        noise_node = node.child("odometry_noise", {})
        noise_node.check_keys(["relative", "velocity"])
        default = OdometryNoise()
        noise = OdometryNoise(
            tuple(float(v) for v in noise_node.vector("relative", 3, list(default.relative), quantity="ratio")),
            tuple(float(v) for v in noise_node.vector("velocity", 3, list(default.velocity),
                                                      quantity=("speed", "speed", "angular_speed"))))
        frozen = node.vector("frozen_motion", 2, list(FROZEN_MOTION), quantity=("length", "angle"))
        if not all(v > 0.0 for v in frozen):
            raise node.error("frozen_motion", f"expected 2 numbers > 0 (m, rad), got {frozen.tolist()}")
        map_file = node.path_value("map") if node.raw("map", None) is not None else None
        return cls(node.boolean("enabled", False), map_file,
                   node.number("resolution", RESOLUTION, min=0.0, strict_min=True, quantity="length"), noise,
                   node.number("relocalise_cost", 1.0, min=0.0, strict_min=True, max=1e6),
                   node.integer("fault_after", 2, min=1, max=1000), (float(frozen[0]), float(frozen[1])),
                   node.number("max_scan_age", 0.5, min=0.0, strict_min=True, quantity="duration"),
                   _matcher(node.child("matcher", {})))

    @classmethod
    def from_dict(cls, data: dict[str, Any] | None, file: Any = None, path: str = "localisation") -> LocalisationSpec:
        return cls.from_node(Node(dict(data or {}), file, path))

    def grid(self, scene: Any, height: float):
        """The occupancy grid localised in: the map file's, or ``scene`` (a :class:`~wbqp.world.scene.Scene`) cut
        at the scanner's ``height`` [m] and rasterised. Raises InputError when there is nothing to localise in."""
        if self.map_file is not None:
            from wbqp.world.mapfile import read_map

            return read_map(self.map_file)
        if scene is None:
            raise InputError("localisation: no map: give localisation.map (a nav2 map YAML) or a scene")
        section = scene.cross_section(height)
        if len(section) == 0:
            raise InputError(f"localisation: no obstacle of the scene meets the scanner's plane at z = {height:.3f} m:"
                             " the map would be empty (give localisation.map)")
        from wbqp.world.raster import rasterise

        return rasterise(section, self.resolution)

    def localiser(self, scene: Any, height: float, offset: tuple[float, float, float], range_min: float,
                  range_max: float, inside: tuple[Any, Any] | None = None) -> Localiser:
        """A fresh :class:`~wbqp.scan.localiser.Localiser` for a scanner at ``offset`` (dx, dy, dyaw) in
        ``base_link`` and ``height`` [m], range window [``range_min``, ``range_max``], on this section's map
        (:meth:`grid`; its distance field shared, :func:`distance_field`)."""
        key = (str(self.map_file), self.resolution) if self.map_file is not None else \
            (scene.primitives(), round(float(height), 9), self.resolution)
        matcher = ScanMatcher(distance_field(key, lambda: self.grid(scene, height)), range_min, range_max,
                              self.matcher)
        return self.localiser_on(matcher, offset, inside)

    def localiser_on(self, matcher: ScanMatcher, offset: tuple[float, float, float],
                     inside: tuple[Any, Any] | None = None) -> Localiser:
        """A fresh :class:`~wbqp.scan.localiser.Localiser` with this section's settings on ``matcher`` (a map got
        elsewhere: the ROS controller's map topic) for a scanner at ``offset`` (dx, dy, dyaw) in ``base_link``;
        ``inside``: the beams' ranges inside the footprint (:class:`~wbqp.scan.monitor.FrozenScan`)."""
        return Localiser(matcher, offset, noise=self.noise, relocalise_cost=self.relocalise_cost,
                         fault_after=self.fault_after, frozen_motion=self.frozen_motion,
                         max_scan_age=self.max_scan_age, inside=inside)

    def files(self) -> list[Path]:
        """The files the section reads: the map YAML and its image (none for the scene map)."""
        if self.map_file is None:
            return []
        from wbqp.config import load_yaml

        return [self.map_file, load_yaml(self.map_file).path_value("image")]

    def as_dict(self) -> dict[str, Any]:
        """The section as plain data (the run file's meta)."""
        out = dataclasses.asdict(self)
        out["map_file"] = str(self.map_file) if self.map_file is not None else None
        return out


_FIELDS: dict[Any, Any] = {}


def distance_field(key: Any, make_grid) -> Any:
    """The :class:`~wbqp.world.distance.DistanceField` of the grid ``make_grid()`` builds, built once per ``key`` (the
    map's source) in this process: every run of a comparison localises in the same map."""
    got = _FIELDS.get(key)
    if got is None:
        from wbqp.world.distance import DistanceField

        if len(_FIELDS) >= 16:  # a long session over many maps keeps the newest
            _FIELDS.pop(next(iter(_FIELDS)))
        got = _FIELDS[key] = DistanceField(make_grid())
    return got


def _matcher(node: Node) -> MatcherSettings:
    """``localisation.matcher``: the MatcherSettings fields, each checked; their joint conditions (huber <=
    truncation <= coarse_truncation) name the section."""
    default = MatcherSettings()
    node.check_keys([f.name for f in dataclasses.fields(MatcherSettings)])
    values: dict[str, Any] = {}
    for name, quantity in _MATCHER_QUANTITIES.items():
        if name in node:
            strict = name not in ("search_radius", "search_yaw", "min_inlier_share")
            values[name] = node.number(name, min=0.0, strict_min=strict, quantity=quantity)
    for name, most in _MATCHER_INTEGERS.items():
        if name in node:
            values[name] = node.integer(name, min=1 if name == "max_iterations" else 3, max=most)
    try:
        return dataclasses.replace(default, **values)
    except InputError as exc:
        raise node.error(None, str(exc).removeprefix("matcher: ")) from None

