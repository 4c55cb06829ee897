"""Simulation: the 2D base laser scanner, the kinematic simulator and ground-truth distances (docs/sim.md).

The names below are imported on first use, so that ``wbqp.sim.cli`` (and ``wbqp --help``) do not load pinocchio
and coal.
"""

from __future__ import annotations

from wbqp._lazy import lazy_exports

_EXPORTS = {
    "BASE_BAND": "distances",
    "Clearance": "distances",
    "CollisionDistances": "distances",
    "FootprintClearance": "distances",
    "GroupDistance": "distances",
    "ground_truth_clearance": "distances",
    "RobotScanner": "scanner",
    "Scan": "scanner",
    "Scanner": "scanner",
    "PseudoVelocity": "simulator",
    "SimConfig": "simulator",
    "Simulator": "simulator",
    "Slip": "simulator",
}

__all__ = ["BASE_BAND", "Clearance", "CollisionDistances", "FootprintClearance", "GroupDistance", "PseudoVelocity",
           "RobotScanner", "Scan", "Scanner", "SimConfig", "Simulator", "Slip", "ground_truth_clearance"]

__getattr__, __dir__ = lazy_exports(globals(), _EXPORTS)
