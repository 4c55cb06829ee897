"""Dynamic Movement Primitives (SPEC section 2): the thesis's classic form and its extensions."""

from wbqp.dmp.coupling import (
    CouplingTerm,
    DynamicPotentialField,
    Obstacle,
    StaticPotentialField,
    SteeringAngle,
)
from wbqp.dmp.discrete import DiscreteDMP, Rollout

__all__ = [
    "CouplingTerm",
    "DiscreteDMP",
    "DynamicPotentialField",
    "Obstacle",
    "Rollout",
    "StaticPotentialField",
    "SteeringAngle",
]
