"""Robot models: the public configuration layout q = [x, y, yaw, arm joints...] over pinocchio.

The names below are imported on first use, so that ``wbqp.robots.cli`` (and ``wbqp --help``) do not load pinocchio.
"""

from __future__ import annotations

import importlib
from typing import Any

_EXPORTS = {
    "BUILTIN": "loader",
    "load_robot": "loader",
    "read_description": "loader",
    "robot_yaml_path": "loader",
    "RobotDescription": "model",
    "RobotModel": "model",
    "Footprint": "spec",
    "ScannerSpec": "spec",
}

__all__ = ["BUILTIN", "Footprint", "RobotDescription", "RobotModel", "ScannerSpec", "load_robot",
           "read_description", "robot_yaml_path"]


def __getattr__(name: str) -> Any:
    if name not in _EXPORTS:
        raise AttributeError(f"module 'wbqp.robots' has no attribute {name!r}")
    value = getattr(importlib.import_module(f"wbqp.robots.{_EXPORTS[name]}"), name)
    globals()[name] = value
    return value


def __dir__() -> list[str]:
    return sorted(set(globals()) | set(__all__))
