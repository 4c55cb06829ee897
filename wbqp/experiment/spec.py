"""Experiments: one YAML names the robot, the scene, the simulation, the primitive(s) with their synthesised
demonstration, the start, the goals, the executor and the controllers. :func:`load_experiment` parses it once,
into frozen typed objects (:class:`Experiment`, :class:`Primitive`, :class:`RunSpec`, :class:`DmpSpec`,
:class:`CompareSpec`; the executor sections are :class:`wbqp.control.executors.ExecutorSpec`, parsed by the executor
they name); :func:`wbqp.experiment.run.run_experiment` runs one goal of it.

Format (docs/control.md has a full example; positions of ``start``/``demo``/``goals`` are in ``base_link`` of the
robot at its start pose, as in the thesis, and converted to world with the start base pose and ``base_height``)::

    name: youbot_arm_only
    robot: youbot                      # built-in name or robot YAML path
    tool_frame: gripper_tcp            # optional: the controlled frame (default: the robot's tool frame)
    scene: null                        # scene YAML path or an inline {obstacles: [...]} mapping (wbqp.world.scene)
    simulation: {dt: 0.01, slip: {...}}   # wbqp.sim.simulator.SimConfig; the run seed replaces slip.seed;
                                       # backend: kinematic | mujoco (wbqp.sim.physics)
    localisation: {enabled: false}     # wbqp.scan.localisation: scan-to-map localisation fused with odometry
                                       # (map: a nav2 map YAML, default the scene at the scanner's height)
    start:
      base: [0, 0, 0]                  # x, y, yaw in world
      base_locked: true                # lock the base (arm-only experiments)
      tool_position: [0.522, -0.058, 0.042]   # IK (wbqp.robots.ik) from arm_seed puts the tool there
      arm_seed: [2.95, 2.2, -1.5, 2.2, 2.923] # or a configuration name ("candle"); or give `arm:` to skip the IK
    primitives:
      - name: parabola1
        demo: {shape: parabola, end: [0.537, 0.161, 0.044], bulge: [0.04, 0, 0], duration: 4.0, dt: 0.01}
        dmp: {n_bfs: 50, tau: 1.0, dt: 0.01, formulation: classic}   # or `learn: false`: the shape itself
        goals: [[0.537, 0.161, 0.044], ...]
    executor: {type: path_follower, k_ff: 60, k_fb: 10, speed_cap: 0.05, waypoint_tolerance: 0.005,
               goal_tolerance: 0.001}      # the thesis's follower; or path_progress {k_fb, speed_cap, lookahead,
                                           # window} (the default without a type: it cannot stall behind a
                                           # waypoint), time_tracker {K, speed_cap} or online_dmp {K, error_gain}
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
wbqp.record (:func:`wbqp.experiment.plan.recorded_demo`), so the primitive learns from what the recorder measured.

The demo starts at ``start.tool_position`` unless ``demo.start`` is given; its other keys are those of
``wbqp.experiment.shapes.ShapeSpec``. An unknown key at any level is an error naming the closest valid one; the
top-level keys are :data:`TOP_KEYS` (``compare:`` is the comparison's section, :class:`CompareSpec`, used by
wbqp.experiment.compare). Every section is checked here, at load; nothing is parsed again per run.
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from wbqp.config import Node, load_yaml, sample_count
from wbqp.control.executors import ExecutorSpec
from wbqp.control.registry import RESOLVER_TYPES
from wbqp.errors import ConfigError, InputError
from wbqp.experiment.shapes import SHAPES, ShapeSpec
from wbqp.ranges import MAX_BFS, MAX_SAMPLES, MAX_TRIALS
from wbqp.robots.frames import base_to_world
from wbqp.robots.ik import tool_position_ik
from wbqp.scan.localisation import LocalisationSpec
from wbqp.sim.simulator import SimConfig

TOP_KEYS = ("name", "description", "robot", "tool_frame", "scene", "simulation", "localisation", "start",
            "primitives", "executor", "run", "controllers", "compare")
START_KEYS = ("base", "base_locked", "tool_position", "arm_seed", "arm")
RUN_KEYS = ("max_time", "goal_tolerance", "safety_distance", "scan_every", "end_on_stop", "stall_time")
PRIMITIVE_KEYS = ("name", "demo", "dmp", "learn", "goals", "description", "start", "via", "then")
DMP_KEYS = ("n_bfs", "tau", "dt", "formulation", "integrator", "alpha_y", "duration")
COMPARE_KEYS = ("trials", "seed", "notes", "variants")
#: the keys of the experiment's ``executor:`` section besides those of the executor it names (wbqp.control.executors):
#: ``by_controller``, a section per controller type (:meth:`Experiment.executor_for`)
EXECUTOR_OWN_KEYS = ("by_controller",)
SHAPE_KEYS = ("shape", "start", "end", "bulge", "axis", "step_width", "amplitude", "periods", "normal", "sharpness",
              "duration", "dt", "shake", "shake_hz", "seed")
#: the largest coordinate of an experiment position [m] (base_link at start): a mobile manipulator's room
#: the quantities of a base pose [x, y, yaw] (:data:`wbqp.ranges.RANGES`)
BASE_POSE = ("position", "position", "angle")
#: the largest step width, number of periods or sharpness of a synthesised demo shape (dimensionless)
MAX_SHAPE_PARAMETER = 1e4


@dataclass(frozen=True)
class RunSpec:
    """``run:``: how long a run may last [s], the success radius and the clearance counted [m], a scan recorded every
    ``scan_every`` ticks, whether a STOPPED status ends the run, and the stall time [s] (0: never stalled)."""

    max_time: float = 60.0
    goal_tolerance: float = 0.005
    safety_distance: float = 0.05
    scan_every: int = 10
    end_on_stop: bool = True
    stall_time: float = 0.0

    @classmethod
    def from_node(cls, rn: Node) -> RunSpec:
        rn.check_keys(RUN_KEYS)
        return cls(rn.number("max_time", 60.0, min=0.0, strict_min=True, quantity="duration"),
                   rn.number("goal_tolerance", 0.005, quantity="length"),
                   rn.number("safety_distance", 0.05, quantity="length"),
                   rn.integer("scan_every", 10, min=1, max=MAX_SAMPLES), rn.boolean("end_on_stop", True),
                   rn.number("stall_time", 0.0, quantity="duration"))


@dataclass(frozen=True)
class DmpSpec:
    """``dmp:`` of a primitive: the DiscreteDMP's parameters and its rollout (``tau``, ``duration`` in the DMP's time:
    pydmps's run_time, 1 = the phase decays to x = exp(-alpha_x))."""

    n_bfs: int = 50
    tau: float = 1.0
    dt: float = 0.01
    formulation: str = "classic"
    integrator: str = "euler"
    alpha_y: float = 25.0
    duration: float = 1.0

    @classmethod
    def from_node(cls, dmp: Node, defaults: DmpSpec | None = None) -> DmpSpec:
        d = defaults or cls()
        dmp.check_keys(DMP_KEYS)
        spec = cls(dmp.integer("n_bfs", d.n_bfs, min=1, max=MAX_BFS),
                   dmp.number("tau", d.tau, min=0.0, strict_min=True, quantity="time_scale"),
                   dmp.number("dt", d.dt, min=0.0, strict_min=True, quantity="time_step"),
                   dmp.string("formulation", d.formulation, choices=("classic", "robust")),
                   dmp.string("integrator", d.integrator, choices=("euler", "exact")),
                   dmp.number("alpha_y", d.alpha_y, min=0.0, strict_min=True, quantity="dmp_gain"),
                   dmp.number("duration", d.duration, min=0.0, strict_min=True, quantity="time_scale"))
        too_long = sample_count(spec.duration / spec.tau, spec.dt, "rollout steps duration / tau / dt")
        if too_long:
            raise dmp.error("dt", f"a rollout that fits in memory: {too_long}")
        return spec

    def as_dict(self) -> dict[str, Any]:
        """The parameters as a mapping (run-file ``meta.dmp``)."""
        return dataclasses.asdict(self)

    def fit(self, demo: np.ndarray, timestamps: np.ndarray):
        """A ``wbqp.dmp.DiscreteDMP`` with these parameters fitted to ``demo`` (K, 3) at ``timestamps`` (K,) [s]."""
        from wbqp.dmp import DiscreteDMP

        return DiscreteDMP(n_bfs=self.n_bfs, dt=self.dt, formulation=self.formulation, integrator=self.integrator,
                           alpha_y=self.alpha_y).fit(demo, timestamps=timestamps)


@dataclass(frozen=True)
class DemoSpec:
    """``demo:``: the synthesised demonstration (its start filled in at load: ``demo.start``, else the tool's start
    position) and whether it is recorded back through the ArUco pipeline."""

    shape: ShapeSpec
    recorded: bool = False


@dataclass(frozen=True)
class SequencePart:
    """``then:`` of a primitive: the demonstration and the DMP of the second part of a sequence."""

    demo: DemoSpec
    dmp: DmpSpec


@dataclass(frozen=True, eq=False)
class Primitive:
    """One primitive: its demonstration (``base_link`` at start), how it is learned, its goals (G, 3) (``base_link``),
    its own start configuration (None: the experiment's) and, for a sequence, the first part's goal ``via``
    (``base_link``) with the second part ``then``."""

    name: str
    demo: DemoSpec
    learn: bool
    dmp: DmpSpec
    goals: np.ndarray
    q_start: np.ndarray | None = None
    via: np.ndarray | None = None
    then: SequencePart | None = None
    #: file and key path of the primitive's section (for errors found when it is planned)
    file: Path | None = field(default=None, repr=False)
    key: str = field(default="", repr=False)

    def error(self, key: str, expected: str) -> ConfigError:
        return ConfigError(self.file, f"{self.key}.{key}", expected)


@dataclass(frozen=True)
class CompareSpec:
    """``compare:`` (wbqp.experiment.compare): trials per goal, the sweep seed, the thesis's notes by (primitive, goal
    number from 1) and the formulation variants (primitive -> the primitive it re-runs)."""

    trials: int = 1
    seed: int = 0
    notes: tuple[tuple[tuple[str, int], str], ...] = ()
    variants: tuple[tuple[str, str], ...] = ()

    @classmethod
    def from_node(cls, section: Node, prims: list[tuple[str, int]]) -> CompareSpec:
        section.check_keys(COMPARE_KEYS)
        return cls(section.integer("trials", 1, min=1, max=MAX_TRIALS), section.integer("seed", 0, min=0),
                   tuple(_notes(section, prims).items()), tuple(_variants(section, [p for p, _ in prims]).items()))


def _notes(section: Node, prims: list[tuple[str, int]]) -> dict[tuple[str, int], str]:
    """``compare.notes``: primitive -> {goal number from 1: note}."""
    if "notes" not in section:
        return {}
    raw = section.raw("notes")
    n_goals = dict(prims)
    if not isinstance(raw, dict):
        raise section.error("notes", "a mapping primitive -> {goal number: note}")
    out = {}
    for prim, goals in raw.items():
        if str(prim) not in n_goals:
            raise section.error(f"notes.{prim}", f"a primitive of the experiment ({', '.join(n_goals)})")
        if not isinstance(goals, dict):
            raise section.error(f"notes.{prim}", "a mapping {goal number: note}")
        for g, text in goals.items():
            if isinstance(g, bool) or not isinstance(g, int) or not 1 <= g <= n_goals[str(prim)]:
                raise section.error(f"notes.{prim}.{g}", f"a goal number from 1 to {n_goals[str(prim)]} as the key")
            if not isinstance(text, str):
                raise section.error(f"notes.{prim}.{g}", "a note (text)")
            out[(str(prim), g)] = text
    return out


def _variants(section: Node, names: list[str]) -> dict[str, str]:
    """``compare.variants``: primitive -> the primitive it re-runs with the other formulation (both in the
    experiment)."""
    if "variants" not in section:
        return {}
    raw = section.raw("variants")
    if not isinstance(raw, dict):
        raise section.error("variants", "a mapping primitive -> the primitive it re-runs")
    for variant, base in raw.items():
        for key, name in ((f"variants.{variant}", variant), (f"variants.{variant}", base)):
            if not isinstance(name, str) or name not in names:
                raise section.error(key, f"primitive names of the experiment ({', '.join(names)}), got {name!r}")
        if variant == base:
            raise section.error(f"variants.{variant}", "another primitive than itself")
    return {str(k): str(v) for k, v in raw.items()}


@dataclass(frozen=True, eq=False)
class Experiment:
    """A loaded experiment (module doc), every section typed. ``simulation_data`` is the ``simulation:`` section as
    written (run-file ``meta.simulation``). Change a copy with :meth:`replace` (``exp.replace(run=...)``) or
    :meth:`with_run`."""

    name: str
    path: Path
    robot: Any
    scene: Any
    simulation: SimConfig
    base: np.ndarray
    base_locked: bool
    q_start: np.ndarray
    primitives: tuple[Primitive, ...]
    executor: ExecutorSpec
    run: RunSpec
    controllers: tuple[str, ...]
    description: str = ""
    compare: CompareSpec = field(default_factory=CompareSpec)
    #: controller type (``baseline``, ``qp``) -> its own executor section (``executor.by_controller``)
    executor_by_controller: tuple[tuple[str, ExecutorSpec], ...] = ()
    simulation_data: dict[str, Any] = field(default_factory=dict, repr=False)
    #: ``localisation:`` (off by default: the controller believes odometry)
    localisation: LocalisationSpec = field(default_factory=LocalisationSpec)

    def replace(self, **changes: Any) -> Experiment:
        """A copy with ``changes`` (dataclasses.replace)."""
        return dataclasses.replace(self, **changes)

    def with_run(self, **changes: Any) -> Experiment:
        """A copy whose ``run:`` section has ``changes`` (``exp.with_run(max_time=5.0)``)."""
        return dataclasses.replace(self, run=dataclasses.replace(self.run, **changes))

    def without_slip(self) -> Experiment:
        """A copy with the base slip switched off (``--no-slip``)."""
        data = {**self.simulation_data, "slip": {"multiplicative": 0.0, "additive": 0.0}}
        return dataclasses.replace(self, simulation=SimConfig.from_dict(data, self.path), simulation_data=data)

    @property
    def localised_in_scene(self) -> bool:
        """Whether the controller localises in the scene itself (localisation on, the map the scene at the
        scanner's height): the scene is then the robot's map, with its 3-D geometry
        (:meth:`wbqp.control.interface.Resolver.set_scene`'s ``localised``)."""
        return bool(self.localisation.enabled and self.localisation.map_file is None and self.scene is not None)

    def without_localisation(self) -> Experiment:
        """A copy whose controller believes odometry (``--no-localisation``)."""
        return dataclasses.replace(self, localisation=dataclasses.replace(self.localisation, enabled=False))

    def executor_for(self, controller_type: str | None = None) -> ExecutorSpec:
        """The executor section that applies to a controller of type ``controller_type`` (``baseline``, ``qp``): its
        ``by_controller`` entry if there is one, else the experiment's own."""
        return dict(self.executor_by_controller).get(controller_type, self.executor)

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


def lock_base(robot) -> None:
    """Lock the base of ``robot``: zero base velocity limits (every resolver and the simulator respect them)."""
    robot.base_locked = True
    robot.v_max[:3] = 0.0


def load_experiment(path: str | Path) -> Experiment:
    """Read an experiment YAML (module doc), check every section and build the robot, the scene, the start
    configurations and the demonstrations' shapes."""
    from wbqp.robots import load_robot
    from wbqp.world.scene import Scene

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
    if "base_fixed" in start:  # the old name of base_locked
        raise start.error("base_fixed", "renamed: the key is now base_locked")
    start.check_keys(START_KEYS)
    base = start.vector("base", 3, [0.0, 0.0, 0.0], quantity=BASE_POSE)
    base_locked = start.boolean("base_locked", False)
    if base_locked:
        lock_base(robot)
    q_start = _start_configuration(robot, start, base)
    prim_nodes = node.children("primitives")
    parsed = [_primitive(p) for p in prim_nodes]
    if not parsed:
        raise node.error("primitives", "at least one primitive")
    prims = tuple(_finish_primitive(robot, start, base, q_start, p, i, parts)
                  for i, (p, parts) in enumerate(zip(prim_nodes, parsed, strict=True)))
    ex = node.child("executor", {})
    executor = ExecutorSpec.from_node(ex, EXECUTOR_OWN_KEYS)
    by_controller: tuple[tuple[str, ExecutorSpec], ...] = ()
    if "by_controller" in ex:
        bc = ex.child("by_controller")
        bc.check_keys(list(RESOLVER_TYPES))
        by_controller = tuple((k, ExecutorSpec.from_node(bc.child(k))) for k in bc)
    for spec in (executor, *(s for _, s in by_controller)):
        if spec.needs_dmp and not all(p.learn for p in prims):
            raise ConfigError(spec.file, f"{spec.key}.type",
                              f"{spec.kind} needs learned primitives (learn: true in every primitive)")
    run = RunSpec.from_node(node.child("run", {}))
    sim_node = node.child("simulation", {})
    simulation = SimConfig.from_node(sim_node)
    too_long = sample_count(run.max_time, simulation.dt, "run ticks max_time / simulation.dt")
    if too_long:
        raise node.child("run", {}).error("max_time", f"a run that fits in memory: {too_long}")
    compare = CompareSpec.from_node(node.child("compare", {}), [(p.name, p.goals.shape[0]) for p in prims])
    localisation = _localisation(node, robot, scene)
    return Experiment(node.string("name", Path(path).stem), Path(path), robot, scene, simulation, base, base_locked,
                      q_start, prims, executor, run, tuple(node.strings("controllers", ["baseline"])),
                      str(node.raw("description", "")), compare, by_controller, sim_node.data, localisation)


def _localisation(node: Node, robot, scene) -> LocalisationSpec:
    """``localisation:`` parsed and, when enabled, its map built once (a map that cannot be had is an error at
    load naming the key, not a failure of every run)."""
    section = node.child("localisation", {})
    spec = LocalisationSpec.from_node(section)
    if not spec.enabled:
        return spec
    from wbqp.sim.scanner import RobotScanner

    if robot.scanner is None:
        raise section.error("enabled", f"a robot with a base laser to localise with; {robot.name} has none")
    try:
        rs = RobotScanner(robot, scene if scene is not None else _empty_scene())
    except InputError as exc:
        raise section.error("enabled", f"a horizontal base scanner fixed to the base ({exc})") from None
    try:
        spec.grid(scene, rs.scanner.height)
    except (InputError, ConfigError) as exc:
        raise section.error("map", f"a map to localise in: {str(exc).removeprefix('localisation: ')}") from None
    return spec


def _empty_scene():
    from wbqp.world.scene import Scene

    return Scene()


def _start_configuration(robot, start: Node, base: np.ndarray) -> np.ndarray:
    if "arm" in start:
        arm = start.vector("arm", robot.n_arm, quantity="joint_position")
        lo, hi = robot.q_lower[3:], robot.q_upper[3:]
        out = np.flatnonzero((arm < lo) | (arm > hi))
        if out.size:
            j = int(out[0])
            raise start.error("arm", f"joint values within the limits; {robot.arm_joints[j]} = {arm[j]:g} is outside "
                                     f"[{lo[j]:g}, {hi[j]:g}] rad")
        return np.concatenate([base, arm])
    seed = _arm_seed(robot, start, base)
    if "tool_position" not in start:
        return seed
    target = base_to_world(robot, base, start.vector("tool_position", 3, quantity="position"))
    try:
        return tool_position_ik(robot, target, seed).q
    except InputError as exc:
        raise start.error("tool_position", f"a position the arm reaches from arm_seed ({exc})") from None


def _arm_seed(robot, start: Node, base: np.ndarray) -> np.ndarray:
    seed_raw = start.raw("arm_seed", "home")
    return (robot.named_configuration(seed_raw, tuple(base)) if isinstance(seed_raw, str)
            else np.concatenate([base, start.vector("arm_seed", robot.n_arm, quantity="joint_position")]))


def _demo_values(demo: Node, keys: tuple[str, ...]) -> dict[str, Any]:
    """Type and range of every key of a ``demo:`` (wbqp.experiment.shapes.ShapeSpec) -> the ShapeSpec fields given
    (``start`` may be missing: it is filled in once the start configuration is known)."""
    demo.check_keys(list(keys))
    d = ShapeSpec("straight", (0.0, 0.0, 0.0), (0.0, 0.0, 0.0))
    values: dict[str, Any] = {"shape": demo.string("shape", choices=SHAPES)}
    for key in ("start", "end", "bulge", "normal"):
        if key in demo or key == "end":
            values[key] = tuple(demo.vector(key, 3, quantity="position").tolist())
    values["axis"] = demo.integer("axis", d.axis, min=0, max=2)
    for key in ("step_width", "periods", "sharpness"):  # a fraction of the path, a count, a shape parameter
        values[key] = demo.number(key, getattr(d, key), min=0.0, strict_min=True, max=MAX_SHAPE_PARAMETER)
    values["shake_hz"] = demo.number("shake_hz", d.shake_hz, min=0.0, strict_min=True, quantity="frequency")
    values["amplitude"] = demo.number("amplitude", d.amplitude, quantity="position")
    values["shake"] = demo.number("shake", d.shake, quantity="length")
    values["seed"] = demo.integer("seed", d.seed, min=0)
    values["duration"] = demo.number("duration", d.duration, min=0.0, strict_min=True, quantity="duration")
    values["dt"] = demo.number("dt", d.dt, min=0.0, strict_min=True, quantity="time_step")
    too_long = sample_count(values["duration"], values["dt"], "demo samples duration / dt")
    if too_long:
        raise demo.error("dt", f"a demonstration that fits in memory: {too_long}")
    return values


def _primitive(node: Node) -> dict[str, Any]:
    """Every key of a primitive checked; its parts (the demo's start may still be missing)."""
    node.check_keys(PRIMITIVE_KEYS)
    demo_node = node.child("demo")
    demo = _demo_values(demo_node, (*SHAPE_KEYS, "recorded"))
    recorded = demo_node.boolean("recorded", False)
    learn = node.boolean("learn", True)
    dmp = DmpSpec.from_node(node.child("dmp", {}))
    goals = node.matrix("goals", (None, 3), quantity="position")
    if goals.shape[0] == 0:
        raise node.error("goals", "at least one goal [x, y, z]")
    parts: dict[str, Any] = {"demo": demo, "recorded": recorded, "learn": learn, "dmp": dmp, "goals": goals}
    if ("via" in node) != ("then" in node):
        raise node.error("then" if "via" in node else "via", "'via' and 'then' together (a sequence of two parts)")
    if "then" in node:
        if not learn:
            raise node.error("learn", "true for a sequence (via/then): the parts are learned DMPs")
        parts["via"] = node.vector("via", 3, quantity="position")
        tn = node.child("then")
        tn.check_keys(["demo", "dmp"])
        parts["then_demo"] = _demo_values(tn.child("demo"), SHAPE_KEYS)
        parts["then_dmp"] = DmpSpec.from_node(tn.child("dmp", {}), dmp)
    return parts


def _shape(node: Node, key: str, values: dict[str, Any], start: np.ndarray) -> ShapeSpec:
    try:
        return ShapeSpec(**{"start": tuple(start.tolist()), **values})
    except (TypeError, ValueError) as exc:
        raise node.error(key, f"a valid shape description ({exc})") from None


def _finish_primitive(robot, start: Node, base: np.ndarray, q_start: np.ndarray, node: Node, index: int,
                      parts: dict[str, Any]) -> Primitive:
    """The primitive with its start configuration (its own ``start:`` tool position by IK from the experiment's
    ``start.arm_seed``) and its demonstrations' shapes, which start at the tool unless their ``start`` is given."""
    q_own = None
    if "start" in node:
        try:
            q_own = tool_position_ik(robot, base_to_world(robot, base, node.vector("start", 3, quantity="position")),
                                     _arm_seed(robot, start, base)).q
        except InputError as exc:
            raise node.error("start", f"a tool position the arm reaches from start.arm_seed ({exc})") from None
    p0_base, _ = robot.frame_pose_in_base(q_own if q_own is not None else q_start)
    demo = DemoSpec(_shape(node, "demo", parts["demo"], p0_base), parts["recorded"])
    then = None
    if "via" in parts:
        then = SequencePart(DemoSpec(_shape(node, "then.demo", parts["then_demo"], parts["via"])), parts["then_dmp"])
    return Primitive(node.string("name", f"primitive{index}"), demo, parts["learn"], parts["dmp"], parts["goals"],
                     q_own, parts.get("via"), then, node.file, node.path)
