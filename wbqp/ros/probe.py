"""Two nodes in two processes, and a probe node in this one: what the ROS tests and benchmarks/ros_latency.py use.

:func:`isolated_env` gives child processes a private ROS graph (a random ``ROS_DOMAIN_ID``, discovery restricted to
localhost); :class:`Probe` publishes goals and paths and keeps every status and command the controller sent, with
the steady-clock time it arrived. Needs the extra ``wbqp[ros]``.
"""

from __future__ import annotations

import os
import random
import signal
import subprocess
import sys
import time
from dataclasses import dataclass, field

import numpy as np
import rclpy
from diagnostic_msgs.msg import DiagnosticStatus
from geometry_msgs.msg import PoseStamped, PoseWithCovarianceStamped, Twist
from nav_msgs.msg import OccupancyGrid, Odometry, Path
from rclpy.context import Context
from rclpy.executors import SingleThreadedExecutor
from rclpy.node import Node
from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy
from std_msgs.msg import Float64MultiArray


def isolated_env(domain_id: int | None = None) -> dict[str, str]:
    """This process's environment with a random ROS domain (1..100) and localhost-only discovery."""
    env = dict(os.environ)
    env["ROS_DOMAIN_ID"] = str(domain_id if domain_id is not None else random.SystemRandom().randint(1, 100))
    env["ROS_AUTOMATIC_DISCOVERY_RANGE"] = "LOCALHOST"
    env.pop("ROS_STATIC_PEERS", None)
    return env


def start(args: list[str], env: dict[str, str], log) -> subprocess.Popen:
    """``wbqp ARGS...`` as a child process (stdout: its JSON summary; stderr into ``log``)."""
    return subprocess.Popen([sys.executable, "-m", "wbqp.cli", *args], env=env, stdout=subprocess.PIPE,
                            stderr=log, text=True)


def stop(proc: subprocess.Popen, sig: int = signal.SIGTERM, timeout: float = 60.0) -> tuple[int, str]:
    """Send ``sig`` and wait; returns (exit code, stdout)."""
    if proc.poll() is None:
        proc.send_signal(sig)
    try:
        out, _ = proc.communicate(timeout=timeout)
    except subprocess.TimeoutExpired:
        proc.kill()
        out, _ = proc.communicate()
    return proc.returncode, out


@dataclass
class Heard:
    """Everything the probe received: (steady time [s], value) per topic."""

    status: list[tuple[float, str, str, int]] = field(default_factory=list)
    twist: list[tuple[float, tuple[float, float, float]]] = field(default_factory=list)
    arm: list[tuple[float, tuple[float, ...]]] = field(default_factory=list)
    #: per topic of :meth:`Probe.listen_poses`: (stamp [ns], frame, (x, y, yaw), 6 x 6 covariance as 36 numbers)
    poses: dict[str, list[tuple[int, str, tuple[float, float, float], tuple[float, ...]]]] = field(
        default_factory=dict)


class Probe:
    """A node in this process on the children's domain: ``send_goal``/``send_path``, ``spin_until``."""

    def __init__(self, env: dict[str, str], topics: dict[str, str] | None = None):
        t = {"goal": "goal_pose", "path": "reference_path", "status": "status", "cmd_vel": "cmd_vel",
             "arm_command": "arm_controller/commands", **(topics or {})}
        self.context = Context()
        rclpy.init(context=self.context, domain_id=int(env["ROS_DOMAIN_ID"]))
        self.node = Node("wbqp_probe", context=self.context)
        self.executor = SingleThreadedExecutor(context=self.context)
        self.executor.add_node(self.node)
        self.heard = Heard()
        self.map_publishers: list = []
        self.pose_publishers: dict = {}
        q = QoSProfile(depth=100)
        self.pub_goal = self.node.create_publisher(PoseStamped, t["goal"], QoSProfile(depth=1))
        self.pub_path = self.node.create_publisher(Path, t["path"], QoSProfile(depth=1))
        self.subs = [self.node.create_subscription(DiagnosticStatus, t["status"], self._status, q),
                     self.node.create_subscription(Twist, t["cmd_vel"], self._twist, q),
                     self.node.create_subscription(Float64MultiArray, t["arm_command"], self._arm, q)]

    def _status(self, msg: DiagnosticStatus) -> None:
        values = {kv.key: kv.value for kv in msg.values}
        self.heard.status.append((time.monotonic(), values.get("state", ""), values.get("reason", ""),
                                  int(msg.level[0]) if isinstance(msg.level, bytes) else int(msg.level)))

    def _twist(self, msg: Twist) -> None:
        self.heard.twist.append((time.monotonic(), (msg.linear.x, msg.linear.y, msg.angular.z)))

    def _arm(self, msg: Float64MultiArray) -> None:
        self.heard.arm.append((time.monotonic(), tuple(msg.data)))

    def publish_map(self, grid, topic: str = "map", frame: str = "map", width: int | None = None) -> None:
        """Publish the occupancy grid ``grid`` (:class:`wbqp.world.grid.OccupancyGrid`) as nav2's map_server does:
        transient local, reliable, depth 1 (the publisher is kept: readers that join later get it). ``width``
        overrides the message's width (a malformed map)."""
        from wbqp.ros.nodes import LATCHED, _quat_z

        msg = OccupancyGrid()
        msg.header.frame_id = frame
        rows, cols = grid.shape
        msg.info.width, msg.info.height = cols if width is None else width, rows
        msg.info.resolution = float(grid.resolution)
        msg.info.origin.position.x, msg.info.origin.position.y = float(grid.origin[0]), float(grid.origin[1])
        (msg.info.origin.orientation.x, msg.info.origin.orientation.y, msg.info.origin.orientation.z,
         msg.info.origin.orientation.w) = _quat_z(grid.origin[2])
        msg.data = grid.data.reshape(-1).tolist()
        pub = self.node.create_publisher(OccupancyGrid, topic, LATCHED)
        self.map_publishers.append(pub)
        pub.publish(msg)

    def pose_publisher(self, topic: str):
        """The probe's PoseWithCovarianceStamped publisher on ``topic`` (made once; wait for its
        ``get_subscription_count()`` before publishing: a message sent before a reader matches is lost)."""
        pub = self.pose_publishers.get(topic)
        if pub is None:
            pub = self.pose_publishers[topic] = self.node.create_publisher(PoseWithCovarianceStamped, topic,
                                                                           QoSProfile(depth=10))
        return pub

    def publish_pose(self, topic: str, pose, covariance, stamp_ns: int, frame: str = "map") -> None:
        """A geometry_msgs/PoseWithCovarianceStamped (x, y, yaw; a (3, 3) covariance of x, y, yaw)."""
        from wbqp.ros.localisation import covariance36
        from wbqp.ros.nodes import _quat_z, _set_stamp

        pub = self.pose_publisher(topic)
        msg = PoseWithCovarianceStamped()
        msg.header.frame_id = frame
        _set_stamp(msg.header.stamp, stamp_ns)
        p, o = msg.pose.pose.position, msg.pose.pose.orientation
        p.x, p.y = float(pose[0]), float(pose[1])
        o.x, o.y, o.z, o.w = _quat_z(float(pose[2]))
        msg.pose.covariance = covariance36(np.asarray(covariance, dtype=float))
        pub.publish(msg)

    def listen_poses(self, topic: str, odometry: bool = False) -> None:
        """Keep every PoseWithCovarianceStamped (``odometry``: nav_msgs/Odometry) of ``topic`` in
        ``heard.poses[topic]``."""
        from wbqp.ros.inputs import yaw_of
        from wbqp.ros.nodes import stamp_ns

        got = self.heard.poses.setdefault(topic, [])

        def keep(msg) -> None:
            p, o = msg.pose.pose.position, msg.pose.pose.orientation
            got.append((stamp_ns(msg.header.stamp), msg.header.frame_id, (p.x, p.y, yaw_of(o.x, o.y, o.z, o.w)),
                        tuple(msg.pose.covariance)))

        qos = QoSProfile(depth=1000, reliability=ReliabilityPolicy.RELIABLE, durability=DurabilityPolicy.VOLATILE)
        self.subs.append(self.node.create_subscription(Odometry if odometry else PoseWithCovarianceStamped, topic,
                                                       keep, qos))

    def spin_until(self, predicate, timeout: float) -> bool:
        """Spin until ``predicate()`` is true or ``timeout`` [s] passed; returns whether it became true."""
        end = time.monotonic() + timeout
        while time.monotonic() < end:
            if predicate():
                return True
            self.executor.spin_once(timeout_sec=0.05)
        return predicate()

    def wait_for_controller(self, timeout: float) -> bool:
        """Until the controller subscribes to the goal and path topics, its status, twist and arm command writers
        are matched with the probe's readers, and a status has been heard. Discovery matches each topic on its own: a
        status heard says nothing of the command topics, and a command published before they match is lost. (An idle
        lockstep controller publishes only its status, so matched writers, not heard commands, are the condition.)"""
        return self.spin_until(lambda: self.pub_goal.get_subscription_count() > 0
                               and self.pub_path.get_subscription_count() > 0
                               and all(s.get_publisher_count() > 0 for s in self.subs) and bool(self.heard.status),
                               timeout)

    def send_goal(self, position, frame: str = "odom") -> None:
        msg = PoseStamped()
        msg.header.frame_id = frame
        msg.pose.position.x, msg.pose.position.y, msg.pose.position.z = (float(v) for v in position)
        msg.pose.orientation.w = 1.0
        self.pub_goal.publish(msg)

    def send_path(self, points: np.ndarray, times: np.ndarray | None = None, frame: str = "odom") -> None:
        msg = Path()
        msg.header.frame_id = frame
        poses = []
        for i, p in enumerate(points):
            ps = PoseStamped()
            ps.header.frame_id = frame
            if times is not None:
                ps.header.stamp.sec, ps.header.stamp.nanosec = divmod(round(float(times[i]) * 1e9), 1_000_000_000)
            ps.pose.position.x, ps.pose.position.y, ps.pose.position.z = (float(v) for v in p)
            ps.pose.orientation.w = 1.0
            poses.append(ps)
        msg.poses = poses
        self.pub_path.publish(msg)

    def states(self) -> list[str]:
        return [s for _, s, _, _ in self.heard.status]

    def close(self) -> None:
        self.executor.remove_node(self.node)
        self.node.destroy_node()
        rclpy.try_shutdown(context=self.context)
