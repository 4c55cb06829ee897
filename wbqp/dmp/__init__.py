"""Dynamic Movement Primitives (SPEC section 2): the thesis's classic form and its extensions.

See docs/dmp.md for the API and the file formats. The names below are imported on first use, so that
``wbqp.dmp.cli`` (and ``wbqp --help``) do not load numpy and scipy.
"""

from __future__ import annotations

from wbqp._lazy import lazy_exports

_EXPORTS = {
    "CouplingTerm": "coupling",
    "DynamicPotentialField": "coupling",
    "Obstacle": "coupling",
    "StaticPotentialField": "coupling",
    "SteeringAngle": "coupling",
    "Demo": "demo",
    "load_demo": "demo",
    "save_demo": "demo",
    "DiscreteDMP": "discrete",
    "Rollout": "discrete",
    "Library": "library",
    "load_primitive": "library",
    "save_primitive": "library",
    "PathErrors": "metrics",
    "path_errors": "metrics",
    "PoseDMP": "quaternion",
    "PoseRollout": "quaternion",
    "QuaternionDMP": "quaternion",
    "QuaternionRollout": "quaternion",
    "RhythmicDMP": "rhythmic",
    "rollout_sequence": "sequence",
}

__all__ = [
    "CouplingTerm",
    "Demo",
    "DiscreteDMP",
    "DynamicPotentialField",
    "Library",
    "Obstacle",
    "PathErrors",
    "PoseDMP",
    "PoseRollout",
    "QuaternionDMP",
    "QuaternionRollout",
    "RhythmicDMP",
    "Rollout",
    "StaticPotentialField",
    "SteeringAngle",
    "load_demo",
    "load_primitive",
    "path_errors",
    "rollout_sequence",
    "save_demo",
    "save_primitive",
]

__getattr__, __dir__ = lazy_exports(globals(), _EXPORTS)
