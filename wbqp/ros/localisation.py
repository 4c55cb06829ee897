"""The controller node's localisation without ROS (docs/ros.md): its own matcher on a map, or an external estimate.

Two sources of the believed base pose in the map frame, each ticked through :func:`wbqp.control.loop.localise`
(the loop's localisation step: the believed configuration is odometry's with the estimate's base pose, a FAULT is
the tick's scan fault and holds the base):

* ``matcher``: wbqp's own :class:`~wbqp.scan.localiser.Localiser` (the ``localisation:`` section's settings) on a
  map, which comes from a nav2 map YAML (``--map``, ``localisation.map``, an experiment's map) or from the ``map``
  topic (nav_msgs/OccupancyGrid as map_server publishes it, :func:`grid_from_message`). It starts at the odometry
  pose of its first tick (the map frame is odom's at the start) or at an ``initialpose`` (nav2's convention: RViz's
  "2D Pose Estimate"), taken at the next tick. A new map replaces the matcher's and keeps the estimate.
* ``external``: an estimate on a PoseWithCovarianceStamped topic (nav2 AMCL's ``amcl_pose``), carried forward by
  odometry between messages (:class:`ExternalPose`).

Until there is a map (or a first external estimate) :meth:`NodeLocalisation.waiting` says why, and the core holds
the robot with the status ``degraded``. A map or estimate message that cannot be used (a size that does not match
its data, a resolution that is not > 0, a cell value outside -1..100, another frame than the map frame, NaN) is
kept as :attr:`NodeLocalisation.error` until a valid one arrives: the core's status is then ``invalid`` with that
reason, and the robot is held. Nothing here raises on a message.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from typing import Any

import numpy as np

from wbqp.control.loop import localise
from wbqp.errors import InputError
from wbqp.ros.inputs import finite, yaw_of
from wbqp.scan.localisation import LocalisationSpec
from wbqp.scan.localiser import Estimate, LocalisationStatus, Localiser
from wbqp.world.grid import OccupancyGrid

MODES = ("matcher", "external")
#: odometry poses kept to carry an external estimate from its stamp to now (10 s at 100 Hz)
HISTORY = 1000
#: the indices of x, y and yaw in a geometry_msgs 6 x 6 covariance (x, y, z, rot x, rot y, rot z), row-major
COV_INDEX = (0, 1, 5)


def covariance3(cov36: Sequence[float]) -> np.ndarray:
    """The (x, y, yaw) block (3, 3) of a row-major 6 x 6 message covariance."""
    c = np.asarray(cov36, dtype=float).reshape(6, 6)
    return c[np.ix_(COV_INDEX, COV_INDEX)].copy()


def covariance36(P: np.ndarray) -> list[float]:
    """A (3, 3) (x, y, yaw) covariance as the row-major 6 x 6 of a message (z, roll, pitch 0)."""
    c = np.zeros((6, 6))
    c[np.ix_(COV_INDEX, COV_INDEX)] = P
    return c.reshape(-1).tolist()


def grid_from_message(width: int, height: int, resolution: float, origin: Sequence[float],
                      quat: Sequence[float], data: Any) -> OccupancyGrid:
    """A nav_msgs/OccupancyGrid's ``info`` (width, height [cells], resolution [m/cell], origin position x, y and
    orientation quaternion x, y, z, w: the yaw is used) and ``data`` (int8, row-major from the origin: cell (row,
    col) at row * width + col, -1 unknown, 0..100) as an :class:`~wbqp.world.grid.OccupancyGrid`. Raises InputError
    saying what is wrong."""
    w, h = int(width), int(height)
    if w < 1 or h < 1:
        raise InputError(f"map: {w} x {h} cells (width x height): expected at least 1 x 1")
    if not (math.isfinite(resolution) and resolution > 0.0):
        raise InputError(f"map: resolution {resolution} m/cell, expected a number > 0")
    if not (finite(origin) and finite(quat)) or len(origin) < 2:
        raise InputError("map: non-finite origin")
    cells = np.asarray(data, dtype=np.int8).reshape(-1)
    if cells.shape[0] != w * h:
        raise InputError(f"map: {cells.shape[0]} cells of data for {w} x {h} (width x height): expected {w * h}")
    return OccupancyGrid(cells.reshape(h, w), float(resolution),
                         (float(origin[0]), float(origin[1]), yaw_of(*quat)))


class OdometryHistory:
    """The last :data:`HISTORY` odometry poses (stamp [s], x, y, yaw) and the pose at any stamp between them
    (linear, yaw along the shorter way)."""

    def __init__(self, n: int = HISTORY):
        self.t = np.zeros(n)
        self.pose = np.zeros((n, 3))
        self.n, self.head = 0, 0

    def add(self, t: float, pose: np.ndarray) -> None:
        cap = self.t.shape[0]
        if self.n and t <= self.t[(self.head - 1) % cap]:  # the same tick again (or an older stamp): replace it
            self.pose[(self.head - 1) % cap] = pose
            return
        self.t[self.head], self.pose[self.head] = t, pose
        self.head = (self.head + 1) % cap
        self.n = min(self.n + 1, cap)

    def at(self, t: float) -> tuple[float, np.ndarray]:
        """(the stamp used, the pose): the pose at ``t`` clamped to the stamps held (at least one must be)."""
        cap = self.t.shape[0]
        order = (self.head - self.n + np.arange(self.n)) % cap
        ts, ps = self.t[order], self.pose[order]
        if t <= ts[0]:
            return float(ts[0]), ps[0].copy()
        if t >= ts[-1]:
            return float(ts[-1]), ps[-1].copy()
        i = int(np.searchsorted(ts, t))
        a = (t - ts[i - 1]) / (ts[i] - ts[i - 1])
        p = ps[i - 1] + a * (ps[i] - ps[i - 1])
        p[2] = ps[i - 1, 2] + a * math.remainder(ps[i, 2] - ps[i - 1, 2], 2 * math.pi)
        return float(t), p


class ExternalPose:
    """An external estimate (``on_estimate``: pose and covariance in the map at a stamp) carried forward by
    odometry, with :class:`~wbqp.scan.localiser.Localiser`'s ``update``: the map pose is the last estimate
    composed with the odometry motion since its stamp (the odometry pose at that stamp interpolated from the
    :class:`OdometryHistory`), its covariance grown by the localiser's own prediction (:class:`~wbqp.scan.localiser.
    OdometryNoise`); an estimate older than ``max_age`` [s] is DEGRADED. ``topic`` names it in the reasons."""

    def __init__(self, topic: str, max_age: float, spec: LocalisationSpec):
        self.topic, self.max_age = topic, float(max_age)
        # the prediction alone (no scan is ever given: the matcher is never called)
        self._carry = Localiser(None, (0.0, 0.0, 0.0), noise=spec.noise)  # type: ignore[arg-type]
        self._history = OdometryHistory()
        self._new: tuple[float, np.ndarray, np.ndarray] | None = None
        self.stamp = math.nan  # the stamp of the estimate carried [s]

    @property
    def started(self) -> bool:
        return self._new is not None or math.isfinite(self.stamp)

    def on_estimate(self, stamp: float, pose: np.ndarray, covariance: np.ndarray) -> None:
        self._new = (float(stamp), np.array(pose, dtype=float), np.array(covariance, dtype=float))

    def add_odometry(self, stamp: float, odom: np.ndarray) -> None:
        """The odometry pose at ``stamp`` [s] (every tick, also before the first estimate)."""
        self._history.add(stamp, np.asarray(odom, dtype=float))

    def update(self, stamp: float, odom: np.ndarray, ranges=None, angles=None, scan_stamp: float = math.nan
               ) -> Estimate:
        o = np.asarray(odom, dtype=float)
        self._history.add(stamp, o)
        if self._new is not None:
            ts, pose, cov = self._new
            self._new = None
            used, o_then = self._history.at(min(ts, stamp))
            self._carry.reset(pose, cov)
            self._carry.update(used, o_then)  # the odometry at the estimate's stamp: the motion since is carried
            self.stamp = ts
        est = self._carry.update(stamp, o)
        age = stamp - self.stamp
        if est.status == LocalisationStatus.FAULT:
            return est
        if age > self.max_age:
            return est._replace(status=LocalisationStatus.DEGRADED,
                                reason=f"{self.topic} is {age:.2f} s old (max_age {self.max_age:g} s): carried on "
                                       "odometry")
        return est._replace(status=LocalisationStatus.OK, reason="")


class NodeLocalisation:
    """The controller's localisation (module docstring). ``mode`` "matcher" (``spec``'s localiser on ``grid``, or
    on the map topic when ``grid`` is None) or "external" (the estimates of ``pose_topic``, DEGRADED beyond
    ``max_age`` [s]); ``map_frame`` the frame maps and estimates must be in; the scanner's ``offset`` (dx, dy,
    dyaw) in base_link and range window [``range_min``, ``range_max``] [m] for the matcher; ``source`` where the map
    came from (:attr:`source`)."""

    def __init__(self, mode: str, spec: LocalisationSpec, *, map_frame: str = "map",
                 offset: tuple[float, float, float] = (0.0, 0.0, 0.0), range_min: float = 0.0,
                 range_max: float = math.inf, grid: OccupancyGrid | None = None, pose_topic: str = "",
                 max_age: float = 1.0, map_topic: str = "map", source: str = "", inside=None):
        if mode not in MODES:
            raise InputError(f"localisation: mode must be one of {MODES}, got {mode!r}")
        self.mode, self.spec, self.map_frame = mode, spec, map_frame
        self.offset, self.range_min, self.range_max = offset, float(range_min), float(range_max)
        self.inside = inside  # the beams' ranges inside the footprint (wbqp.scan.monitor.FrozenScan)
        self.pose_topic, self.map_topic = pose_topic, map_topic
        #: where the pose or map comes from: "file", "scene" (an experiment's scene rasterised), "topic", "external"
        self.source = source or ("external" if mode == "external" else "topic" if grid is None else "file")
        self.subscribe_map = mode == "matcher" and grid is None
        self.error = ""
        self.note = ""
        self.grid: OccupancyGrid | None = None
        self.localiser: Any = ExternalPose(pose_topic, max_age, spec) if mode == "external" else None
        self._started = False
        self._initial: tuple[np.ndarray, np.ndarray] | None = None
        self.last: Estimate | None = None
        if grid is not None:
            self._set_grid(grid)

    # ---------------------------------------------------------------- messages
    def on_map(self, frame: str, width: int, height: int, resolution: float, origin: Sequence[float],
               quat: Sequence[float], data: Any) -> None:
        """A nav_msgs/OccupancyGrid (:func:`grid_from_message`); a bad one is kept as :attr:`error`."""
        if frame != self.map_frame:
            self.error = f"map: frame '{frame}', expected '{self.map_frame}'"
            return
        try:
            grid = grid_from_message(width, height, resolution, origin, quat, data)
        except (InputError, ValueError, TypeError, OverflowError) as exc:
            self.error = str(exc) if str(exc).startswith("map:") else f"map: {exc}"
            return
        self.error = ""
        if grid != self.grid:
            self._set_grid(grid)

    def _set_grid(self, grid: OccupancyGrid) -> None:
        from wbqp.scan.matcher import ScanMatcher
        from wbqp.world.distance import DistanceField

        matcher = ScanMatcher(DistanceField(grid), self.range_min, self.range_max, self.spec.matcher)
        if self.localiser is None:
            self.localiser = self.spec.localiser_on(matcher, self.offset, self.inside)
        else:  # the estimate goes on in the new map
            self.localiser.matcher = matcher
        self.grid = grid

    def on_pose(self, frame: str, x: float, y: float, quat: Sequence[float], cov36: Sequence[float],
                stamp_ns: int) -> None:
        """An external estimate (geometry_msgs/PoseWithCovarianceStamped); a bad one is kept as :attr:`error`."""
        got = self._pose(self.pose_topic, frame, x, y, quat, cov36)
        if isinstance(got, str):
            self.error = got
            return
        self.error = ""
        self.localiser.on_estimate(stamp_ns * 1e-9, *got)

    def on_initial_pose(self, frame: str, x: float, y: float, quat: Sequence[float], cov36: Sequence[float]
                        ) -> None:
        """nav2's ``initialpose``: the matcher restarts there at the next tick; a bad one is ignored (:attr:`note`
        says why)."""
        got = self._pose("initialpose", frame, x, y, quat, cov36)
        if isinstance(got, str):
            self.note = f"{got}: ignored"
            return
        self.note = ""
        self._initial = got

    def _pose(self, name: str, frame: str, x: float, y: float, quat: Sequence[float], cov36: Sequence[float]
              ) -> tuple[np.ndarray, np.ndarray] | str:
        if frame != self.map_frame:
            return f"{name}: frame '{frame}', expected '{self.map_frame}'"
        if len(cov36) != 36:
            return f"{name}: a covariance of {len(cov36)} numbers, expected 36"
        if not (finite((x, y)) and finite(quat) and finite(cov36)):
            return f"{name}: non-finite pose or covariance"
        P = covariance3(cov36)
        P = 0.5 * (P + P.T)
        if np.any(np.diagonal(P) < 0.0):
            return f"{name}: a negative variance of x, y or yaw"
        return np.array([x, y, yaw_of(*quat)]), P

    # ---------------------------------------------------------------- ticks
    def odometry(self, stamp_ns: int, pose: np.ndarray) -> None:
        """Every tick's odometry base pose, before :meth:`waiting` is asked (an external estimate may be stamped
        before it arrives: the motion since is carried from the odometry then)."""
        if self.mode == "external":
            self.localiser.add_odometry(stamp_ns * 1e-9, pose)

    def waiting(self) -> str:
        """Why the controller cannot localise yet ("" when it can)."""
        if self.mode == "external":
            return "" if self.localiser.started else f"no estimate on '{self.pose_topic}' yet"
        return "" if self.localiser is not None else f"no map yet (waiting for the '{self.map_topic}' topic)"

    def step(self, stamp_ns: int, q_odom: np.ndarray, scan: Any, scan_stamp_ns: int, q: np.ndarray, inp: Any
             ) -> Estimate:
        """One tick (:func:`wbqp.control.loop.localise`): the believed configuration into ``q``, the estimate
        returned. ``scan``: the last valid scan (angles, ranges) or None, stamped ``scan_stamp_ns``."""
        loc, t = self.localiser, stamp_ns * 1e-9
        if self.mode == "matcher" and (not self._started or self._initial is not None):
            if self._initial is not None:
                loc.reset(*self._initial)
                self._initial = None
            else:
                loc.reset(q_odom[:3])
            self._started = True
        ranges, angles = (scan.ranges, scan.angles) if scan is not None else (None, None)
        self.last = localise(loc, t, q_odom, ranges, angles, scan_stamp_ns * 1e-9, q, inp)
        return self.last

    def text(self) -> str:
        """The localisation's state for the status message: "ok", "degraded: why", "fault: why", or why it waits."""
        if self.error:
            return f"invalid: {self.error}"
        wait = self.waiting()
        if wait:
            return f"waiting: {wait}"
        if self.last is None:
            return "starting"
        state = self.last.status.name.lower()
        text = f"{state}: {self.last.reason}" if self.last.reason else state
        return f"{text}; {self.note}" if self.note else text
