"""Experiments: one YAML names the robot, the scene, the simulation, the primitive(s) with their synthesised
demonstration, the start, the goals, the executor and the controllers; :func:`run_experiment` runs one of them.

Format (docs/control.md has a full example; positions of ``start``/``demo``/``goals`` are in ``base_link`` of the
robot at its start pose, as in the thesis, and converted to world with the start base pose and ``base_height``)::

    name: youbot_arm_only
    robot: youbot                      # built-in name or robot YAML path
    tool_frame: gripper_tcp            # optional: the controlled frame (default: the robot's tool frame)
    scene: null                        # scene YAML path or an inline {obstacles: [...]} mapping (wbqp.sim.scene)
    simulation: {dt: 0.01, slip: {...}}   # wbqp.sim.simulator.SimConfig; the run seed replaces slip.seed
    start:
      base: [0, 0, 0]                  # x, y, yaw in world
      base_fixed: true                 # lock the base (arm-only experiments)
      tool_position: [0.522, -0.058, 0.042]   # IK (wbqp.control.ik) from arm_seed puts the tool there
      arm_seed: [2.95, 2.2, -1.5, 2.2, 2.923] # or a configuration name ("candle"); or give `arm:` to skip the IK
    primitives:
      - name: parabola1
        demo: {shape: parabola, end: [0.537, 0.161, 0.044], bulge: [0.04, 0, 0], duration: 4.0, dt: 0.01}
        dmp: {n_bfs: 50, tau: 1.0, dt: 0.01, formulation: classic}   # or `learn: false`: the shape itself
        goals: [[0.537, 0.161, 0.044], ...]
    executor: {type: path_follower, k_ff: 60, k_fb: 10, speed_cap: 0.05, waypoint_tolerance: 0.005,
               goal_tolerance: 0.001}      # or path_progress {k_fb, speed_cap, lookahead, window},
                                           # time_tracker {K, speed_cap} or online_dmp {K, error_gain}
               # optional by_controller: {qp: {type: path_progress, ...}}: another executor section for the
               # controllers of that type (baseline | qp), e.g. the thesis follower for the baseline only
    run: {max_time: 60, goal_tolerance: 0.005, safety_distance: 0.05, scan_every: 10, end_on_stop: true,
          stall_time: 0}                 # stall_time > 0 [s]: end a run whose tool stopped moving (wbqp.control.loop)
    controllers: [baseline, qp]        # names or controller YAML paths (the comparison's list)

Per primitive (added for the comparisons, docs/experiment.md): ``start: [x, y, z]`` gives the primitive its own start
tool position (IK from ``start.arm_seed``); ``via: [x, y, z]`` with ``then: {demo: {...}, dmp: {...}}`` makes it a
sequence of two learned parts (part 1 from the start to ``via``, part 2 from there to each goal, with continuous
position and velocity; ``then.dmp`` defaults to the primitive's ``dmp``, ``then.demo.start`` to ``via``).

``demo.recorded: true`` renders the synthesised demo as a synthetic ArUco video and records it back with
wbqp.record (:func:`recorded_demo`), so the primitive learns from what the recorder measured.

The demo starts at ``start.tool_position`` unless ``demo.start`` is given; its other keys are those of
``wbqp.experiment.shapes.ShapeSpec``. Unknown top-level sections are left to their readers (the comparison adds its
own); unknown keys inside the sections above are errors.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from wbqp import __version__
from wbqp.config import Node, load_yaml
from wbqp.control.executor import OnlineDMP, PathFollower, PathProgress, TimeTracker
from wbqp.control.ik import base_to_world, tool_position_ik
from wbqp.control.loop import run_loop
from wbqp.control.registry import RESOLVER_TYPES, controller_path, load_controller
from wbqp.errors import InputError

EXECUTORS = ("path_follower", "path_progress", "time_tracker", "online_dmp")
SHAPE_KEYS = ("shape", "start", "end", "bulge", "axis", "step_width", "amplitude", "periods", "normal", "sharpness",
              "duration", "dt", "shake", "shake_hz", "seed")


@dataclass
class Primitive:
    """One primitive: its demonstration (``base_link`` at start), how it is learned, its goals (``base_link``)."""

    name: str
    demo: dict[str, Any]
    learn: bool
    dmp: dict[str, Any]
    goals: np.ndarray
    node: Node
    #: start configuration of this primitive (its ``start:`` tool position, by IK); None = the experiment's start
    q_start: np.ndarray | None = None
    #: sequencing (``via:`` + ``then:``): the first part's goal (``base_link``) and the second part's demo and DMP
    via: np.ndarray | None = None
    then: dict[str, Any] | None = None


@dataclass
class Experiment:
    """A loaded experiment (module doc). ``node`` is the whole YAML for the sections other readers add."""

    name: str
    path: Path
    robot: Any
    scene: Any
    sim_node: Node
    base: np.ndarray
    base_fixed: bool
    q_start: np.ndarray
    primitives: list[Primitive]
    executor: Node
    run: dict[str, Any]
    controllers: list[str]
    node: Node = field(repr=False)

    def primitive(self, index: int) -> Primitive:
        if not 0 <= index < len(self.primitives):
            raise InputError(f"{self.path}: primitive {index} does not exist (0..{len(self.primitives) - 1})")
        return self.primitives[index]

    def start_of(self, index: int) -> np.ndarray:
        """Start configuration of primitive ``index``: its own ``start:`` if it has one, else the experiment's."""
        q = self.primitive(index).q_start
        return q if q is not None else self.q_start


@dataclass
class Plan:
    """The reference of one (primitive, goal), world frame: demo (K, 3), planned path (P, 3) with times and
    velocities, the goal (3,), and the fitted DMP (None with ``learn: false``)."""

    demo: np.ndarray
    t: np.ndarray
    path: np.ndarray
    velocity: np.ndarray
    goal: np.ndarray
    dmp: Any
    dmp_params: dict[str, Any]


def lock_base(robot) -> None:
    """Lock the base of ``robot``: zero base velocity limits (every resolver and the simulator respect them)."""
    robot.base_locked = True
    robot.v_max[:3] = 0.0


def load_experiment(path: str | Path) -> Experiment:
    """Read an experiment YAML (module doc) and build the robot, the scene and the start configuration."""
    from wbqp.robots import load_robot
    from wbqp.sim.scene import Scene

    node = load_yaml(path)
    robot_name = node.string("robot")
    robot = load_robot(str(node.path_value("robot")) if robot_name.endswith((".yaml", ".yml")) else robot_name)
    if "tool_frame" in node:
        tool = node.string("tool_frame")
        if not robot.pin_model.existFrame(tool):
            raise node.error("tool_frame", f"a frame of robot {robot.name}, got {tool!r}")
        robot.tool_frame = tool
    scene = None
    if node.raw("scene", None) is not None:
        raw = node.raw("scene")
        scene = Scene.from_yaml(node.path_value("scene")) if isinstance(raw, str) else Scene.from_node(node.child("scene"))
    start = node.child("start")
    start.check_keys(["base", "base_fixed", "tool_position", "arm_seed", "arm"])
    base = start.vector("base", 3, [0.0, 0.0, 0.0])
    base_fixed = start.boolean("base_fixed", False)
    if base_fixed:
        lock_base(robot)
    q_start = _start_configuration(robot, start, base)
    prims = [_primitive(p, i) for i, p in enumerate(node.children("primitives"))]
    if not prims:
        raise node.error("primitives", "at least one primitive")
    for prim in prims:
        if "start" in prim.node:
            prim.q_start = _primitive_start(robot, start, base, prim.node)
    ex = node.child("executor", {})
    ex.string("type", "path_follower", choices=EXECUTORS)
    if "by_controller" in ex:
        by = ex.child("by_controller")
        by.check_keys(list(RESOLVER_TYPES))
        for kind in by:
            by.child(kind).string("type", "path_follower", choices=EXECUTORS)
    rn = node.child("run", {})
    rn.check_keys(["max_time", "goal_tolerance", "safety_distance", "scan_every", "end_on_stop", "stall_time"])
    run = {"max_time": rn.number("max_time", 60.0, min=0.0, strict_min=True),
           "goal_tolerance": rn.number("goal_tolerance", 0.005, min=0.0),
           "safety_distance": rn.number("safety_distance", 0.05, min=0.0),
           "scan_every": rn.integer("scan_every", 10, min=1), "end_on_stop": rn.boolean("end_on_stop", True),
           "stall_time": rn.number("stall_time", 0.0, min=0.0)}
    return Experiment(node.string("name", Path(path).stem), Path(path), robot, scene, node.child("simulation", {}),
                      base, base_fixed, q_start, prims, ex, run, node.strings("controllers", ["baseline"]), node)


def _start_configuration(robot, start: Node, base: np.ndarray) -> np.ndarray:
    if "arm" in start:
        q = np.concatenate([base, start.vector("arm", robot.n_arm)])
        return robot.check_q(q, f"{start.file}: start.arm")
    seed_raw = start.raw("arm_seed", "home")
    seed = (robot.named_configuration(seed_raw, tuple(base)) if isinstance(seed_raw, str)
            else np.concatenate([base, start.vector("arm_seed", robot.n_arm)]))
    if "tool_position" not in start:
        return seed
    target = base_to_world(robot, base, start.vector("tool_position", 3))
    try:
        return tool_position_ik(robot, target, seed).q
    except InputError as exc:
        raise start.error("tool_position", f"a position the arm reaches from arm_seed ({exc})") from None


def _primitive_start(robot, start: Node, base: np.ndarray, prim: Node) -> np.ndarray:
    """IK start of a primitive with its own ``start: [x, y, z]`` (tool position, ``base_link``), from the
    experiment's ``start.arm_seed``."""
    seed_raw = start.raw("arm_seed", "home")
    seed = (robot.named_configuration(seed_raw, tuple(base)) if isinstance(seed_raw, str)
            else np.concatenate([base, start.vector("arm_seed", robot.n_arm)]))
    try:
        return tool_position_ik(robot, base_to_world(robot, base, prim.vector("start", 3)), seed).q
    except InputError as exc:
        raise prim.error("start", f"a tool position the arm reaches from start.arm_seed ({exc})") from None


def _dmp_params(dmp: Node, defaults: dict[str, Any] | None = None) -> dict[str, Any]:
    d = defaults or {"n_bfs": 50, "tau": 1.0, "dt": 0.01, "formulation": "classic", "integrator": "euler",
                     "alpha_y": 25.0, "duration": 1.0}
    dmp.check_keys(["n_bfs", "tau", "dt", "formulation", "integrator", "alpha_y", "duration"])
    return {"n_bfs": dmp.integer("n_bfs", d["n_bfs"], min=1),
            "tau": dmp.number("tau", d["tau"], min=0.0, strict_min=True),
            "dt": dmp.number("dt", d["dt"], min=0.0, strict_min=True),
            "formulation": dmp.string("formulation", d["formulation"], choices=("classic", "robust")),
            "integrator": dmp.string("integrator", d["integrator"], choices=("euler", "exact")),
            "alpha_y": dmp.number("alpha_y", d["alpha_y"], min=0.0, strict_min=True),
            # rollout length in the DMP's time (pydmps's run_time: 1 = the phase decays to x = exp(-alpha_x))
            "duration": dmp.number("duration", d["duration"], min=0.0, strict_min=True)}


def _primitive(node: Node, index: int) -> Primitive:
    node.check_keys(["name", "demo", "dmp", "learn", "goals", "description", "start", "via", "then"])
    demo = node.child("demo")
    demo.check_keys([*SHAPE_KEYS, "recorded"])
    demo_spec = {k: demo.raw(k) for k in demo}
    learn = node.boolean("learn", True)
    dmp_params = _dmp_params(node.child("dmp", {}))
    goals = node.matrix("goals", (None, 3))
    if goals.shape[0] == 0:
        raise node.error("goals", "at least one goal [x, y, z]")
    via, then = None, None
    if ("via" in node) != ("then" in node):
        raise node.error("then" if "via" in node else "via", "'via' and 'then' together (a sequence of two parts)")
    if "then" in node:
        if not learn:
            raise node.error("learn", "true for a sequence (via/then): the parts are learned DMPs")
        via = node.vector("via", 3)
        tn = node.child("then")
        tn.check_keys(["demo", "dmp"])
        tdemo = tn.child("demo")
        tdemo.check_keys(list(SHAPE_KEYS))
        then = {"demo": {k: tdemo.raw(k) for k in tdemo}, "dmp": _dmp_params(tn.child("dmp", {}), dmp_params)}
    return Primitive(node.string("name", f"primitive{index}"), demo_spec, learn, dmp_params, goals, node,
                     via=via, then=then)


def plan(exp: Experiment, primitive: int = 0, goal: int = 0) -> Plan:
    """Synthesise the demo, learn it (or not) and roll it out to goal ``goal``; everything mapped to world."""
    from wbqp.dmp import DiscreteDMP, rollout_sequence
    from wbqp.experiment.shapes import ShapeSpec, min_jerk_progress, shape_path, synthesize

    prim = exp.primitive(primitive)
    if not 0 <= goal < prim.goals.shape[0]:
        raise InputError(f"{exp.path}: primitive {prim.name} has goals 0..{prim.goals.shape[0] - 1}, got {goal}")
    q0 = exp.start_of(primitive)
    p0_base, _ = exp.robot.frame_pose_in_base(q0)
    spec = dict(prim.demo)
    spec.setdefault("start", p0_base.tolist())
    recorded = bool(spec.pop("recorded", False))
    try:
        demo_t, demo = synthesize(ShapeSpec(**{k: tuple(v) if isinstance(v, list) else v for k, v in spec.items()}))
    except (TypeError, ValueError) as exc:
        raise prim.node.error("demo", f"a valid shape description ({exc})") from None
    if recorded:
        demo_t, demo = recorded_demo(demo_t, demo, int(spec.get("seed", 0)))
    g_base = prim.goals[goal]
    dmp = None
    if prim.learn:
        pr = prim.dmp
        dmp = DiscreteDMP(n_bfs=pr["n_bfs"], dt=pr["dt"], formulation=pr["formulation"],
                          integrator=pr["integrator"], alpha_y=pr["alpha_y"]).fit(demo, timestamps=demo_t)
        if prim.then is None:
            roll = dmp.rollout(y0=p0_base, goal=g_base, tau=pr["tau"], duration=pr["duration"])
        else:  # sequence: part 2 starts at the end position and velocity of part 1 (SPEC 2.2 sequencing)
            spec2 = dict(prim.then["demo"])
            spec2.setdefault("start", prim.via.tolist())
            try:
                t2, demo2 = synthesize(ShapeSpec(**{k: tuple(v) if isinstance(v, list) else v
                                                    for k, v in spec2.items()}))
            except (TypeError, ValueError) as exc:
                raise prim.node.error("then.demo", f"a valid shape description ({exc})") from None
            p2 = prim.then["dmp"]
            dmp2 = DiscreteDMP(n_bfs=p2["n_bfs"], dt=p2["dt"], formulation=p2["formulation"],
                               integrator=p2["integrator"], alpha_y=p2["alpha_y"]).fit(demo2, timestamps=t2)
            roll = rollout_sequence([dmp, dmp2], [prim.via, g_base], tau=pr["tau"], y0=p0_base,
                                    duration=pr["duration"])
            demo = np.vstack([demo, demo2])
        t, path, vel = np.concatenate([[0.0], roll.t]), np.vstack([p0_base, roll.y]), np.vstack([np.zeros(3), roll.yd])
    else:
        spec_goal = ShapeSpec(**{**{k: tuple(v) if isinstance(v, list) else v for k, v in spec.items()},
                                 "start": tuple(p0_base), "end": tuple(g_base), "shake": 0.0})
        path = shape_path(spec_goal, min_jerk_progress(demo_t.shape[0]))
        t = demo_t
        vel = np.gradient(path, t, axis=0)
    R = _yaw_matrix(exp.base[2])
    return Plan(base_to_world(exp.robot, exp.base, demo), t, base_to_world(exp.robot, exp.base, path), vel @ R.T,
                base_to_world(exp.robot, exp.base, g_base), dmp, dict(prim.dmp))


#: recorded demonstrations of this process, by (seed, samples): recording takes seconds, every run reuses it
_RECORDED: dict[tuple[int, bytes], tuple[np.ndarray, np.ndarray]] = {}


def recorded_demo(t: np.ndarray, positions: np.ndarray, seed: int) -> tuple[np.ndarray, np.ndarray]:
    """``demo: {recorded: true}``: the synthesised path (``base_link``) rendered as a synthetic ArUco video and
    recorded back (wbqp.record.synthetic_demonstration: render -> detect -> PnP -> filter), so the demonstration
    carries the recorder's real errors. Deterministic for a seed; cached per process. Returns (timestamps, n x 3)."""
    import tempfile

    from wbqp.record import synthetic_demonstration

    key = (seed, np.ascontiguousarray(positions).tobytes() + np.ascontiguousarray(t).tobytes())
    if key not in _RECORDED:
        with tempfile.TemporaryDirectory(prefix="wbqp_demo_") as tmp:
            made = synthetic_demonstration(t, positions, tmp, seed=seed)
        _RECORDED[key] = (np.asarray(made.demo.timestamps, float), np.asarray(made.demo.positions, float)[:, :3])
    return _RECORDED[key]


def _yaw_matrix(yaw: float) -> np.ndarray:
    c, s = np.cos(yaw), np.sin(yaw)
    return np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])


def executor_section(exp: Experiment, controller_type: str | None = None) -> Node:
    """The ``executor:`` section that applies to a controller of type ``controller_type`` (``baseline``, ``qp``):
    its ``by_controller`` entry if there is one, else the section itself."""
    ex = exp.executor
    if controller_type is not None and "by_controller" in ex and controller_type in ex.child("by_controller"):
        return ex.child("by_controller").child(controller_type)
    return ex


def build_executor(exp: Experiment, pl: Plan, controller_type: str | None = None):
    """The executor the experiment's ``executor:`` section describes for ``controller_type``
    (:func:`executor_section`), over the plan ``pl``."""
    ex = executor_section(exp, controller_type)
    kind = ex.string("type", "path_follower", choices=EXECUTORS)
    common = {"goal_tolerance": ex.number("goal_tolerance", 0.001, min=0.0),
              "k_rot": ex.number("k_rot", 1.0, min=0.0)}
    extra = ["by_controller"] if ex is exp.executor else []
    if kind == "path_follower":
        ex.check_keys(["type", "k_ff", "k_fb", "speed_cap", "waypoint_tolerance", "goal_tolerance", "k_rot", *extra])
        return PathFollower(pl.path, ex.number("k_ff", 60.0, min=0.0), ex.number("k_fb", 10.0, min=0.0),
                            ex.number("speed_cap", 0.05, min=0.0), ex.number("waypoint_tolerance", 0.005, min=0.0),
                            **common)
    if kind == "path_progress":
        ex.check_keys(["type", "k_fb", "speed_cap", "lookahead", "window", "goal_tolerance", "k_rot", *extra])
        return PathProgress(pl.path, ex.number("k_fb", 10.0, min=0.0), ex.number("speed_cap", 0.05, min=0.0),
                            ex.number("lookahead", 0.01, min=0.0, strict_min=True),
                            ex.number("window", 0.1, min=0.0, strict_min=True), **common)
    if kind == "time_tracker":
        ex.check_keys(["type", "K", "speed_cap", "goal_tolerance", "k_rot", *extra])
        return TimeTracker(pl.t, pl.path, pl.velocity, ex.number("K", 10.0, min=0.0),
                           ex.number("speed_cap", 0.0, min=0.0), **common)
    ex.check_keys(["type", "K", "error_gain", "speed_cap", "goal_tolerance", "k_rot", *extra])
    if pl.dmp is None:
        raise ex.error("type", "online_dmp needs a learned primitive (learn: true)")
    return OnlineDMP(_WorldDMP(pl.dmp, exp), pl.path[0], pl.goal, pl.dmp_params["tau"], 1.0,
                     ex.number("K", 10.0, min=0.0), ex.number("error_gain", 1.0, min=0.0),
                     ex.number("speed_cap", 0.0, min=0.0), **common)


class _WorldDMP:
    """A base_link DMP stepped in world coordinates (the rigid start-base transform applied to y and yd)."""

    def __init__(self, dmp: Any, exp: Experiment):
        self.dmp, self.dt = dmp, dmp.dt
        self._R = _yaw_matrix(exp.base[2])
        self._o = np.array([exp.base[0], exp.base[1], exp.robot.base_height])

    def reset(self, y0: np.ndarray, goal: np.ndarray) -> None:
        self.dmp.reset(y0=(y0 - self._o) @ self._R, goal=(goal - self._o) @ self._R)

    def step(self, tau: float, error: float):
        y, yd, ydd = self.dmp.step(tau=tau, error=error)
        return y @ self._R.T + self._o, yd @ self._R.T, ydd @ self._R.T


def run_experiment(exp: Experiment, controller: str, goal: int = 0, seed: int = 0, primitive: int = 0):
    """One run: (LoopResult, run-file arrays incl. the extras, meta dict). ``controller``: a registered type name
    (the robot's default config) or a controller YAML path. ``seed`` drives the slip and the scanner noise."""
    from wbqp.sim.scanner import RobotScanner
    from wbqp.sim.simulator import SimConfig, Simulator

    robot = exp.robot
    cpath = controller_path(controller, robot.name)
    resolver, cnode = load_controller(cpath, robot)
    if exp.scene is not None and hasattr(resolver, "set_scene"):  # the map, for constraints that use one
        resolver.set_scene(exp.scene)
    pl = plan(exp, primitive, goal)
    executor = build_executor(exp, pl, cnode.string("type"))
    sim_cfg = SimConfig.from_node(exp.sim_node)
    seeds = np.random.SeedSequence(seed).generate_state(2)
    sim_cfg = SimConfig(sim_cfg.dt, sim_cfg.lag_base, sim_cfg.lag_arm, sim_cfg.pseudo_velocity,
                        type(sim_cfg.slip)(sim_cfg.slip.multiplicative, sim_cfg.slip.additive, int(seeds[0])),
                        sim_cfg.odometry)
    sim = Simulator.for_robot(robot, sim_cfg, exp.start_of(primitive))
    scanner, clearance = None, None
    if robot.scanner is not None:
        from wbqp.sim.scene import Scene

        scene = exp.scene if exp.scene is not None else Scene()
        scanner = RobotScanner(robot, scene, seed=int(seeds[1]))
        if exp.scene is not None and exp.scene.primitives():
            clearance = _clearance(robot, exp.scene)
    result = run_loop(robot, resolver, executor, sim, scanner, max_time=exp.run["max_time"],
                      scan_every=exp.run["scan_every"], end_on_stop=exp.run["end_on_stop"], clearance=clearance,
                      stall_time=exp.run["stall_time"])
    arrays = dict(result.arrays)
    arrays.update(path_planned=pl.path, planned_t=pl.t, path_demo=pl.demo, goal=pl.goal, q_min=robot.q_lower,
                  q_max=robot.q_upper, v_max=robot.v_max, goal_tolerance=np.array(exp.run["goal_tolerance"]),
                  safety_distance=np.array(exp.run["safety_distance"]),
                  completed=np.array(result.outcome == "reached"))
    meta = {"robot": robot.name, "experiment": exp.name, "experiment_file": str(exp.path),
            "controller": getattr(resolver, "name", controller), "controller_file": str(cpath),
            "config": cnode.data, "seed": seed, "wbqp_version": __version__, "primitive": exp.primitive(primitive).name,
            "primitive_index": primitive, "goal_index": goal, "trial": seed, "scene": _scene_name(exp),
            "outcome": result.outcome, "executor": exp.executor.data, "simulation": exp.sim_node.data,
            "dmp": pl.dmp_params if pl.dmp is not None else None, "base_fixed": exp.base_fixed,
            "status_legend": {"0": "ok", "1": "degraded", "2": "stopped"}}
    return result, arrays, meta


def _scene_name(exp: Experiment) -> str | None:
    if exp.scene is None:
        return None
    return str(exp.scene.file) if exp.scene.file is not None else "inline"


def _clearance(robot, scene):
    """Ground truth per tick: (base clearance [m], arm-links clearance [m]), wbqp.sim.distances.ground_truth_clearance
    (every link at any height)."""
    from wbqp.sim.distances import ground_truth_clearance

    return ground_truth_clearance(robot, scene)
