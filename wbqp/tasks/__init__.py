"""Tasks and constraints of the task-priority QP (SPEC 5), one concept per file.

Tasks (``objective(ctx) -> Objective(A, b)``, cost ||A qd - b||^2): :class:`FrameTask`, :class:`PostureTask`,
:class:`BaseRegularizationTask`, :class:`ManipulabilityTask`, :class:`BaseOrientationTask`.
Bound constraints (``bounds(ctx) -> Bounds``): :class:`JointVelocityLimit`, :class:`JointPositionLimit`,
:class:`AccelerationLimit`. Row constraints (``inequality(ctx) -> Inequality``, G qd <= h):
:class:`BaseVelocityLimit`, :class:`BaseObstacleDamper`, :class:`ArmObstacleDamper` (over a known scene:
``set_scene``).
"""

from wbqp.tasks.acceleration_limit import AccelerationLimit
from wbqp.tasks.arm_obstacle_damper import ArmObstacleDamper
from wbqp.tasks.base import Bounds, Inequality, Objective, TickContext
from wbqp.tasks.base_obstacle_damper import BaseObstacleDamper
from wbqp.tasks.base_orientation_task import BaseOrientationTask
from wbqp.tasks.base_regularization_task import BaseRegularizationTask
from wbqp.tasks.frame_task import FrameTask
from wbqp.tasks.joint_position_limit import JointPositionLimit
from wbqp.tasks.manipulability_task import ManipulabilityTask
from wbqp.tasks.posture_task import PostureTask
from wbqp.tasks.velocity_limit import BaseVelocityLimit, JointVelocityLimit

__all__ = [
    "AccelerationLimit", "ArmObstacleDamper", "BaseObstacleDamper", "BaseOrientationTask", "BaseRegularizationTask", "BaseVelocityLimit",
    "Bounds", "FrameTask", "Inequality", "JointPositionLimit", "JointVelocityLimit", "ManipulabilityTask",
    "Objective", "PostureTask", "TickContext",
]
