"""Shared set-up of the ROS tests: the controller core of an experiment and an in-process lockstep driver."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np

from wbqp.config import Node, load_yaml
from wbqp.control.interface import base_twist_in_world_axes
from wbqp.control.registry import controller_path, load_controller
from wbqp.experiment.plan import plan
from wbqp.experiment.spec import load_experiment
from wbqp.ros.core import ControllerCore
from wbqp.ros.params import ControllerParams, experiment_defaults

EXP = Path(__file__).resolve().parents[2] / "experiments"


def quat(yaw: float) -> tuple[float, float, float, float]:
    return 0.0, 0.0, math.sin(0.5 * yaw), math.cos(0.5 * yaw)


def experiment_params(exp, primitive: int = 0, sync: str = "stamp", controller: str | None = None, **extra) -> dict:
    """The controller parameters that make a goal of ``exp`` the same run as ``wbqp run`` with ``controller`` (its
    type picks the executor section, as ``wbqp run`` does; as a YAML mapping)."""
    ctype = None
    if controller is not None:
        ctype = load_yaml(controller_path(controller, exp.robot.name, exp.controllers, exp.path.parent)).data["type"]
    return {**experiment_defaults(exp, primitive, ctype), "sync": sync, **extra}


def experiment_core(name: str, controller: str, goal: int = 0, record=None, **extra):
    """(experiment, plan of the goal, core) with the experiment's primitive as the library."""
    exp = load_experiment(EXP / name)
    pl = plan(exp, 0, goal)
    params = ControllerParams.from_node(Node(experiment_params(exp, controller=controller, **extra), None, ""))
    cpath = controller_path(controller, exp.robot.name, exp.controllers, exp.path.parent)
    resolver, cnode = load_controller(cpath, exp.robot)
    if exp.scene is not None and hasattr(resolver, "set_scene"):
        resolver.set_scene(exp.scene)
    core = ControllerCore(exp.robot, resolver, params, 1.0 / 0.01, library=pl.dmp, scene=exp.scene, record=record,
                          config=cnode.data)
    return exp, pl, core


def feed(core: ControllerCore, robot, sim, scanner, scan, stamp: int, now: float) -> None:
    """The messages of ``wbqp ros sim`` for the current state, as plain values (float32 scan as in LaserScan)."""
    q, qo = sim.q_true, sim.q_odom
    core.inputs.on_ground_truth(q[0], q[1], quat(q[2]), stamp, now)
    core.inputs.on_odom("odom", qo[0], qo[1], quat(qo[2]), stamp, now)
    if scanner is not None:
        spec = robot.scanner
        scanner.scan(q, out=scan)
        ranges = scan.ranges.astype(np.float32)  # REP 117 as it is: +inf, -inf, NaN
        inc = np.float32((spec.angle_max - spec.angle_min) / (spec.beams - 1))
        core.inputs.on_scan(spec.frame, float(np.float32(spec.angle_min)), float(inc), float(np.float32(spec.range_min)),
                     float(np.float32(spec.range_max)), ranges.tolist(), stamp, now)
    core.inputs.on_joint_state(list(robot.arm_joints), q[3:].tolist(), stamp, now)


def drive(core: ControllerCore, robot, sim, scanner, max_ticks: int) -> int:
    """The lockstep protocol of ``wbqp ros sim --lockstep`` in one process: state k -> core tick -> step.
    Returns the number of ticks until the run ended."""
    scan = scanner.scanner.new_scan() if scanner is not None else None
    qd = np.zeros(robot.nq)
    for k in range(max_ticks):
        stamp = k * 10_000_000
        feed(core, robot, sim, scanner, scan, stamp, 0.0)
        res = core.tick(0.0, stamp)
        core.flush()
        if not res.run_tick:
            return k + 1
        qd[:3] = base_twist_in_world_axes(sim.q_odom, res.v_base)
        qd[3:] = res.arm
        sim.step(qd)
    return max_ticks
