"""The two rclpy nodes: ``wbqp ros controller`` (:class:`ControllerNode` around :class:`~wbqp.ros.core.ControllerCore`)
and ``wbqp ros sim`` (:class:`SimNode` around the simulator and the scanner). Topics, parameters and the two
simulator modes: docs/ros.md. This module needs the extra ``wbqp[ros]``.

Both nodes handle SIGINT and SIGTERM themselves: the controller publishes one zero command and both exit 0, printing
a one-line JSON summary (ticks, latency figures, outcomes) on stdout.
"""

from __future__ import annotations

import json
import math
import signal
import time
from typing import Any

import numpy as np
import rclpy
from diagnostic_msgs.msg import DiagnosticStatus, KeyValue
from geometry_msgs.msg import PoseStamped, PoseWithCovarianceStamped, Twist
from nav_msgs.msg import OccupancyGrid, Odometry, Path
from rclpy.clock import Clock, ClockType
from rclpy.duration import Duration
from rclpy.executors import SingleThreadedExecutor
from rclpy.node import Node
from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy, qos_profile_sensor_data
from rosgraph_msgs.msg import Clock as ClockMsg
from sensor_msgs.msg import JointState, LaserScan
from std_msgs.msg import Float64MultiArray

from wbqp.control.interface import base_twist_in_world_axes
from wbqp.ros.core import ControllerCore, Tick, now_s
from wbqp.ros.localisation import covariance36
from wbqp.ros.params import ControllerParams, SimParams

#: names of the base entries of the stamped ``joint_command``: the base twist in base_link axes
BASE_COMMAND_NAMES = ("base_vx", "base_vy", "base_wz")
#: latency samples kept per node (preallocated)
MAX_SAMPLES = 200_000


def stamp_ns(stamp: Any) -> int:
    """builtin_interfaces/Time -> integer nanoseconds."""
    return int(stamp.sec) * 1_000_000_000 + int(stamp.nanosec)


def _set_stamp(stamp: Any, ns: int) -> None:
    stamp.sec, stamp.nanosec = divmod(ns, 1_000_000_000)


def _quat_z(yaw: float) -> tuple[float, float, float, float]:
    return 0.0, 0.0, math.sin(0.5 * yaw), math.cos(0.5 * yaw)


#: the map's QoS as nav2's map_server publishes it (the last map kept for late subscribers); the localised pose
#: is published the same way (as AMCL's amcl_pose): a volatile subscriber matches it too
LATCHED = QoSProfile(depth=1, reliability=ReliabilityPolicy.RELIABLE, durability=DurabilityPolicy.TRANSIENT_LOCAL)


def _percentiles(samples: np.ndarray) -> dict[str, float | int]:
    if samples.size == 0:
        return {"n": 0}
    return {"n": int(samples.size), "median": float(np.median(samples)), "p99": float(np.percentile(samples, 99)),
            "max": float(samples.max())}


class _Stop:
    """SIGINT/SIGTERM -> a flag the spin loop reads (rclpy's own handlers would shut the context down first and
    leave no way to publish the final zero command)."""

    def __init__(self) -> None:
        self.requested = False
        for sig in (signal.SIGINT, signal.SIGTERM):
            signal.signal(sig, self._handler)

    def _handler(self, signum: int, frame: Any) -> None:
        self.requested = True


def _init(ros_args: list[str]) -> None:
    from rclpy.signals import SignalHandlerOptions

    rclpy.init(args=["wbqp", "--ros-args", *ros_args] if ros_args else None,
               signal_handler_options=SignalHandlerOptions.NO)


def _spin(node: Node, stop: _Stop, done=lambda: False) -> None:
    ex = SingleThreadedExecutor()
    ex.add_node(node)
    try:
        while not stop.requested and not done() and rclpy.ok():
            ex.spin_once(timeout_sec=0.05)
    finally:
        ex.remove_node(node)


class ControllerNode(Node):
    """wbqp's controller as a node: sensor callbacks feed the core, a joint state (``sync: latest``) or a complete
    set of stamps (``sync: stamp``) runs a tick, a steady-clock timer at the control rate runs the watchdog."""

    def __init__(self, core: ControllerCore, params: ControllerParams):
        super().__init__("wbqp_controller")
        self.core, self.params = core, params
        tp = params.topics
        reliable = QoSProfile(depth=10)
        self.pub_twist = self.create_publisher(Twist, tp["cmd_vel"], reliable)
        self.pub_arm = self.create_publisher(Float64MultiArray, tp["arm_command"], reliable)
        self.pub_joint = self.create_publisher(JointState, tp["joint_command"], reliable)
        self.pub_status = self.create_publisher(DiagnosticStatus, tp["status"], reliable)
        self.pub_planned = self.create_publisher(Path, tp["planned_path"], QoSProfile(depth=1))
        self.pub_executed = self.create_publisher(Path, tp["executed_path"], QoSProfile(depth=1))
        self.create_subscription(JointState, tp["joint_states"], self._on_joint_state, reliable)
        self.create_subscription(Odometry, tp["odom"], self._on_odom, reliable)
        if "scan" in core.inputs.topics:
            self.create_subscription(LaserScan, tp["scan"], self._on_scan, qos_profile_sensor_data)
        if core.record is not None:
            self.create_subscription(Odometry, tp["ground_truth"], self._on_truth, reliable)
        self.create_subscription(PoseStamped, tp["goal"], self._on_goal, QoSProfile(depth=1))
        self.create_subscription(Path, tp["path"], self._on_path, QoSProfile(depth=1))
        self.create_timer(core.dt, self._watchdog, clock=Clock(clock_type=ClockType.STEADY_TIME))
        self.pub_pose = None
        if core.loc is not None:
            self._localisation_topics(core.loc, tp, reliable)
        self.twist, self.arm = Twist(), Float64MultiArray()
        self.joint = JointState()
        self.joint.name = [*BASE_COMMAND_NAMES, *core.robot.arm_joints]
        self.latency_us = np.zeros(MAX_SAMPLES)
        self.n_latency = 0
        self.ticks = 0
        self._planned_run = None
        self._ticked = False
        self._robot_name = core.robot.name

    def _localisation_topics(self, loc, tp: dict[str, str], reliable: QoSProfile) -> None:
        """The map (transient local), initial pose and external estimate subscriptions, the localised pose."""
        self.pub_pose = self.create_publisher(PoseWithCovarianceStamped, tp["localised_pose"], LATCHED)
        self.pose_msg = PoseWithCovarianceStamped()
        self.pose_msg.header.frame_id = loc.map_frame
        if loc.subscribe_map:
            self.create_subscription(OccupancyGrid, tp["map"], self._on_map, LATCHED)
        if loc.mode == "matcher":
            self.create_subscription(PoseWithCovarianceStamped, tp["initial_pose"], self._on_initial_pose, reliable)
        else:  # volatile and reliable: matches AMCL's transient-local publisher and volatile ones
            self.create_subscription(PoseWithCovarianceStamped, loc.pose_topic, self._on_pose, reliable)

    def _on_map(self, msg: OccupancyGrid) -> None:
        info, o = msg.info, msg.info.origin
        self._guard(time.perf_counter(), self.core.loc.on_map, msg.header.frame_id, info.width, info.height,
                    info.resolution, (o.position.x, o.position.y), (o.orientation.x, o.orientation.y,
                                                                    o.orientation.z, o.orientation.w), msg.data)

    def _pose_args(self, msg: PoseWithCovarianceStamped) -> tuple:
        p, o = msg.pose.pose.position, msg.pose.pose.orientation
        return msg.header.frame_id, p.x, p.y, (o.x, o.y, o.z, o.w), msg.pose.covariance

    def _on_pose(self, msg: PoseWithCovarianceStamped) -> None:
        self._guard(time.perf_counter(), self.core.loc.on_pose, *self._pose_args(msg), stamp_ns(msg.header.stamp))

    def _on_initial_pose(self, msg: PoseWithCovarianceStamped) -> None:
        self._guard(time.perf_counter(), self.core.loc.on_initial_pose, *self._pose_args(msg))

    def _publish_pose(self) -> None:
        """The estimate of the tick that localised: the base pose in the map, (x, y, yaw) covariance at [0, 1, 5]."""
        stamp, est = self.core.localised
        m = self.pose_msg
        _set_stamp(m.header.stamp, stamp)
        p, o = m.pose.pose.position, m.pose.pose.orientation
        p.x, p.y = float(est.pose[0]), float(est.pose[1])
        o.x, o.y, o.z, o.w = _quat_z(float(est.pose[2]))
        m.pose.covariance = covariance36(est.covariance)
        self.pub_pose.publish(m)

    # callbacks: every one catches everything (the node never dies) and ends in a safe publish
    def _guard(self, t_in: float, fn, *args) -> None:
        try:
            fn(*args)
            latest = self.params.sync == "latest" and fn == self.core.inputs.on_joint_state
            if latest or (self.params.sync == "stamp" and self.core.ready()):
                self._tick(t_in, self.core.inputs.topics["joint_states"].stamp)
        except Exception as exc:  # noqa: BLE001 - a bad message is a zero command and a status, never a crash
            self._publish(self.core.stop("error", f"internal error: {type(exc).__name__}: {exc}"), t_in)

    def _lag(self, stamp: int) -> float:
        """How old ``stamp`` [ns] is on the node's clock [s] (0 with ``check_stamps: false``)."""
        return (self.get_clock().now().nanoseconds - stamp) * 1e-9 if self.params.check_stamps else 0.0

    def _on_joint_state(self, msg: JointState) -> None:
        t, stamp = time.perf_counter(), stamp_ns(msg.header.stamp)
        self._guard(t, self.core.inputs.on_joint_state, msg.name, msg.position, stamp, now_s(), self._lag(stamp))

    def _on_odom(self, msg: Odometry) -> None:
        t, p, o = time.perf_counter(), msg.pose.pose.position, msg.pose.pose.orientation
        stamp = stamp_ns(msg.header.stamp)
        self._guard(t, self.core.inputs.on_odom, msg.header.frame_id, p.x, p.y, (o.x, o.y, o.z, o.w), stamp, now_s(),
                    self._lag(stamp))

    def _on_truth(self, msg: Odometry) -> None:
        p, o = msg.pose.pose.position, msg.pose.pose.orientation
        self._guard(time.perf_counter(), self.core.inputs.on_ground_truth, p.x, p.y, (o.x, o.y, o.z, o.w),
                    stamp_ns(msg.header.stamp), now_s())

    def _on_scan(self, msg: LaserScan) -> None:
        stamp = stamp_ns(msg.header.stamp)
        self._guard(time.perf_counter(), self.core.inputs.on_scan, msg.header.frame_id, msg.angle_min,
                    msg.angle_increment, msg.range_min, msg.range_max, msg.ranges, stamp, now_s(), self._lag(stamp))

    def _on_goal(self, msg: PoseStamped) -> None:
        p = msg.pose.position
        self._guard(time.perf_counter(), self.core.on_goal, msg.header.frame_id, (p.x, p.y, p.z), now_s())

    def _on_path(self, msg: Path) -> None:
        pts = np.array([(ps.pose.position.x, ps.pose.position.y, ps.pose.position.z) for ps in msg.poses])
        ts = np.array([stamp_ns(ps.header.stamp) * 1e-9 for ps in msg.poses])
        times = ts if ts.size >= 2 and np.all(np.diff(ts) > 0) else None
        self._guard(time.perf_counter(), self.core.on_path, msg.header.frame_id, pts.reshape(-1, 3), times,
                    now_s())

    def _watchdog(self) -> None:
        t = time.perf_counter()
        try:
            res = self.core.watchdog(now_s())
            if res is not None:
                self._publish(res, t)
            elif not self._ticked:  # no tick this period (an idle lockstep simulator): the status as a heartbeat
                self.pub_status.publish(self._status_msg(self.core.stop("idle", self.core.note)))
            self._ticked = False
        except Exception as exc:  # noqa: BLE001
            self._publish(self.core.stop("error", f"internal error: {type(exc).__name__}: {exc}"), t)

    def _tick(self, t_in: float, stamp: int) -> None:
        res = self.core.tick(now_s(), stamp)
        self._publish(res, t_in)
        if self.pub_pose is not None and self.core.localised is not None:
            self._publish_pose()
        us = (time.perf_counter() - t_in) * 1e6
        self.core.flush(us)
        self._ticked = True
        if res.run_tick and self.n_latency < MAX_SAMPLES:
            self.latency_us[self.n_latency] = us
            self.n_latency += 1
        self.ticks += 1
        run = self.core.run
        if run is not None and run is not self._planned_run:
            self._planned_run = run
            self.pub_planned.publish(self._path_msg(run.plan.path))
        if run is not None and run.k % 50 == 1:
            self.pub_executed.publish(self._path_msg(self.core.executed_path()))

    def _publish(self, res: Tick, t_in: float) -> None:
        """The command (twist, arm velocities, on a run tick the stamped joint command) then the status."""
        tw, v = self.twist, res.v_base
        tw.linear.x, tw.linear.y, tw.angular.z = float(v[0]), float(v[1]), float(v[2])
        self.pub_twist.publish(tw)
        self.arm.data = res.arm.tolist()
        self.pub_arm.publish(self.arm)
        if res.run_tick:
            _set_stamp(self.joint.header.stamp, res.stamp)
            self.joint.velocity = [*v.tolist(), *res.arm.tolist()]
            self.pub_joint.publish(self.joint)
        self.pub_status.publish(self._status_msg(res))

    def _status_msg(self, res: Tick) -> DiagnosticStatus:
        st = DiagnosticStatus()
        st.level = bytes([int(res.level)])
        st.name, st.hardware_id = "wbqp_controller", self._robot_name
        st.message = f"{res.state}: {res.reason}" if res.reason else res.state
        st.values = [KeyValue(key="state", value=res.state), KeyValue(key="reason", value=res.reason),
                     KeyValue(key="stamp", value=str(res.stamp if res.run_tick else -1))]
        if self.core.loc is not None:
            st.values.append(KeyValue(key="localisation", value=self.core.loc.text()))
        return st

    def _path_msg(self, points: np.ndarray) -> Path:
        msg = Path()
        msg.header.frame_id = self.core.ref_frame
        msg.header.stamp = self.get_clock().now().to_msg()
        poses = []
        for p in points:
            ps = PoseStamped()
            ps.header.frame_id = msg.header.frame_id
            ps.pose.position.x, ps.pose.position.y, ps.pose.position.z = float(p[0]), float(p[1]), float(p[2])
            ps.pose.orientation.w = 1.0
            poses.append(ps)
        msg.poses = poses
        return msg

    def publish_zero(self, why: str) -> None:
        """The one zero command of a shutdown."""
        self._publish(self.core.stop("stopped", why), time.perf_counter())

    def wait_delivered(self, timeout: float) -> bool:
        """Wait until every matched reader acknowledged the commands and status published (reliable writers), at
        most ``timeout`` [s] in all; whether they did. A reader that is gone or stuck cannot hold the shutdown."""
        end = time.monotonic() + timeout
        ok = True
        for pub in (self.pub_twist, self.pub_arm, self.pub_joint, self.pub_status):
            left = max(0.0, end - time.monotonic())
            ok = pub.wait_for_all_acked(Duration(nanoseconds=int(left * 1e9))) and ok
        return ok

    def summary(self) -> dict[str, Any]:
        return {"node": "controller", "ticks": self.ticks, "latency_us": _percentiles(self.latency_us[:self.n_latency]),
                "outcomes": self.core.outcomes, "runs": [str(p) for p in self.core.runs_written]}


def run_controller(core: ControllerCore, params: ControllerParams, ros_args: list[str], *, once: bool = False
                   ) -> dict[str, Any]:
    """Spin the controller until SIGINT/SIGTERM (``once``: or until the first reference ended); then one zero
    command, the run file of a running reference, and the summary (returned)."""
    stop = _Stop()
    _init(ros_args)
    node = ControllerNode(core, params)
    try:
        _spin(node, stop, (lambda: bool(core.outcomes)) if once else (lambda: False))
        node.publish_zero("node shut down")
        node.wait_delivered(1.0)
        core.shutdown()
        return node.summary()
    finally:
        node.destroy_node()
        rclpy.try_shutdown()


class SimNode(Node):
    """The simulator as a node (docs/ros.md). Real time (default): a steady timer at 1/dt steps the simulator
    with the latest twist and arm command (zero when older than ``command_timeout``) and publishes the state,
    stamped with the ROS clock. ``lockstep``: the state is stamped with simulated time (and ``/clock`` is
    published), and the simulator steps once per stamped ``joint_command`` answering its current state (the timer
    only re-publishes the state while the controller is idle)."""

    def __init__(self, robot, sim, scanner, params: SimParams, *, lockstep: bool = False, clock: bool = False):
        super().__init__("wbqp_sim")
        self.robot, self.sim, self.scanner, self.params = robot, sim, scanner, params
        self.lockstep, self.sim_time = lockstep, clock or lockstep
        self.dt = sim.config.dt
        self.dt_ns = round(self.dt * 1e9)
        tp, reliable = params.topics, QoSProfile(depth=10)
        self.pub_js = self.create_publisher(JointState, tp["joint_states"], reliable)
        self.pub_odom = self.create_publisher(Odometry, tp["odom"], reliable)
        self.pub_truth = self.create_publisher(Odometry, tp["ground_truth"], reliable)
        self.pub_scan = self.create_publisher(LaserScan, tp["scan"], qos_profile_sensor_data) if scanner else None
        self.pub_clock = self.create_publisher(ClockMsg, "/clock", reliable) if self.sim_time else None
        self.create_subscription(Twist, tp["cmd_vel"], self._on_twist, reliable)
        self.create_subscription(Float64MultiArray, tp["arm_command"], self._on_arm, reliable)
        self.create_subscription(JointState, tp["joint_command"], self._on_joint_command, reliable)
        self.create_timer(self.dt, self._on_timer, clock=Clock(clock_type=ClockType.STEADY_TIME))
        na = robot.n_arm
        self.v_base, self.arm = np.zeros(3), np.zeros(na)
        self.t_twist = self.t_arm = -math.inf
        self.qd = np.zeros(robot.nq)
        self.scan = scanner.scanner.new_scan() if scanner else None
        self.stamp = 0
        self.published_at = 0.0
        self.stepped = False
        self.started = False
        self.republished = False
        self.rtt_us = np.zeros(MAX_SAMPLES)
        self.n_rtt = 0
        self.rejected = 0
        self._odom_prev = sim.q_odom[:3].copy()
        self._msgs = self._make_messages()

    def _make_messages(self) -> dict[str, Any]:
        fr, robot = self.params.frames, self.robot
        js = JointState()
        js.name = list(robot.arm_joints)
        odom, truth = Odometry(), Odometry()
        odom.header.frame_id, odom.child_frame_id = fr["odom"], fr["base"]
        truth.header.frame_id, truth.child_frame_id = fr["world"], fr["base"]
        msgs = {"js": js, "odom": odom, "truth": truth, "clock": ClockMsg()}
        if self.scanner is not None:
            spec = self.scanner.scanner.spec
            scan = LaserScan()
            scan.header.frame_id = spec.frame
            scan.angle_min, scan.angle_max = float(spec.angle_min), float(spec.angle_max)
            scan.angle_increment = float((spec.angle_max - spec.angle_min) / max(spec.beams - 1, 1))
            scan.scan_time, scan.range_min, scan.range_max = self.dt, float(spec.range_min), float(spec.range_max)
            msgs["scan"] = scan
        return msgs

    def _on_twist(self, msg: Twist) -> None:
        v = (msg.linear.x, msg.linear.y, msg.angular.z)
        if all(math.isfinite(x) for x in v):
            self.v_base[:], self.t_twist = v, now_s()
        else:
            self.rejected += 1

    def _on_arm(self, msg: Float64MultiArray) -> None:
        data = np.asarray(msg.data, dtype=float)
        if data.shape == self.arm.shape and np.all(np.isfinite(data)):
            self.arm[:], self.t_arm = data, now_s()
        else:
            self.rejected += 1

    def _on_joint_command(self, msg: JointState) -> None:
        if stamp_ns(msg.header.stamp) != self.stamp or self.published_at == 0.0:
            return
        if self.n_rtt < MAX_SAMPLES and not self.republished:
            self.rtt_us[self.n_rtt] = (time.perf_counter() - self.published_at) * 1e6
            self.n_rtt += 1
        if not self.lockstep:
            return
        v = np.asarray(msg.velocity, dtype=float)
        if v.shape != (3 + self.robot.n_arm,) or not np.all(np.isfinite(v)):
            self.rejected += 1
            return
        self._step(v[:3], v[3:])
        self._publish_state()

    def _on_timer(self) -> None:
        if self.lockstep:
            if not self.stepped:
                self._publish_state(again=self.started)
            self.stepped = False
            return
        if self.started:
            now, timeout = now_s(), self.params.command_timeout
            v = self.v_base if now - self.t_twist <= timeout else np.zeros(3)
            arm = self.arm if now - self.t_arm <= timeout else np.zeros(self.robot.n_arm)
            self._step(v, arm)
        self._publish_state()

    def _step(self, v_base: np.ndarray, arm: np.ndarray) -> None:
        sim, qd = self.sim, self.qd
        self._odom_prev[:] = sim.q_odom[:3]
        qd[:3] = base_twist_in_world_axes(sim.q_odom, v_base)
        qd[3:] = arm
        sim.step(qd)
        self.stepped = True

    def _publish_state(self, again: bool = False) -> None:
        """Publish the current state (``again``: the same messages once more, no new scan)."""
        m, sim = self._msgs, self.sim
        if not again:
            self.started = True
            self.stamp = sim.tick * self.dt_ns if self.sim_time else self.get_clock().now().nanoseconds
            q, qo = sim.q_true, sim.q_odom
            for key in ("js", "odom", "truth"):
                _set_stamp(m[key].header.stamp, self.stamp)
            m["js"].position = q[3:].tolist()
            m["js"].velocity = sim.qd_true[3:].tolist()
            for msg, pose in ((m["odom"], qo), (m["truth"], q)):
                p, o = msg.pose.pose.position, msg.pose.pose.orientation
                p.x, p.y, p.z = float(pose[0]), float(pose[1]), 0.0
                o.x, o.y, o.z, o.w = _quat_z(float(pose[2]))
            d = (qo[:3] - self._odom_prev) / self.dt
            c, s = math.cos(qo[2]), math.sin(qo[2])
            tw = m["odom"].twist.twist
            tw.linear.x, tw.linear.y, tw.angular.z = c * d[0] + s * d[1], -s * d[0] + c * d[1], float(d[2])
            if self.scanner is not None:
                self.scanner.scan(q, out=self.scan)
                _set_stamp(m["scan"].header.stamp, self.stamp)
                r = self.scan.ranges
                m["scan"].ranges = r.astype(np.float32).tolist()  # REP 117: +inf, -inf and NaN as they are
            if self.pub_clock is not None:
                _set_stamp(m["clock"].clock, self.stamp)
        if self.pub_clock is not None:
            self.pub_clock.publish(m["clock"])
        self.pub_truth.publish(m["truth"])
        self.pub_odom.publish(m["odom"])
        if self.pub_scan is not None:
            self.pub_scan.publish(m["scan"])
        if not again:
            self.published_at = time.perf_counter()
        self.republished = again
        self.pub_js.publish(m["js"])

    def summary(self) -> dict[str, Any]:
        return {"node": "sim", "ticks": self.sim.tick, "t": self.sim.t, "lockstep": self.lockstep,
                "round_trip_us": _percentiles(self.rtt_us[:self.n_rtt]), "rejected_commands": self.rejected,
                "q_true": self.sim.q_true.tolist(), "q_odom": self.sim.q_odom.tolist()}


def run_sim(robot, sim, scanner, params: SimParams, ros_args: list[str], *, lockstep: bool, clock: bool
            ) -> dict[str, Any]:
    """Spin the simulator until SIGINT/SIGTERM; returns its summary."""
    stop = _Stop()
    _init(ros_args)
    node = SimNode(robot, sim, scanner, params, lockstep=lockstep, clock=clock)
    try:
        _spin(node, stop)
        return node.summary()
    finally:
        node.destroy_node()
        rclpy.try_shutdown()


def summary_line(data: dict[str, Any]) -> str:
    """The summary a node prints on exit: one JSON line."""
    return json.dumps(data)
