"""Simulation: scenes, the 2D base laser scanner, the kinematic simulator and ground-truth distances (docs/sim.md).

The names below are imported on first use, so that ``wbqp.sim.cli`` (and ``wbqp --help``) do not load pinocchio
and coal.
"""

from __future__ import annotations

import importlib
from typing import Any

_EXPORTS = {
    "BASE_BAND": "distances",
    "Clearance": "distances",
    "CollisionDistances": "distances",
    "FootprintClearance": "distances",
    "GroupDistance": "distances",
    "RobotScanner": "scanner",
    "Scan": "scanner",
    "Scanner": "scanner",
    "pose_from_transform": "scanner",
    "TABLE_TOP_THICKNESS": "scene",
    "Box": "scene",
    "CrossSection": "scene",
    "Cylinder": "scene",
    "Scene": "scene",
    "Table": "scene",
    "PseudoVelocity": "simulator",
    "SimConfig": "simulator",
    "Simulator": "simulator",
    "Slip": "simulator",
}

__all__ = ["BASE_BAND", "TABLE_TOP_THICKNESS", "Box", "Clearance", "CollisionDistances", "CrossSection", "Cylinder",
           "FootprintClearance", "GroupDistance", "PseudoVelocity", "RobotScanner", "Scan", "Scanner", "Scene",
           "SimConfig", "Simulator", "Slip", "Table", "pose_from_transform"]


def __getattr__(name: str) -> Any:
    if name not in _EXPORTS:
        raise AttributeError(f"module 'wbqp.sim' has no attribute {name!r}")
    value = getattr(importlib.import_module(f"wbqp.sim.{_EXPORTS[name]}"), name)
    globals()[name] = value
    return value


def __dir__() -> list[str]:
    return sorted(set(globals()) | set(__all__))
