"""The controller node without ROS: one tick of the closed loop, the reference it follows, the run file (docs/ros.md).

The node (:mod:`wbqp.ros.nodes`) hands every sensor message to an ``on_*`` method of :attr:`ControllerCore.inputs`
(:class:`wbqp.ros.inputs.Inputs`, the input checks) and every goal or path to :meth:`ControllerCore.on_goal` /
:meth:`ControllerCore.on_path`, as plain values, and publishes what :meth:`ControllerCore.tick`,
:meth:`ControllerCore.watchdog` and :meth:`ControllerCore.stop` return. A tick runs the same objects in the same
order as one iteration of :func:`wbqp.control.loop.run_loop`::

    q        = [odom x, y, yaw, arm joints by name]         the believed configuration
    hits     = scan ranges mapped to odom through the believed scanner pose (loop.BelievedHits)
    cmd      = executor.command(t, tool pose)             t = joint-state stamp - stamp of the run's first tick
    out, us  = safe_solve(resolver, input)                never raises (both: loop.control_tick)
    publish  out.qd (base in base_link axes); the tick that ends the run (reached, stopped, timeout) publishes zero

With localisation (:mod:`wbqp.ros.localisation`: the own matcher on a map, or an external estimate) the tick's
first step is the loop's (``loop.localise``): q = odometry's with the estimate's base pose in the map, a FAULT the
tick's scan fault; goals and paths are then in the map frame, and until there is a map (or a first estimate) the
robot is held with the status ``degraded``.

Safety (each tick, before anything else): an input older than ``input_timeout`` on the steady clock (default 3
control periods), a joint state without an arm joint (or with an unknown name in its place), NaN or inf in any
value used, a goal or path in another frame than odom (the map when localising) -> a zero command and a status
naming the cause. No method raises: an unexpected exception is a zero command with the status ``error``.
"""

from __future__ import annotations

import math
import time
from collections.abc import Sequence
from dataclasses import dataclass, field
from enum import IntEnum
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

from wbqp.control.interface import InputCheck, ResolverInput, ResolverOutput, Status, base_twist_in_base_axes
from wbqp.control.loop import LOC_FAULT, BelievedHits, Recorder, control_tick, pose7, tick_count
from wbqp.control.reference import Plan, rolled_path, world_plan
from wbqp.control.runfile import run_record, save_run
from wbqp.errors import WbqpError
from wbqp.robots.frames import world_to_base
from wbqp.robots.scanner import scanner_offset
from wbqp.ros.inputs import Inputs, finite
from wbqp.ros.params import ControllerParams
from wbqp.scan.polar import compose

if TYPE_CHECKING:
    from wbqp.ros.localisation import NodeLocalisation

#: run-file scan rows: one scan every this many ticks, as ``run.scan_every`` of an experiment
SCAN_EVERY = 10
#: the longest run a run file holds [s] (rows are allocated once per run)
RECORD_MAX_TIME = 600.0


class Level(IntEnum):
    """diagnostic_msgs/DiagnosticStatus levels of the status topic."""

    OK = 0
    WARN = 1
    ERROR = 2
    STALE = 3


#: status word -> level: idle/ok/reached are OK, degraded/timeout WARN, stopped/invalid/error ERROR, stale STALE
LEVELS = {"idle": Level.OK, "ok": Level.OK, "reached": Level.OK, "degraded": Level.WARN, "timeout": Level.WARN,
          "stopped": Level.ERROR, "invalid": Level.ERROR, "error": Level.ERROR, "stale": Level.STALE}


@dataclass
class Tick:
    """What the node publishes after one tick. ``qd`` (nq,) in the believed frame's axes (odom; the map when
    localising); ``v_base`` (3,) = (vx, vy [m/s], wz [rad/s]) in base_link axes; ``arm`` (n_arm,) [rad/s];
    ``state`` a key of :data:`LEVELS`; ``run_tick``: a tick of a running reference whose command the robot
    executes (the stamped ``joint_command`` is published)."""

    qd: np.ndarray
    v_base: np.ndarray
    arm: np.ndarray
    state: str = "idle"
    reason: str = ""
    run_tick: bool = False
    stamp: int = 0

    @property
    def level(self) -> Level:
        return LEVELS[self.state]


@dataclass
class _Run:
    """The reference being followed: its plan, executor, first stamp, tick count and record."""

    plan: Plan
    executor: Any
    source: str
    stamp0: int = -1
    k: int = 0
    rec: Recorder | None = None
    n_scans: int = 0
    executed: list[np.ndarray] = field(default_factory=list)
    outcome: str = ""


class ControllerCore:
    """The controller node's logic (module doc). ``library``: the DMP goals are rolled out with (or None);
    ``scene``: the map given to resolvers that use one; ``record``: run-file path (None: no run file)."""

    def __init__(self, robot, resolver, params: ControllerParams, rate: float, *, library=None, scene=None,
                 record: str | Path | None = None, controller_file: str = "", config: dict | None = None,
                 localisation: NodeLocalisation | None = None):
        self.robot, self.resolver, self.params = robot, resolver, params
        self.dt = 1.0 / rate
        timeout = params.input_timeout if params.input_timeout is not None else 3.0 * self.dt
        self.library, self.scene, self.record = library, scene, Path(record) if record is not None else None
        self.controller_file, self.config = controller_file, config or {}
        nq, na = robot.nq, robot.n_arm
        self.q = np.zeros(nq)
        self._q_true = np.zeros(nq)
        self.inp = ResolverInput(0.0, self.dt, np.zeros(nq), np.zeros(nq), np.zeros(6), np.zeros(3), np.eye(3))
        self.check = InputCheck(robot)
        self._zero = Tick(np.zeros(nq), np.zeros(3), np.zeros(na))
        self._out = Tick(np.zeros(nq), np.zeros(3), np.zeros(na))
        #: the scanner's (dx, dy, dyaw) in base_link (wbqp.robots.scanner), None without the scan input
        self.scanner = scanner_offset(robot) if params.topics["scan"] else None
        self._hits, self._record_hits = BelievedHits(), BelievedHits()  # the tick's, the run file's (own buffers)
        self.inputs = Inputs(robot, params.frames["odom"], timeout, self.scanner is not None)
        #: the localisation (None: the controller believes odometry), the frame goals and paths are in, the
        #: odometry's configuration and this tick's (stamp [ns], estimate) when it localised
        self.loc = localisation
        self.ref_frame = params.frames["map"] if localisation is not None else params.frames["odom"]
        self._q_odom = np.zeros(nq)
        self.localised: tuple[int, Any] | None = None
        self.pending: tuple[str, Any] | None = None
        self._post: tuple | None = None
        self.run: _Run | None = None
        self.note = "waiting for a goal"
        self.last_stamp = -1
        self.runs_written: list[Path] = []
        self.outcomes: list[str] = []
        self._clearance = None
        if scene is not None and scene.primitives() and self.record is not None:
            from wbqp.sim.setup import ground_truth

            self._clearance = ground_truth(robot, scene)

    # ---------------------------------------------------------------- reference
    def on_goal(self, frame: str, position: Sequence[float], now: float) -> None:
        """A geometry_msgs/PoseStamped goal of the tool (its orientation is not used: the primitives are
        positions). Replaces the running reference; a bad goal stops the robot."""
        self._command_in(frame, "goal", lambda: ("goal", np.array(position, dtype=float)), finite(position))

    def on_path(self, frame: str, points: np.ndarray, times: np.ndarray | None, now: float) -> None:
        """A nav_msgs/Path of tool positions (N, 3) in odom; ``times`` (N,) [s] from the poses' stamps or None."""
        pts = np.asarray(points, dtype=float)
        ok = pts.ndim == 2 and pts.shape[0] >= 1 and pts.shape[1] == 3 and finite(pts)
        self._command_in(frame, "path", lambda: ("path", (pts, times)), ok)

    def _command_in(self, frame: str, what: str, make, finite: bool) -> None:
        odom = self.ref_frame
        if frame != odom:
            self._abort(f"{what} in frame '{frame}', expected '{odom}': ignored")
        elif not finite:
            self._abort(f"{what} has non-finite or no positions: ignored")
        elif what == "goal" and self.library is None:
            self._abort("goal ignored: no --library to roll a primitive out with (send a nav_msgs/Path instead)")
        else:
            self.pending = make()
            self.note = ""

    def _abort(self, why: str) -> None:
        if self.run is not None:
            self._end_run(f"stopped: {why}")
        self.pending, self.note = None, why

    # ---------------------------------------------------------------- ticks
    def ready(self) -> bool:
        """``sync: stamp``: joint state, odometry and scan (and the ground truth once seen) carry one new stamp."""
        if self.inputs.topics["joint_states"].stamp <= self.last_stamp and self.pending is None:
            return False
        return self.inputs.one_stamp(with_truth=self.record is not None)

    def watchdog(self, now: float) -> Tick | None:
        """Every control period: a zero command with the status ``stale`` when an input is too old, else None."""
        state, why = self.inputs.problem(now)
        return self.stop(state, why) if state == "stale" else None

    def tick(self, now: float, stamp: int) -> Tick:
        """One tick on the joint state stamped ``stamp`` [ns]; never raises."""
        try:
            return self._tick(now, stamp)
        except Exception as exc:  # noqa: BLE001 - the node never dies: a zero command and the cause
            self.run, self._post = None, None
            return self.stop("error", f"internal error: {type(exc).__name__}: {exc}")

    def stop(self, state: str, why: str) -> Tick:
        """The zero command with the status ``state`` (a key of :data:`LEVELS`) and the reason ``why``; the same
        object every time (the node publishes it before the next call)."""
        z = self._zero
        z.state, z.reason, z.run_tick = state, why, False
        return z

    def _tick(self, now: float, stamp: int) -> Tick:
        self.flush()
        state, why = self.inputs.problem(now)
        if state:
            return self.stop(state, why)
        self.last_stamp = stamp
        q = self.q
        sensors = self.inputs
        q[:3], q[3:] = sensors.base, sensors.arm
        self.localised = None
        if self.loc is not None:
            held = self._localise(stamp)
            if held is not None:
                return held
        if self.pending is not None:
            self._start(stamp)
        run = self.run
        if run is None:
            return self.stop("idle", self.note)
        robot, inp = self.robot, self.inp
        t = (stamp - run.stamp0) * 1e-9
        if self.scanner is not None:
            inp.scan_angles, inp.scan_ranges = sensors.scan.angles, sensors.scan.ranges
            inp.obstacle_points = self._hits(sensors.scan, compose(q, self.scanner))
            # the scan's own stamp on the run's clock: the resolvers' scan monitor judges its age and whether a
            # new message repeats the last one's ranges (a frozen driver)
            inp.scan_time = (self.inputs.topics["scan"].stamp - run.stamp0) * 1e-9
        M = robot.frame_placement(q, robot.tool_frame)
        cmd, out, us = control_tick(run.executor, self.resolver, inp, t, q, M, self.check)
        self._q_true[:] = q
        if np.all(np.isfinite(sensors.truth)):
            self._q_true[:3] = sensors.truth
        self._post = (run, t, cmd, out, us)
        outcome = ""
        if cmd.done:
            outcome = "reached"
        elif self.params.end_on_stop and out.status == Status.STOPPED:
            outcome = f"stopped: {out.reason}"
        elif t + 0.5 * self.dt >= self.params.max_time:
            outcome = "timeout"
        if outcome and outcome != "timeout":
            self._end_run(outcome)
            return self.stop("reached" if outcome == "reached" else "stopped", outcome)
        res = self._out
        res.qd[:] = out.qd
        res.v_base[:] = base_twist_in_base_axes(q, out.qd)
        res.arm[:] = out.qd[3:]
        res.state, res.reason, res.run_tick, res.stamp = out.status.name.lower(), out.reason, True, stamp
        if self.localised is not None:
            self._localisation_status(res)
        inp.qd_prev[:] = out.qd
        if outcome:
            self._end_run(outcome)
        return res

    # ---------------------------------------------------------------- localisation
    def _localise(self, stamp: int) -> Tick | None:
        """The loop's localisation step for this tick (``self.q`` becomes the believed configuration); a zero
        command while there is nothing to localise with (no map, no estimate yet) or its message was bad."""
        loc = self.loc
        loc.odometry(stamp, self.q[:3])
        if loc.error:
            return self.stop("invalid", loc.error)
        wait = loc.waiting()
        if wait:
            return self.stop("degraded", f"localisation: {wait}: base and arm held")
        self._q_odom[:] = self.q
        scan = self.inputs.scan if self.scanner is not None else None
        scan_stamp = self.inputs.topics["scan"].stamp if scan is not None else -1
        est = loc.step(stamp, self._q_odom, scan, scan_stamp, self.q, self.inp)
        self.localised = (stamp, est)
        return None

    def _localisation_status(self, res: Tick) -> None:
        """A DEGRADED estimate makes an OK tick ``degraded`` and is said after the resolver's reason of a degraded
        one (a FAULT already is the resolver's, through the scan fault)."""
        est = self.localised[1]
        if est.status == 0 or est.status == LOC_FAULT or res.state not in ("ok", "degraded"):
            return
        why = f"localisation: {est.reason}"
        res.reason = f"{res.reason}; {why}" if res.state == "degraded" and res.reason else why
        res.state = "degraded"

    def _loc_meta(self) -> dict[str, Any]:
        loc = self.loc
        more = {"pose_topic": loc.pose_topic} if loc.mode == "external" else loc.spec.as_dict()
        return {"mode": loc.mode, "source": loc.source, **more}

    def _start(self, stamp: int) -> None:
        """Plan the pending goal or path from the believed configuration and start following it."""
        kind, data = self.pending
        self.pending = None
        if self.run is not None:
            self._end_run("stopped: replaced by a new reference")
        robot, q = self.robot, self.q
        try:
            if kind == "goal":
                pl = self._goal_plan(data)
            else:
                pl = self._path_plan(*data)
            executor = self.params.executor.build(pl, robot, q[:3].copy())
        except WbqpError as exc:
            self.note = f"{kind} rejected: {exc}"
            return
        self.resolver.reset(q.copy())
        M0 = robot.frame_placement(q, robot.tool_frame)
        executor.reset(M0.translation.copy(), M0.rotation.copy())
        self.inp.qd_prev[:] = 0.0
        run = _Run(pl, executor, kind, stamp0=stamp)
        if self.record is not None:
            T = tick_count(RECORD_MAX_TIME, self.dt)
            beams = self.robot.scanner.beams if self.scanner is not None else 0
            run.rec = Recorder(T, robot.nq, beams, T // SCAN_EVERY + 1, localised=self.loc is not None)
        self.run = run

    def _goal_plan(self, goal: np.ndarray) -> Plan:
        """The library primitive rolled out from the tool's position to ``goal`` in base_link of the current base
        pose (as ``wbqp run`` does at its start pose), mapped to odom."""
        robot, q, p = self.robot, self.q, self.params
        base = q[:3].copy()
        p0_base, _ = robot.frame_pose_in_base(q)
        g_base = world_to_base(robot, base, goal)
        dmp = self.library
        roll = dmp.rollout(y0=p0_base, goal=g_base, tau=p.tau, duration=p.duration)
        t, path, vel = rolled_path(p0_base, roll)
        params = {"n_bfs": dmp.n_bfs, "tau": p.tau, "dt": dmp.dt, "formulation": dmp.formulation,
                  "integrator": dmp.integrator, "alpha_y": dmp.alpha_y, "duration": p.duration}
        return world_plan(robot, base, np.zeros((0, 3)), t, path, vel, g_base, dmp, params)

    def _path_plan(self, points: np.ndarray, times: np.ndarray | None) -> Plan:
        if times is None or points.shape[0] < 2:
            t = np.arange(points.shape[0]) * self.dt
            vel = np.zeros_like(points)
        else:
            t = times - times[0]
            vel = np.gradient(points, t, axis=0)
        if times is None and self.params.executor.kind == "time_tracker":
            raise WbqpError("the time_tracker executor needs path poses with increasing stamps")
        return Plan(np.zeros((0, 3)), t, points, vel, points[-1].copy(), None, {})

    # ---------------------------------------------------------------- record
    def flush(self, latency_us: float = math.nan) -> None:
        """Record the last tick (after its command went out: the record is not in the latency) with the node's
        time from the joint state in to the command out [us]; save the run file of a run that ended."""
        post, self._post = self._post, None
        if post is None:
            return
        run = post[0]
        self._record(*post, latency_us)
        run.k += 1
        if run.outcome:
            self._save(run)

    def _record(self, run: _Run, t: float, cmd, out: ResolverOutput, us: float, latency_us: float) -> None:
        q = self.q
        M = self.robot.frame_placement(q, self.robot.tool_frame)
        if run.k % SCAN_EVERY == 0 or not run.executed:
            run.executed.append(M.translation.copy())
        rec = run.rec
        if rec is None or run.k >= rec.T:
            return
        a, k, qt = rec.a, run.k, self._q_true
        pose7(M, a["ee_believed"][k])
        pose7(self.robot.frame_placement(qt, self.robot.tool_frame), a["ee_true"][k])
        rec.tick(k, t, qt, self._q_odom if self.loc is not None else q, cmd, out, us)
        if self.loc is not None and self.localised is not None:
            rec.localisation(k, q, self.localised[1])
        rec.info(k, {"latency_us": latency_us})
        if self._clearance is not None:
            a["clearance_base"][k], a["clearance_arm"][k] = self._clearance(qt)
        if self.scanner is not None and k % SCAN_EVERY == 0 and run.n_scans < a["scan_t"].shape[0]:
            a["scan_t"][run.n_scans] = t
            pts = a["scan_points"][run.n_scans]
            pts[:] = np.nan
            scan = self.inputs.scan
            if scan.ranges.shape[0] == pts.shape[0]:
                hit = np.isfinite(scan.ranges)
                pts[hit] = self._record_hits(scan, compose(q, self.scanner))
            run.n_scans += 1

    def _end_run(self, outcome: str) -> None:
        """The running reference ends with ``outcome``; its run file is saved once its last tick is recorded."""
        run, self.run = self.run, None
        if run is None:
            return
        self.outcomes.append(outcome)
        self.note = f"{run.source} {outcome}"
        run.outcome = outcome
        if self._post is None or self._post[0] is not run:
            self._save(run)

    def _save(self, run: _Run) -> None:
        if run.rec is None:
            return
        outcome = run.outcome
        n = min(run.k, run.rec.T)
        pl, robot, p = run.plan, self.robot, self.params
        arrays, meta = run_record(
            run.rec.arrays(n, run.n_scans), pl, robot, goal_tolerance=p.goal_tolerance,
            safety_distance=p.safety_distance, outcome=outcome,
            base_locked=bool(getattr(robot, "base_locked", False)), experiment="ros", experiment_file=None,
            controller=self.resolver.name, controller_file=self.controller_file,
            config=self.config, seed=None, trial=None, primitive=run.source, primitive_index=None,
            goal_index=len(self.outcomes) - 1, scene=str(p.scene) if p.scene is not None else None,
            executor=p.executor.data, simulation=None, source="wbqp ros controller",
            ground_truth=bool(np.all(np.isfinite(self.inputs.truth))),
            **({"localisation": self._loc_meta()} if self.loc is not None else {}))
        path = self.record
        if self.runs_written:
            path = path.with_name(f"{path.stem}-{len(self.runs_written) + 1}{path.suffix}")
        save_run(path, arrays, meta)
        self.runs_written.append(path)

    def shutdown(self) -> None:
        """End a running reference (its run file is written) before the node exits."""
        self.flush()
        if self.run is not None:
            self._end_run("stopped: node shut down")

    def executed_path(self) -> np.ndarray:
        """The believed tool positions of the current run (every 10th tick), (n, 3)."""
        return np.array(self.run.executed) if self.run is not None and self.run.executed else np.zeros((0, 3))


def now_s() -> float:
    """The steady clock the input timeouts use [s]."""
    return time.monotonic()
