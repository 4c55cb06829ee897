"""``wbqp ros controller`` and ``wbqp ros sim``: wbqp's controller and simulator as ROS 2 nodes (docs/ros.md).

Imports nothing from ROS: the handlers import :mod:`wbqp.ros.nodes` (rclpy) and say how to install the extra when
it is missing.
"""

from __future__ import annotations

import argparse
from pathlib import Path


def register(subparsers: argparse._SubParsersAction) -> None:
    from wbqp.cli import add_output_arg, quantity_arg, seed_arg

    p = subparsers.add_parser("ros", help="ROS 2 nodes: the controller for a real robot, the simulator",
                              description="wbqp's controller and simulator as ROS 2 nodes (docs/ros.md); needs the "
                                          "extra: pip install 'wbqp[ros]'.")
    sub = p.add_subparsers(dest="ros_command", metavar="NODE")
    c = sub.add_parser("controller", help="the controller node: joint states, odometry, scan, goals in; twist and "
                                          "arm velocities out",
                       description="Run a resolver (the same objects as wbqp run) as a ROS 2 node. Prints a JSON "
                                   "summary line (ticks, latency from joint state in to command out) on exit.")
    c.add_argument("--robot", help="youbot, hsr, tiago or a robot YAML (or --experiment)")
    c.add_argument("--experiment", help="take robot, tool frame, executor, rollout, run section, scene and the "
                                        "primitive (learned from its demo) from this experiment YAML")
    c.add_argument("--primitive", default="1", help="with --experiment: the primitive's name or number from 1 "
                                                    "(default 1, as wbqp run)")
    c.add_argument("--goal", type=int, help="with --experiment: follow this goal (its number from 1, as wbqp run) "
                                            "of the primitive once the inputs "
                                            "arrive (odom = the experiment's world at the start), then exit")
    c.add_argument("--controller", default="qp", help="baseline | qp | a controller YAML (as wbqp run; default qp)")
    c.add_argument("--library", help="primitive library folder or primitive YAML that goal poses are rolled out with")
    c.add_argument("--rate", type=quantity_arg("frequency", min=0.0, strict_min=True), default=100.0, help="control rate [Hz]: watchdog period and the "
                                                            "resolver's dt (default 100)")
    c.add_argument("--params", help="parameter YAML (topics, timeouts, executor, rollout; wbqp.ros.params)")
    add_output_arg(c, "--record", metavar="RUN.npz", help="write each goal's run file here (wbqp play shows it)")
    c.add_argument("--map", metavar="MAP.yaml", help="localise with wbqp's own matcher in this nav2 map_server YAML "
                                                    "(goals then in the map frame; docs/ros.md)")
    c.add_argument("--localise", action="store_true", help="localise with wbqp's own matcher in the map of the "
                                                           "'map' topic (nav_msgs/OccupancyGrid, as map_server)")
    c.add_argument("--pose-topic", metavar="TOPIC", help="take the base pose in the map from this "
                                                         "PoseWithCovarianceStamped topic (nav2 AMCL: amcl_pose) "
                                                         "instead of the own matcher")
    c.add_argument("--ros-args", dest="ros_args", nargs=argparse.REMAINDER, default=[],
                   help="everything after it goes to ROS (remapping -r a:=b, -p name:=value, ...)")
    c.set_defaults(func=_controller)
    s = sub.add_parser("sim", help="the simulator node: commands in; joint states, odometry, scan out",
                       description="The kinematic simulator (lag, pseudo velocity, slip, odometry) and the base "
                                   "scanner as a ROS 2 node. Prints a JSON summary line on exit.")
    s.add_argument("--robot", help="youbot, hsr, tiago or a robot YAML (default: the experiment's)")
    s.add_argument("--scene", help="scene YAML (default: the experiment's, else none)")
    s.add_argument("--experiment", help="take robot, scene, simulation and start from this experiment YAML")
    s.add_argument("--primitive", default="1", help="with --experiment: start at this primitive's start (its name "
                                                    "or number from 1, default 1, as wbqp run)")
    s.add_argument("--seed", type=seed_arg, default=0, help="seed of the slip and scanner noise, as wbqp run")
    s.add_argument("--params", help="parameter YAML (topics, frames, simulation, start; wbqp.ros.params)")
    s.add_argument("--lockstep", action="store_true", help="step once per stamped joint_command (simulated time, "
                                                           "publishes /clock): reproduces wbqp run")
    s.add_argument("--clock", action="store_true", help="stamp with simulated time and publish /clock "
                                                        "(use_sim_time)")
    s.add_argument("--ros-args", dest="ros_args", nargs=argparse.REMAINDER, default=[],
                   help="everything after it goes to ROS")
    s.set_defaults(func=_sim)
    p.set_defaults(func=lambda args: (p.print_help(), 2)[1])


def _nodes():
    try:
        from wbqp.ros import nodes
    except ImportError as exc:
        from wbqp.errors import WbqpError

        raise WbqpError(f"wbqp ros needs ROS 2 (rclpy and its messages): pip install 'wbqp[ros]' ({exc})") from None
    return nodes


def _library(path: str, name: str | None):
    from wbqp.dmp.discrete import DiscreteDMP
    from wbqp.dmp.library import Library, load_primitive
    from wbqp.errors import InputError

    p = Path(path)
    if p.is_dir():
        lib = Library(p)
        names = lib.names()
        if name is None and len(names) != 1:
            raise InputError(f"--library {p}: {len(names)} primitives ({', '.join(names)}); choose one with the "
                             f"parameter 'primitive'")
        dmp = lib.get(name if name is not None else names[0])
    else:
        dmp = load_primitive(p)
        if name is not None and dmp.name != name:
            raise InputError(f"--library {p}: holds primitive '{dmp.name}', parameter 'primitive' is '{name}'")
    if not isinstance(dmp, DiscreteDMP):
        raise InputError(f"--library {p}: the controller rolls out position primitives (kind: discrete); "
                         f"'{dmp.name}' is a pose primitive")
    return dmp


def build_core(args: argparse.Namespace):
    """The controller's robot, resolver, parameters and core from the command line (everything checked before any
    ROS set-up: bad input is a one-line error)."""
    import numpy as np

    from wbqp.config import load_yaml
    from wbqp.control.reference import Plan
    from wbqp.control.registry import controller_path, load_controller
    from wbqp.errors import InputError
    from wbqp.robots import load_robot
    from wbqp.ros.core import ControllerCore
    from wbqp.ros.params import ControllerParams, experiment_defaults

    exp, goal = None, None
    if args.experiment:
        from wbqp.experiment.plan import plan
        from wbqp.experiment.spec import load_experiment

        exp = load_experiment(args.experiment)
        if args.robot and args.robot != exp.robot.name:
            raise InputError(f"--robot {args.robot}: the experiment {args.experiment} is for {exp.robot.name}")
        if args.library:
            raise InputError("--library: the primitive comes from --experiment; give one of them")
        prim = exp.select_primitive(args.primitive)
        pl = plan(exp, prim, exp.select_goal(prim, args.goal) if args.goal is not None else 0)
        goal = pl.goal if args.goal is not None else None
        robot = exp.robot
        cpath = controller_path(args.controller, robot.name, exp.controllers, exp.path.parent)
        data = load_yaml(cpath).data  # its type picks the executor section
        ctype = data.get("type") if isinstance(data, dict) else None
        params = ControllerParams.load(args.params, experiment_defaults(exp, prim, ctype))
    elif args.robot:
        if args.goal is not None:
            raise InputError("--goal: needs --experiment (send goals on the goal topic otherwise)")
        params = ControllerParams.load(args.params)
        robot = load_robot(args.robot)
        cpath = controller_path(args.controller, robot.name)
    else:
        raise InputError("wbqp ros controller: give --robot or --experiment")
    if params.tool_frame is not None:
        if not robot.pin_model.existFrame(params.tool_frame):
            raise InputError(f"{params.file}: key 'tool_frame': a frame of robot {robot.name}, got "
                             f"{params.tool_frame!r}")
        robot.tool_frame = params.tool_frame
    if exp is not None and not params.localisation_given:
        params.localisation = exp.localisation
    localisation = _localisation(args, params, robot, exp)
    resolver, cnode = load_controller(cpath, robot)
    scene = None
    if params.scene is not None:
        from wbqp.world.scene import Scene

        scene = Scene.from_yaml(params.scene)
        # the scene is the robot's map (its 3-D geometry for the arm rows) when the controller localises in it
        in_scene = localisation is not None and localisation.source == "scene" and exp.scene.file == params.scene
        resolver.set_scene(scene, in_scene)
    if exp is not None:
        if pl.dmp is None:
            raise InputError(f"--experiment {args.experiment}: primitive {args.primitive} is not learned "
                             "(learn: false); send its path on the path topic")
        if exp.primitive(prim).then is not None:
            raise InputError(f"--experiment {args.experiment}: primitive {args.primitive} is a sequence of two "
                             "primitives; send its planned path on the path topic")
        library = pl.dmp
    else:
        library = _library(args.library, params.primitive) if args.library else None
    # the executor section is checked now, on a two-point path, not at the first goal
    dummy = np.zeros((2, 3))
    params.executor.build(Plan(dummy, np.array([0.0, 1.0]), dummy, dummy, dummy[1], library, {"tau": params.tau}),
                          robot, np.zeros(3))
    if args.record:
        Path(args.record).parent.mkdir(parents=True, exist_ok=True)
    core = ControllerCore(robot, resolver, params, args.rate, library=library, scene=scene, record=args.record,
                          controller_file=str(cpath), config=cnode.data, localisation=localisation)
    if goal is not None:
        core.on_goal(core.ref_frame, goal, 0.0)
    return core, params


def _localisation(args: argparse.Namespace, params, robot, exp):
    """The controller's :class:`~wbqp.ros.localisation.NodeLocalisation` from ``--map``, ``--localise``,
    ``--pose-topic`` and the parameters ``localisation`` / ``external_pose`` (with ``--experiment``: the
    experiment's section, its map included), or None (odometry)."""
    import dataclasses

    from wbqp.errors import InputError
    from wbqp.ros.localisation import NodeLocalisation

    if args.map and args.localise:
        raise InputError("--map and --localise: the map comes from the file or from the map topic; give one")
    pose_topic = args.pose_topic if args.pose_topic is not None else params.pose_topic
    if args.pose_topic is not None and not args.pose_topic:
        raise InputError("--pose-topic: expected a topic name, got ''")
    spec = params.localisation
    own = bool(args.map or args.localise or (spec.enabled and args.pose_topic is None))
    if own and pose_topic:
        flags = [f for f, on in (("--map", args.map), ("--localise", args.localise),
                                 ("localisation.enabled", spec.enabled)) if on]
        raise InputError(f"{flags[0]} and an external pose ({'--pose-topic' if args.pose_topic else 'external_pose.topic'} "
                         f"{pose_topic}): the pose comes from one of them")
    frame = params.frames["map"]
    if pose_topic:
        return NodeLocalisation("external", spec, map_frame=frame, pose_topic=pose_topic,
                                max_age=params.max_pose_age, source="external")
    if not own:
        return None
    if args.map:
        spec = dataclasses.replace(spec, map_file=Path(args.map))
    what = "--map" if args.map else "--localise" if args.localise else "localisation.enabled"
    if robot.scanner is None:
        raise InputError(f"{what}: robot {robot.name} has no base laser to localise with")
    if not params.topics["scan"]:
        raise InputError(f"{what}: the own localiser needs the scan (the parameter topics.scan is '')")
    from wbqp.robots.scanner import scanner_mount
    from wbqp.scan.beams import own_intervals

    mount = scanner_mount(robot)  # the scanner's offset and height in base_link
    grid, source = None, "topic"
    if args.localise:
        pass  # the map topic
    elif spec.map_file is not None:
        grid, source = spec.grid(None, mount.z), "file"
    elif exp is not None and not params.localisation_given:  # the experiment's map: its scene at the laser's height
        grid, source = spec.grid(exp.scene, mount.z), "scene"
    return NodeLocalisation("matcher", spec, map_frame=frame, offset=mount.offset, range_min=robot.scanner.range_min,
                            range_max=robot.scanner.range_max, grid=grid, map_topic=params.topics["map"],
                            source=source, inside=own_intervals(robot))


def _controller(args: argparse.Namespace) -> int:
    core, params = build_core(args)
    nodes = _nodes()
    summary = nodes.run_controller(core, params, args.ros_args, once=args.goal is not None)
    print(nodes.summary_line(summary), flush=True)
    return 0


def build_sim(args: argparse.Namespace):
    """The simulator's robot, simulator, scanner and parameters from the command line."""
    import numpy as np

    from wbqp.errors import InputError
    from wbqp.experiment.spec import load_experiment
    from wbqp.robots import load_robot
    from wbqp.ros.params import SimParams
    from wbqp.sim.setup import seeded_simulation
    from wbqp.world.scene import Scene

    params = SimParams.load(args.params)
    if args.experiment:
        exp = load_experiment(args.experiment)
        if args.robot and args.robot != exp.robot.name:
            raise InputError(f"--robot {args.robot}: the experiment {args.experiment} is for {exp.robot.name}")
        prim = exp.select_primitive(args.primitive)
        if params.simulation_given or params.start.data:
            raise InputError(f"{args.params}: 'simulation' and 'start' come from --experiment {args.experiment}; "
                             "give them in one place")
        robot, scene, sim_cfg, q0 = exp.robot, exp.scene, exp.simulation, exp.start_of(prim)
    else:
        if not args.robot:
            raise InputError("wbqp ros sim: give --robot or --experiment")
        robot, scene, sim_cfg = load_robot(args.robot), None, params.simulation
        st = params.start
        base = st.vector("base", 3, [0.0, 0.0, 0.0], quantity=("position", "position", "angle"))
        arm_raw = st.raw("arm", "home")
        q0 = (robot.named_configuration(arm_raw, tuple(base)) if isinstance(arm_raw, str)
              else robot.check_q(np.concatenate([base, st.vector("arm", robot.n_arm, quantity="joint_position")]),
                                 f"{st.file}: start.arm"))
    if args.scene:
        scene = Scene.from_yaml(args.scene)
    sim, scanner = seeded_simulation(robot, sim_cfg, q0, scene, args.seed)
    return robot, sim, scanner, params


def _sim(args: argparse.Namespace) -> int:
    robot, sim, scanner, params = build_sim(args)
    nodes = _nodes()
    summary = nodes.run_sim(robot, sim, scanner, params, args.ros_args, lockstep=args.lockstep, clock=args.clock)
    print(nodes.summary_line(summary), flush=True)
    return 0

