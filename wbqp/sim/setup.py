"""The simulator of a run and its ground truth: :func:`seeded_simulation` (the kinematic or MuJoCo simulator and the
robot's scanner, seeded as every run is) and :func:`ground_truth` (the true clearances per tick). Used by
``wbqp run`` / ``wbqp compare`` (:mod:`wbqp.experiment.run`), the benchmarks' recorded states and the ROS nodes.
"""

from __future__ import annotations

import dataclasses

import numpy as np

from wbqp.errors import InputError


def seeded_simulation(robot, sim_cfg, q0: np.ndarray, scene, seed: int, backend: str | None = None):
    """The simulator of a :class:`~wbqp.sim.simulator.SimConfig` starting at ``q0`` and the robot's scanner over
    ``scene`` (None: an empty one), both seeded from ``seed`` as every run does (slip and scanner noise from one
    SeedSequence). ``backend`` (``kinematic`` | ``mujoco``) overrides the config's ``backend``.
    Returns (Simulator or PhysicsSimulator, RobotScanner or None when the robot has no scanner)."""
    from wbqp.sim.scanner import RobotScanner
    from wbqp.sim.simulator import BACKENDS, Simulator
    from wbqp.world.scene import Scene

    if backend is not None and backend not in BACKENDS:
        raise InputError(f"--sim: expected one of {', '.join(BACKENDS)}, got {backend!r}")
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
        spec = robot.scanner
        if sim_cfg.laser is not None:  # simulation.laser: the experiment's laser noise and dropout
            spec = dataclasses.replace(spec, noise=sim_cfg.laser[0], dropout=sim_cfg.laser[1])
        scanner = RobotScanner(robot, scene if scene is not None else Scene(), seed=int(seeds[1]), spec=spec)
        if sim_cfg.backend == "mujoco":
            from wbqp.sim.physics import PhysicsScanner

            inner = scanner.scanner
            scanner.scanner = PhysicsScanner(sim.engine, inner.spec, inner.height, rng=inner.rng)
    return sim, scanner


def ground_truth(robot, scene):
    """Ground truth per tick: (base clearance [m], arm-links clearance [m]),
    :func:`wbqp.sim.distances.ground_truth_clearance` (every link at any height)."""
    from wbqp.sim.distances import ground_truth_clearance

    return ground_truth_clearance(robot, scene)
