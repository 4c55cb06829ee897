"""Parameters of the two nodes (``--params FILE``, a wbqp YAML; every key optional, defaults below).

Controller (``wbqp ros controller``)::

    topics:                            # relative names: a node namespace and ROS remapping (-r from:=to) apply
      joint_states: joint_states       # in  sensor_msgs/JointState (arm joints by name, any order, extras ignored)
      odom: odom                       # in  nav_msgs/Odometry (base pose in the odom frame)
      scan: scan                       # in  sensor_msgs/LaserScan (the base laser); "" = do not use a scan
      goal: goal_pose                  # in  geometry_msgs/PoseStamped (RViz's "2D Goal Pose" topic)
      path: reference_path             # in  nav_msgs/Path (a tool path to follow)
      ground_truth: ground_truth       # in  nav_msgs/Odometry (true base pose; only recorded, never used to control)
      cmd_vel: cmd_vel                 # out geometry_msgs/Twist (base_link axes)
      arm_command: arm_controller/commands   # out std_msgs/Float64MultiArray (JointGroupVelocityController)
      joint_command: joint_command     # out sensor_msgs/JointState: the same command, stamped (docs/ros.md)
      planned_path: planned_path       # out nav_msgs/Path (RViz)
      executed_path: executed_path     # out nav_msgs/Path (RViz)
      status: status                   # out diagnostic_msgs/DiagnosticStatus
      map: map                         # in  nav_msgs/OccupancyGrid (transient local, as map_server): localisation
      initial_pose: initialpose        # in  geometry_msgs/PoseWithCovarianceStamped: restart the matcher there
      localised_pose: localised_pose   # out geometry_msgs/PoseWithCovarianceStamped: the believed base pose in map
    frames: {odom: odom, base: base_link, map: map}
    input_timeout: null                # [s] an input older than this stops the robot; null = 3 control periods
    check_stamps: true                 # an input's age counts from its header stamp on the node's clock (run
                                       # with use_sim_time:=true on a simulated clock); false: from its arrival
    sync: latest                       # latest: tick on each joint state with the latest odometry and scan;
                                       # stamp: tick when joint state, odometry and scan carry the same stamp
    primitive: null                    # library primitive for goals (null: the library's only one)
    rollout: {tau: 1.0, duration: 1.0} # DMP rollout of a goal (as an experiment's dmp tau and duration)
    executor: {type: path_progress}    # an experiment's executor section (wbqp.control.executors.ExecutorSpec; the
                                       # default without a type, as in an experiment)
    run: {max_time: 60.0, goal_tolerance: 0.005, safety_distance: 0.05, end_on_stop: true}
    scene: null                        # the map (scene YAML) for resolvers that use one (the QP's arm rows)
    tool_frame: null                   # the controlled frame (default: the robot's tool frame)
    localisation: {enabled: false, ...}  # wbqp's own localiser (wbqp.scan.localisation, every key of an experiment's
                                       # section); map: a nav2 map YAML, null = the map topic
    external_pose: {topic: "", max_age: 1.0}   # instead of the own localiser: the estimates of this topic (nav2
                                       # AMCL's amcl_pose), carried on odometry; older than max_age [s]: degraded

Simulator (``wbqp ros sim``)::

    topics: {joint_states: ..., odom: ..., scan: ..., ground_truth: ..., cmd_vel: ..., arm_command: ...,
             joint_command: ...}       # the controller's defaults
    frames: {odom: odom, base: base_link, world: world}
    simulation: {dt: 0.01, ...}        # wbqp.sim.simulator.SimConfig (an experiment's simulation section)
    start: {base: [0, 0, 0], arm: [...]}   # or arm: home (a configuration name); default the robot's home
    command_timeout: 0.1               # [s] real-time mode: a command older than this is replaced by zero
"""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING

from wbqp.config import Node, load_yaml
from wbqp.scan.localisation import LocalisationSpec

if TYPE_CHECKING:
    from wbqp.control.executors import ExecutorSpec
    from wbqp.sim.simulator import SimConfig

CONTROLLER_TOPICS = {"joint_states": "joint_states", "odom": "odom", "scan": "scan", "goal": "goal_pose",
                     "path": "reference_path", "ground_truth": "ground_truth", "cmd_vel": "cmd_vel",
                     "arm_command": "arm_controller/commands", "joint_command": "joint_command",
                     "planned_path": "planned_path", "executed_path": "executed_path", "status": "status",
                     "map": "map", "initial_pose": "initialpose", "localised_pose": "localised_pose"}
SIM_TOPICS = {k: CONTROLLER_TOPICS[k] for k in ("joint_states", "odom", "scan", "ground_truth", "cmd_vel",
                                                "arm_command", "joint_command")}
CONTROLLER_FRAMES = {"odom": "odom", "base": "base_link", "map": "map"}
SYNC_MODES = ("latest", "stamp")


def _executor(node: Node) -> ExecutorSpec:
    from wbqp.control.executors import ExecutorSpec

    return ExecutorSpec.from_node(node)


def _simulation(node: Node) -> SimConfig:
    from wbqp.sim.simulator import SimConfig

    return SimConfig.from_node(node)


def _topics(node: Node, defaults: dict[str, str]) -> dict[str, str]:
    tn = node.child("topics", {})
    tn.check_keys(list(defaults))
    return {k: tn.string(k, v) for k, v in defaults.items()}


def _frames(node: Node, defaults: dict[str, str]) -> dict[str, str]:
    fn = node.child("frames", {})
    fn.check_keys(list(defaults))
    return {k: fn.string(k, v) for k, v in defaults.items()}


@dataclass
class ControllerParams:
    """The controller node's parameters (module doc); ``input_timeout`` None = 3 control periods."""

    topics: dict[str, str] = field(default_factory=lambda: dict(CONTROLLER_TOPICS))
    frames: dict[str, str] = field(default_factory=lambda: dict(CONTROLLER_FRAMES))
    input_timeout: float | None = None
    check_stamps: bool = True
    sync: str = "latest"
    primitive: str | None = None
    tau: float = 1.0
    duration: float = 1.0
    executor: ExecutorSpec = field(default_factory=lambda: _executor(Node({}, None, "executor")))
    max_time: float = 60.0
    goal_tolerance: float = 0.005
    safety_distance: float = 0.05
    end_on_stop: bool = True
    scene: Path | None = None
    tool_frame: str | None = None
    localisation: LocalisationSpec = field(default_factory=LocalisationSpec)
    pose_topic: str = ""
    max_pose_age: float = 1.0
    localisation_given: bool = False
    file: Path | None = None

    @classmethod
    def from_node(cls, node: Node) -> ControllerParams:
        node.check_keys(["topics", "frames", "input_timeout", "check_stamps", "sync", "primitive", "rollout", "executor", "run",
                         "scene", "tool_frame", "localisation", "external_pose"])
        timeout = None
        if node.raw("input_timeout", None) is not None:
            timeout = node.number("input_timeout", min=0.0, strict_min=True, quantity="duration")
        ro = node.child("rollout", {})
        ro.check_keys(["tau", "duration"])
        rn = node.child("run", {})
        rn.check_keys(["max_time", "goal_tolerance", "safety_distance", "end_on_stop"])
        ep = node.child("external_pose", {})
        ep.check_keys(["topic", "max_age"])
        return cls(topics=_topics(node, CONTROLLER_TOPICS),
                   frames=_frames(node, CONTROLLER_FRAMES), input_timeout=timeout,
                   check_stamps=node.boolean("check_stamps", True),
                   sync=node.string("sync", "latest", choices=SYNC_MODES),
                   primitive=node.string("primitive") if node.raw("primitive", None) is not None else None,
                   tau=ro.number("tau", 1.0, min=0.0, strict_min=True, quantity="time_scale"),
                   duration=ro.number("duration", 1.0, min=0.0, strict_min=True, quantity="time_scale"),
                   executor=_executor(node.child("executor", {})),
                   max_time=rn.number("max_time", 60.0, min=0.0, strict_min=True, quantity="duration"),
                   goal_tolerance=rn.number("goal_tolerance", 0.005, quantity="length"),
                   safety_distance=rn.number("safety_distance", 0.05, quantity="length"),
                   end_on_stop=rn.boolean("end_on_stop", True),
                   scene=node.path_value("scene") if node.raw("scene", None) is not None else None,
                   tool_frame=node.string("tool_frame") if node.raw("tool_frame", None) is not None else None,
                   localisation=LocalisationSpec.from_node(node.child("localisation", {})),
                   pose_topic=ep.string("topic", ""),
                   max_pose_age=ep.number("max_age", 1.0, min=0.0, strict_min=True, quantity="duration"),
                   localisation_given="localisation" in node.data or "external_pose" in node.data,
                   file=node.file)

    @classmethod
    def load(cls, path: str | Path | None, defaults: dict | None = None) -> ControllerParams:
        """The parameters of ``path`` (None: every default) over ``defaults`` (top-level keys of ``path`` win)."""
        node = load_yaml(path) if path is not None else Node({}, None, "")
        if defaults:
            node = Node({**defaults, **node.data}, node.file, "")
        return cls.from_node(node)


def experiment_defaults(exp, primitive: int = 0, controller_type: str | None = None) -> dict:
    """The controller parameters that make a goal of experiment ``exp`` (a loaded
    :class:`~wbqp.experiment.spec.Experiment`) the run of ``wbqp run``: its tool frame, the executor of a
    controller of type ``controller_type`` (its ``by_controller`` entry, else the experiment's own section), the
    primitive's rollout, the run section and its scene file."""
    prim = exp.primitive(primitive)
    executor = {k: v for k, v in exp.executor_for(controller_type).data.items() if k != "by_controller"}
    data = {"tool_frame": exp.robot.tool_frame, "executor": executor,
            "rollout": {"tau": prim.dmp.tau, "duration": prim.dmp.duration},
            "run": {"max_time": exp.run.max_time, "goal_tolerance": exp.run.goal_tolerance,
                    "safety_distance": exp.run.safety_distance, "end_on_stop": exp.run.end_on_stop}}
    if exp.scene is not None and exp.scene.file is not None:
        data["scene"] = str(exp.scene.file)
    return data


@dataclass
class SimParams:
    """The simulator node's parameters (module doc). ``simulation`` is the SimConfig of
    :func:`wbqp.sim.setup.seeded_simulation` (``simulation_given``: the file has the section), ``start`` the
    start section (``base``, ``arm``)."""

    topics: dict[str, str] = field(default_factory=lambda: dict(SIM_TOPICS))
    frames: dict[str, str] = field(default_factory=lambda: {"odom": "odom", "base": "base_link", "world": "world"})
    simulation: SimConfig = field(default_factory=lambda: _simulation(Node({}, None, "simulation")))
    start: Node = field(default_factory=lambda: Node({}, None, "start"))
    command_timeout: float = 0.1
    simulation_given: bool = False

    @classmethod
    def load(cls, path: str | Path | None) -> SimParams:
        node = load_yaml(path) if path is not None else Node({}, None, "")
        node.check_keys(["topics", "frames", "simulation", "start", "command_timeout"])
        start = node.child("start", {})
        start.check_keys(["base", "arm"])
        return cls(_topics(node, SIM_TOPICS), _frames(node, {"odom": "odom", "base": "base_link", "world": "world"}),
                   _simulation(node.child("simulation", {})), start,
                   node.number("command_timeout", 0.1, min=0.0, strict_min=True, quantity="duration"),
                   bool(node.raw("simulation", {})))
