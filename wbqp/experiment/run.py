"""One run of an experiment: the controller, the plan, the executor, the seeded simulator and scanner, the loop.

:func:`run_experiment` takes the controller as a name (``baseline``, ``qp``: the robot's default config of that type;
or a controller YAML path; or a shipped config name) or as a resolver object built in Python (a :class:`wbqp.control.interface.Resolver`: ``reset(q0)``,
``solve(ResolverInput) -> ResolverOutput``, ``name``, ``kind``, ``set_scene``); it returns
an :class:`ExperimentRun` (the loop's result, the run-file arrays and the meta data), which reads its metrics,
saves its run file and writes its HTML playback.
"""

from __future__ import annotations

import copy
from dataclasses import dataclass
from pathlib import Path
from typing import Any, NamedTuple

import numpy as np

from wbqp.config import Node, load_yaml
from wbqp.control.loop import LoopResult, run_loop, tick_count
from wbqp.control.registry import build_resolver, controller_path
from wbqp.control.runfile import run_record
from wbqp.experiment.plan import plan
from wbqp.experiment.spec import Experiment
from wbqp.sim.setup import ground_truth, seeded_simulation


class ExperimentRun(NamedTuple):
    """What :func:`run_experiment` returns (unpacks as ``result, arrays, meta``)."""

    result: LoopResult
    #: the run-file arrays (docs/runfile.md), extras included
    arrays: dict[str, np.ndarray]
    #: the run file's ``meta`` (robot, experiment, controller, seed, outcome, ...)
    meta: dict[str, Any]

    @property
    def outcome(self) -> str:
        """"reached", "timeout", "stopped: <reason>" or "stalled: ..."."""
        return self.result.outcome

    def metrics(self) -> dict[str, float]:
        """The run's metrics (:func:`wbqp.experiment.analysis.metrics.run_metrics`: path and goal errors [mm], success,
        clearance, limit violations, base travel share, timing, ...)."""
        from wbqp.experiment.analysis.metrics import run_metrics

        return run_metrics(self.arrays)

    def save(self, path: str | Path) -> Path:
        """Write the run file (``.npz``, docs/runfile.md) atomically; returns its path."""
        from wbqp.control.runfile import save_run

        return save_run(path, self.arrays, self.meta)

    def write_html(self, path: str | Path, **options: Any) -> dict[str, Any]:
        """The offline meshcat playback of this run (:func:`wbqp.viz.write_html`; ``options`` are its keywords)."""
        from wbqp.viz.html import write_html
        from wbqp.viz.playback import load_playback

        return write_html([load_playback({**self.arrays, "meta": self.meta}, name=self.meta["experiment"])], path,
                          **options)


@dataclass(frozen=True)
class ControllerSource:
    """A controller YAML read once (its path and its mapping); :meth:`build` makes a fresh resolver for each run."""

    path: Path
    data: dict[str, Any]

    @classmethod
    def read(cls, exp: Experiment, name: str) -> ControllerSource:
        """The controller ``name`` of experiment ``exp`` (:func:`wbqp.control.registry.controller_path`), read and
        checked."""
        path = controller_path(name, exp.robot.name, exp.controllers, exp.path.parent)
        source = cls(path, load_yaml(path).data)
        source.build(exp.robot)
        return source

    @property
    def type(self) -> str:
        return str(self.data["type"])

    def build(self, robot) -> Any:
        return build_resolver(Node(copy.deepcopy(self.data), self.path), robot)


def run_experiment(exp: Experiment, controller: Any, goal: int = 0, seed: int = 0, primitive: int = 0,
                   backend: str | None = None, controller_type: str | None = None) -> ExperimentRun:
    """One run of goal ``goal`` (0-based) of primitive ``primitive`` (0-based). ``controller``: a registered type
    name (the robot's default config), a controller YAML path, a shipped config name, a :class:`ControllerSource`
    or a resolver object.
    ``seed`` drives the slip and the scanner noise. ``backend`` (``kinematic`` | ``mujoco``) overrides
    ``simulation.backend`` (the CLI's ``--sim``). ``controller_type`` (``baseline`` | ``qp``) picks the executor of
    ``executor.by_controller``; by default the config's ``type:``, or for an object the resolver's ``kind``."""
    robot = exp.robot
    if isinstance(controller, (str, Path)):
        controller = ControllerSource.read(exp, str(controller))
    if isinstance(controller, ControllerSource):
        resolver, kind, config, cfile = controller.build(robot), controller.type, controller.data, str(controller.path)
    else:
        resolver, kind, config, cfile = controller, controller.kind, None, None
    if exp.scene is not None:  # the map, for constraints that use one
        resolver.set_scene(exp.scene, exp.localised_in_scene)
    pl = plan(exp, primitive, goal)
    executor = exp.executor_for(controller_type or kind).build(pl, robot, exp.base)
    sim, scanner = seeded_simulation(robot, exp.simulation, exp.start_of(primitive), exp.scene, seed, backend)
    run = exp.run
    clearance = truth = None
    if exp.scene is not None and exp.scene.primitives():
        if sim.config.backend == "mujoco":
            from wbqp.sim.physics import PhysicsTruth

            clearance = truth = PhysicsTruth(sim.engine, tick_count(run.max_time, sim.config.dt))
        elif scanner is not None:
            clearance = ground_truth(robot, exp.scene)
    localiser = localiser_for(exp, scanner)
    result = run_loop(robot, resolver, executor, sim, scanner, max_time=run.max_time, scan_every=run.scan_every,
                      end_on_stop=run.end_on_stop, clearance=clearance, stall_time=run.stall_time,
                      localiser=localiser)
    arrays = dict(result.arrays)
    if truth is not None:
        arrays.update(truth.arrays())
    arrays, meta = run_record(
        arrays, pl, robot, goal_tolerance=run.goal_tolerance, safety_distance=run.safety_distance,
        outcome=result.outcome, base_locked=exp.base_locked, experiment=exp.name, experiment_file=str(exp.path),
        controller=resolver.name, controller_file=cfile,
        config=config, seed=seed, primitive=exp.primitive(primitive).name,
        primitive_index=primitive, goal_index=goal, trial=seed, scene=_scene_name(exp),
        executor=exp.executor.data, simulation=exp.simulation_data, sim_backend=sim.config.backend,
        **({"localisation": exp.localisation.as_dict()} if localiser is not None else {}))
    return ExperimentRun(result, arrays, meta)


def localiser_for(exp: Experiment, scanner) -> Any:
    """A fresh :class:`~wbqp.scan.localiser.Localiser` of the experiment's ``localisation:`` for the run's
    ``scanner`` (a :class:`~wbqp.sim.scanner.RobotScanner`), or None when it does not localise."""
    if not exp.localisation.enabled or scanner is None:
        return None
    from wbqp.scan.beams import own_intervals

    spec = scanner.scanner.spec
    return exp.localisation.localiser(exp.scene, scanner.scanner.height, scanner.offset, spec.range_min,
                                      spec.range_max, own_intervals(exp.robot))


def run_warnings(exp: Experiment, backend: str | None = None) -> list[str]:
    """What a run of ``exp`` on the simulator ``backend`` (None: the YAML's ``simulation.backend``) does without
    being told, for the command to print: arm joints locked by a velocity limit of 0 in the URDF (no controller
    or simulator moves them), and the MuJoCo backend's generic actuator gains for a robot YAML without a
    ``mujoco:`` section (:meth:`wbqp.robots.spec.PhysicsSpec.defaults_note`)."""
    robot = exp.robot
    out = []
    locked = [n for n, v in zip(robot.arm_joints, robot.v_max[3:]) if v == 0.0]
    if locked:
        out.append(f"robot {robot.name}: {', '.join(locked)} locked (velocity limit 0 in {robot.desc.urdf}): no "
                   f"controller or simulator moves {'them' if len(locked) > 1 else 'it'}")
    note = robot.physics.defaults_note(robot.desc.source) if (backend or exp.simulation.backend) == "mujoco" else None
    return [*out, note] if note else out


def _scene_name(exp: Experiment) -> str | None:
    if exp.scene is None:
        return None
    return str(exp.scene.file) if exp.scene.file is not None else "inline"
