"""Robot models: the public configuration layout q = [x, y, yaw, arm joints...] over pinocchio.

The names below are imported on first use, so that ``wbqp.robots.cli`` (and ``wbqp --help``) do not load pinocchio.
"""

from __future__ import annotations

from wbqp._lazy import lazy_exports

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

__getattr__, __dir__ = lazy_exports(globals(), _EXPORTS)
