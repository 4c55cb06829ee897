"""The thesis's baseline resolver (SPEC 4.1, 4.2): :class:`BaselineResolver` = the linear split
(:mod:`~wbqp.control.baseline.split`) + WDLS for the arm (:mod:`~wbqp.control.baseline.wdls`), YAML construction."""

from wbqp.control.baseline.resolver import BaselineResolver, baseline_from_node
from wbqp.control.baseline.split import SplitParams, front_distance, split_velocity
from wbqp.control.baseline.wdls import DAMPING_MODES, WDLSSolver, wdls

__all__ = ["DAMPING_MODES", "BaselineResolver", "SplitParams", "WDLSSolver", "baseline_from_node", "front_distance",
           "split_velocity", "wdls"]
