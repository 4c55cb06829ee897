"""Experiments: one YAML names the robot, the scene, the simulation, the primitive(s) with their synthesised
demonstration, the start, the goals, the executor and the controllers; :func:`run_experiment` runs one of them.

Format (docs/control.md has a full example; positions of ``start``/``demo``/``goals`` are in ``base_link`` of the
robot at its start pose, as in the thesis, and converted to world with the start base pose and ``base_height``)::

    name: youbot_arm_only
    robot: youbot                      # built-in name or robot YAML path
    tool_frame: gripper_tcp            # optional: the controlled frame (default: the robot's tool frame)
    scene: null                        # scene YAML path or an inline {obstacles: [...]} mapping (wbqp.sim.scene)
    simulation: {dt: 0.01, slip: {...}}   # wbqp.sim.simulator.SimConfig; the run seed replaces slip.seed;
                                       # backend: kinematic | mujoco (wbqp.sim.physics)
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
``wbqp.experiment.shapes.ShapeSpec``. An unknown key at any level is an error naming the closest valid one; the
top-level keys are :data:`TOP_KEYS` (``compare:`` is the comparison's section, read by wbqp.experiment.compare).
"""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from wbqp import __version__
from wbqp.config import Node, load_yaml, sample_count
from wbqp.control.executor import OnlineDMP, PathFollower, PathProgress, TimeTracker
from wbqp.control.ik import base_to_world, tool_position_ik
from wbqp.control.loop import run_loop
from wbqp.control.registry import RESOLVER_TYPES, controller_path, load_controller
from wbqp.dmp.core import MAX_BFS
from wbqp.errors import InputError

TOP_KEYS = ("name", "description", "robot", "tool_frame", "scene", "simulation", "start", "primitives", "executor",
            "run", "controllers", "compare")
START_KEYS = ("base", "base_fixed", "tool_position", "arm_seed", "arm")
RUN_KEYS = ("max_time", "goal_tolerance", "safety_distance", "scan_every", "end_on_stop", "stall_time")
PRIMITIVE_KEYS = ("name", "demo", "dmp", "learn", "goals", "description", "start", "via", "then")
DMP_KEYS = ("n_bfs", "tau", "dt", "formulation", "integrator", "alpha_y", "duration")
EXECUTORS = ("path_follower", "path_progress", "time_tracker", "online_dmp")
#: executor type -> its keys (each with its default: :func:`executor_params`); the experiment's own section may
#: also hold ``by_controller`` (a section per controller type, :func:`executor_section`)
EXECUTOR_KEYS = {"path_follower": ("type", "k_ff", "k_fb", "speed_cap", "waypoint_tolerance", "goal_tolerance",
                                   "k_rot"),
                 "path_progress": ("type", "k_fb", "speed_cap", "lookahead", "window", "goal_tolerance", "k_rot"),
                 "time_tracker": ("type", "K", "speed_cap", "goal_tolerance", "k_rot"),
                 "online_dmp": ("type", "K", "error_gain", "speed_cap", "goal_tolerance", "k_rot")}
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

    def select_primitive(self, choice: str, flag: str = "--primitive") -> int:
        """A primitive chosen on the command line (``wbqp run --primitive``, ``wbqp compare --primitives``): its
        name or its number from 1 -> its 0-based index. The one convention of both commands."""
        names = [p.name for p in self.primitives]
        if choice in names:
            return names.index(choice)
        if choice.strip().isdigit() and 1 <= int(choice) <= len(names):
            return int(choice) - 1
        listed = ", ".join(f"{i + 1} {n}" for i, n in enumerate(names))
        raise InputError(f"{flag}: {self.path.name} has no primitive {choice!r}; expected a name or a number from 1 "
                         f"({listed})")

    def select_goal(self, primitive: int, number: int, flag: str = "--goal") -> int:
        """A goal chosen on the command line: its number from 1 (as the thesis's g1..g5 and the tables) -> its
        0-based index."""
        n = self.primitive(primitive).goals.shape[0]
        if not 1 <= number <= n:
            raise InputError(f"{flag}: primitive {self.primitives[primitive].name} of {self.path.name} has goals "
                             f"numbered from 1 to {n}, got {number}")
        return number - 1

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
    from wbqp.sim.simulator import SimConfig

    node = load_yaml(path)
    node.check_keys(TOP_KEYS)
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
    start.check_keys(START_KEYS)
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
    sections = [ex] + ([ex.child("by_controller").child(k) for k in ex.child("by_controller")]
                       if "by_controller" in ex else [])
    if "by_controller" in ex:
        ex.child("by_controller").check_keys(list(RESOLVER_TYPES))
    for i, section in enumerate(sections):
        if executor_params(section, top=i == 0)[0] == "online_dmp" and not all(p.learn for p in prims):
            raise section.error("type", "online_dmp needs learned primitives (learn: true in every primitive)")
    rn = node.child("run", {})
    rn.check_keys(RUN_KEYS)
    run = {"max_time": rn.number("max_time", 60.0, min=0.0, strict_min=True),
           "goal_tolerance": rn.number("goal_tolerance", 0.005, min=0.0),
           "safety_distance": rn.number("safety_distance", 0.05, min=0.0),
           "scan_every": rn.integer("scan_every", 10, min=1), "end_on_stop": rn.boolean("end_on_stop", True),
           "stall_time": rn.number("stall_time", 0.0, min=0.0)}
    too_long = sample_count(run["max_time"], SimConfig.from_node(node.child("simulation", {})).dt,
                            "run ticks max_time / simulation.dt")
    if too_long:
        raise rn.error("max_time", f"a run that fits in memory: {too_long}")
    return Experiment(node.string("name", Path(path).stem), Path(path), robot, scene, node.child("simulation", {}),
                      base, base_fixed, q_start, prims, ex, run, node.strings("controllers", ["baseline"]), node)


def _start_configuration(robot, start: Node, base: np.ndarray) -> np.ndarray:
    if "arm" in start:
        arm = start.vector("arm", robot.n_arm)
        lo, hi = robot.q_lower[3:], robot.q_upper[3:]
        out = np.flatnonzero((arm < lo) | (arm > hi))
        if out.size:
            j = int(out[0])
            raise start.error("arm", f"joint values within the limits; {robot.arm_joints[j]} = {arm[j]:g} is outside "
                                     f"[{lo[j]:g}, {hi[j]:g}] rad")
        return np.concatenate([base, arm])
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
    dmp.check_keys(DMP_KEYS)
    params = {"n_bfs": dmp.integer("n_bfs", d["n_bfs"], min=1, max=MAX_BFS),
            "tau": dmp.number("tau", d["tau"], min=0.0, strict_min=True),
            "dt": dmp.number("dt", d["dt"], min=0.0, strict_min=True),
            "formulation": dmp.string("formulation", d["formulation"], choices=("classic", "robust")),
            "integrator": dmp.string("integrator", d["integrator"], choices=("euler", "exact")),
            "alpha_y": dmp.number("alpha_y", d["alpha_y"], min=0.0, strict_min=True),
            # rollout length in the DMP's time (pydmps's run_time: 1 = the phase decays to x = exp(-alpha_x))
            "duration": dmp.number("duration", d["duration"], min=0.0, strict_min=True)}
    too_long = sample_count(params["duration"] / params["tau"], params["dt"], "rollout steps duration / tau / dt")
    if too_long:
        raise dmp.error("dt", f"a rollout that fits in memory: {too_long}")
    return params


#: the largest coordinate of an experiment position [m] (base_link at start): a mobile manipulator's room
MAX_POSITION = 1e3


def _position(node: Node, p: np.ndarray, key: str) -> np.ndarray:
    """``p`` if every coordinate is within +-MAX_POSITION, else a ConfigError for ``key``."""
    if np.any(np.abs(p) > MAX_POSITION):
        raise node.error(key, f"coordinates within +-{MAX_POSITION:g} m, got {p.tolist()}")
    return p


def _check_demo(demo: Node) -> None:
    """Type and range of every key of a ``demo:`` (wbqp.experiment.shapes.ShapeSpec) before anything is built."""
    from wbqp.experiment.shapes import SHAPES, ShapeSpec

    d = ShapeSpec("straight", (0.0, 0.0, 0.0), (0.0, 0.0, 0.0))
    demo.string("shape", choices=SHAPES)
    for key in ("start", "end", "bulge", "normal"):
        if key in demo or key == "end":
            _position(demo, demo.vector(key, 3), key)
    demo.integer("axis", d.axis, min=0, max=2)
    for key in ("step_width", "periods", "sharpness", "shake_hz"):
        demo.number(key, getattr(d, key), min=0.0, strict_min=True)
    demo.number("amplitude", d.amplitude)
    demo.number("shake", d.shake, min=0.0)
    demo.integer("seed", d.seed, min=0)
    demo.boolean("recorded", False)
    duration = demo.number("duration", d.duration, min=0.0, strict_min=True)
    too_long = sample_count(duration, demo.number("dt", d.dt, min=0.0, strict_min=True), "demo samples duration / dt")
    if too_long:
        raise demo.error("dt", f"a demonstration that fits in memory: {too_long}")


def _primitive(node: Node, index: int) -> Primitive:
    node.check_keys(PRIMITIVE_KEYS)
    demo = node.child("demo")
    demo.check_keys([*SHAPE_KEYS, "recorded"])
    _check_demo(demo)
    demo_spec = {k: demo.raw(k) for k in demo}
    learn = node.boolean("learn", True)
    dmp_params = _dmp_params(node.child("dmp", {}))
    goals = node.matrix("goals", (None, 3))
    if goals.shape[0] == 0:
        raise node.error("goals", "at least one goal [x, y, z]")
    for i, g in enumerate(goals):
        _position(node, g, f"goals[{i}]")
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
        _check_demo(tdemo)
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
        t, path, vel = rolled_path(p0_base, roll)
    else:
        spec_goal = ShapeSpec(**{**{k: tuple(v) if isinstance(v, list) else v for k, v in spec.items()},
                                 "start": tuple(p0_base), "end": tuple(g_base), "shake": 0.0})
        path = shape_path(spec_goal, min_jerk_progress(demo_t.shape[0]))
        t = demo_t
        vel = np.gradient(path, t, axis=0)
    return world_plan(exp.robot, exp.base, demo, t, path, vel, g_base, dmp, prim.dmp)


def rolled_path(p0_base: np.ndarray, roll) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """A DMP rollout as a planned path: (t (P,) [s], positions (P, 3), velocities (P, 3)) with the start
    ``p0_base`` at rest prepended (t = 0)."""
    return np.concatenate([[0.0], roll.t]), np.vstack([p0_base, roll.y]), np.vstack([np.zeros(3), roll.yd])


def world_plan(robot, base: np.ndarray, demo: np.ndarray, t: np.ndarray, path: np.ndarray, vel: np.ndarray,
               g_base: np.ndarray, dmp: Any, dmp_params: dict[str, Any]) -> Plan:
    """A plan given in ``base_link`` of the robot at base pose ``base`` (x, y, yaw) mapped to world."""
    R = _yaw_matrix(base[2])
    return Plan(base_to_world(robot, base, demo), t, base_to_world(robot, base, path), vel @ R.T,
                base_to_world(robot, base, g_base), dmp, dict(dmp_params))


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


def executor_params(ex: Node, top: bool = False) -> tuple[str, dict[str, float]]:
    """An ``executor:`` section -> (type, keyword arguments of that executor); every key checked (``top``: the
    experiment's own section, which may also hold ``by_controller``)."""
    kind = ex.string("type", "path_follower", choices=EXECUTORS)
    ex.check_keys([*EXECUTOR_KEYS[kind], *(["by_controller"] if top else [])])
    params = {"goal_tolerance": ex.number("goal_tolerance", 0.001, min=0.0), "k_rot": ex.number("k_rot", 1.0, min=0.0),
              "speed_cap": ex.number("speed_cap", 0.05 if kind in ("path_follower", "path_progress") else 0.0,
                                     min=0.0)}
    if kind == "path_follower":
        params.update(k_ff=ex.number("k_ff", 60.0, min=0.0), k_fb=ex.number("k_fb", 10.0, min=0.0),
                      waypoint_tolerance=ex.number("waypoint_tolerance", 0.005, min=0.0))
    elif kind == "path_progress":
        params.update(k_fb=ex.number("k_fb", 10.0, min=0.0),
                      lookahead=ex.number("lookahead", 0.01, min=0.0, strict_min=True),
                      window=ex.number("window", 0.1, min=0.0, strict_min=True))
    else:
        params["K"] = ex.number("K", 10.0, min=0.0)
        if kind == "online_dmp":
            params["error_gain"] = ex.number("error_gain", 1.0, min=0.0)
    return kind, params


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
    return executor_from_node(ex, pl, exp.robot, exp.base, top=ex is exp.executor)


def executor_from_node(ex: Node, pl: Plan, robot, base: np.ndarray, top: bool = False):
    """The executor an ``executor:`` section describes, over the plan ``pl`` (world frame); ``base`` (x, y, yaw) is
    the base pose whose ``base_link`` the plan's DMP works in (used by ``online_dmp``); ``top``: the experiment's
    own section (:func:`executor_params`)."""
    kind, params = executor_params(ex, top)
    if kind == "path_follower":
        return PathFollower(pl.path, **params)
    if kind == "path_progress":
        return PathProgress(pl.path, **params)
    if kind == "time_tracker":
        return TimeTracker(pl.t, pl.path, pl.velocity, **params)
    if pl.dmp is None:
        raise ex.error("type", "online_dmp needs a learned primitive (learn: true)")
    return OnlineDMP(_WorldDMP(pl.dmp, robot, base), pl.path[0], pl.goal, pl.dmp_params["tau"], 1.0, **params)


class _WorldDMP:
    """A base_link DMP stepped in world coordinates (the rigid start-base transform applied to y and yd)."""

    def __init__(self, dmp: Any, robot, base: np.ndarray):
        self.dmp, self.dt = dmp, dmp.dt
        self._R = _yaw_matrix(base[2])
        self._o = np.array([base[0], base[1], robot.base_height])

    def reset(self, y0: np.ndarray, goal: np.ndarray) -> None:
        self.dmp.reset(y0=(y0 - self._o) @ self._R, goal=(goal - self._o) @ self._R)

    def step(self, tau: float, error: float):
        y, yd, ydd = self.dmp.step(tau=tau, error=error)
        return y @ self._R.T + self._o, yd @ self._R.T, ydd @ self._R.T


def controller_file(exp: Experiment, name: str) -> Path:
    """A controller name -> its YAML, for this experiment. A registered type name (``qp``) that the experiment's
    ``controllers:`` list does not hold itself is the experiment's own config of that type when the list names
    exactly one (e.g. the base-locked QP of an arm-only experiment), else the robot's default config of that type.
    Other names are YAML paths (tried from the current folder, then from the experiment's) or shipped config names
    (:func:`wbqp.control.registry.controller_path`)."""
    if name in RESOLVER_TYPES and name not in exp.controllers:
        own = [p for p in (_listed_file(exp, c) for c in exp.controllers) if p is not None and _yaml_type(p) == name]
        if len(own) == 1:
            return own[0]
    listed = _listed_file(exp, name)
    return listed if listed is not None else controller_path(name, exp.robot.name).resolve()


def _listed_file(exp: Experiment, name: str) -> Path | None:
    """The YAML file a controller name of the experiment names (current folder first), or None for a type name,
    a shipped config name or a missing file."""
    if name in RESOLVER_TYPES:
        return None
    for p in (Path(name), exp.path.parent / name):
        if p.is_file():
            return p.resolve()
    return None


def _yaml_type(path: Path) -> str | None:
    """The ``type:`` of a controller YAML, None when it has none (the registry reports that when it is loaded)."""
    node = load_yaml(path)
    return node.string("type") if "type" in node else None


def run_experiment(exp: Experiment, controller: str, goal: int = 0, seed: int = 0, primitive: int = 0,
                   backend: str | None = None):
    """One run: (LoopResult, run-file arrays incl. the extras, meta dict). ``controller``: a registered type name
    (the robot's default config) or a controller YAML path. ``seed`` drives the slip and the scanner noise.
    ``backend`` (``kinematic`` | ``mujoco``) overrides ``simulation.backend`` (the CLI's ``--sim``)."""
    robot = exp.robot
    cpath = controller_file(exp, controller)
    resolver, cnode = load_controller(cpath, robot)
    if exp.scene is not None and hasattr(resolver, "set_scene"):  # the map, for constraints that use one
        resolver.set_scene(exp.scene)
    pl = plan(exp, primitive, goal)
    executor = build_executor(exp, pl, cnode.string("type"))
    sim, scanner = seeded_simulation(robot, exp.sim_node, exp.start_of(primitive), exp.scene, seed, backend)
    clearance = truth = None
    if exp.scene is not None and exp.scene.primitives():
        if sim.config.backend == "mujoco":
            from wbqp.control.loop import tick_count
            from wbqp.sim.physics import PhysicsTruth

            clearance = truth = PhysicsTruth(sim.engine, tick_count(exp.run["max_time"], sim.config.dt))
        elif scanner is not None:
            clearance = _clearance(robot, exp.scene)
    result = run_loop(robot, resolver, executor, sim, scanner, max_time=exp.run["max_time"],
                      scan_every=exp.run["scan_every"], end_on_stop=exp.run["end_on_stop"], clearance=clearance,
                      stall_time=exp.run["stall_time"])
    arrays = dict(result.arrays)
    if truth is not None:
        arrays.update(truth.arrays())
    arrays.update(path_planned=pl.path, planned_t=pl.t, path_demo=pl.demo, goal=pl.goal, q_min=robot.q_lower,
                  q_max=robot.q_upper, v_max=robot.v_max, goal_tolerance=np.array(exp.run["goal_tolerance"]),
                  safety_distance=np.array(exp.run["safety_distance"]),
                  completed=np.array(result.outcome == "reached"))
    meta = {"robot": robot.name, "experiment": exp.name, "experiment_file": str(exp.path),
            "controller": getattr(resolver, "name", controller), "controller_file": str(cpath),
            "config": cnode.data, "seed": seed, "wbqp_version": __version__, "primitive": exp.primitive(primitive).name,
            "primitive_index": primitive, "goal_index": goal, "trial": seed, "scene": _scene_name(exp),
            "outcome": result.outcome, "executor": exp.executor.data, "simulation": exp.sim_node.data,
            "sim_backend": sim.config.backend,
            "dmp": pl.dmp_params if pl.dmp is not None else None, "base_fixed": exp.base_fixed,
            "status_legend": {"0": "ok", "1": "degraded", "2": "stopped"}}
    return result, arrays, meta


def seeded_simulation(robot, sim_node: Node, q0: np.ndarray, scene, seed: int, backend: str | None = None):
    """The simulator of a ``simulation:`` section starting at ``q0`` and the robot's scanner over ``scene`` (None:
    an empty one), both seeded from ``seed`` as every run does (slip and scanner noise from one SeedSequence).
    ``backend`` (``kinematic`` | ``mujoco``) overrides the section's ``backend``.
    Returns (Simulator or PhysicsSimulator, RobotScanner or None when the robot has no scanner)."""
    import dataclasses

    from wbqp.sim.scanner import RobotScanner
    from wbqp.sim.scene import Scene
    from wbqp.sim.simulator import BACKENDS, SimConfig, Simulator

    if backend is not None and backend not in BACKENDS:
        raise InputError(f"--sim: expected one of {', '.join(BACKENDS)}, got {backend!r}")
    sim_cfg = SimConfig.from_node(sim_node)
    seeds = np.random.SeedSequence(seed).generate_state(2)
    sim_cfg = dataclasses.replace(sim_cfg, slip=dataclasses.replace(sim_cfg.slip, seed=int(seeds[0])),
                                  backend=backend or sim_cfg.backend)
    if sim_cfg.backend == "mujoco":
        from wbqp.sim.physics import PhysicsSimulator

        sim = PhysicsSimulator(robot, scene, sim_cfg, q0)
    else:
        sim = Simulator.for_robot(robot, sim_cfg, q0)
    scanner = None
    if robot.scanner is not None:
        scanner = RobotScanner(robot, scene if scene is not None else Scene(), seed=int(seeds[1]))
        if sim_cfg.backend == "mujoco":
            from wbqp.sim.physics import PhysicsScanner

            inner = scanner.scanner
            scanner.scanner = PhysicsScanner(sim.engine, inner.spec, inner.height, rng=inner.rng)
    return sim, scanner


def _scene_name(exp: Experiment) -> str | None:
    if exp.scene is None:
        return None
    return str(exp.scene.file) if exp.scene.file is not None else "inline"


def _clearance(robot, scene):
    """Ground truth per tick: (base clearance [m], arm-links clearance [m]), wbqp.sim.distances.ground_truth_clearance
    (every link at any height)."""
    from wbqp.sim.distances import ground_truth_clearance

    return ground_truth_clearance(robot, scene)
