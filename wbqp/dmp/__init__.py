"""Dynamic Movement Primitives (SPEC section 2): the thesis's classic form and its extensions.

See docs/dmp.md for the API and the file formats.
"""

from wbqp.dmp.coupling import (
    CouplingTerm,
    DynamicPotentialField,
    Obstacle,
    StaticPotentialField,
    SteeringAngle,
)
from wbqp.dmp.demo import Demo, load_demo, save_demo
from wbqp.dmp.discrete import DiscreteDMP, Rollout
from wbqp.dmp.library import Library, load_primitive, save_primitive
from wbqp.dmp.metrics import PathErrors, path_errors
from wbqp.dmp.quaternion import PoseDMP, PoseRollout, QuaternionDMP, QuaternionRollout
from wbqp.dmp.rhythmic import RhythmicDMP
from wbqp.dmp.sequence import rollout_sequence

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
