"""The contract of the executors (SPEC 4.3): :class:`Executor` (``reset``, ``command -> Command``), what the closed
loop steps, and :class:`LoadableExecutor`, what an executor that an ``executor:`` section can name declares, as a
task does (wbqp.tasks.base): ``kind`` (the section's ``type``), ``keys`` (the keys its section may hold),
``from_node(node)`` (the section -> the executor's keyword arguments, checked, with their defaults; the errors name
the file and the key) and ``from_plan(plan, robot, base, **kwargs)`` (the executor over a reference,
:class:`wbqp.control.reference.Plan`). Each loadable executor registers by subclassing (:data:`EXECUTOR_TYPES`), so a
new one is one file of this package (imported in ``wbqp/control/executors/__init__.py``) and its test; the
``executor:`` section is parsed by :class:`wbqp.control.executors.spec.ExecutorSpec`.
"""

from __future__ import annotations

import abc
import math
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, ClassVar, Protocol, runtime_checkable

import numpy as np
import pinocchio as pin

from wbqp.control.interface import finite_matrix, finite_vector
from wbqp.jit import kernel

if TYPE_CHECKING:
    from wbqp.config import Node
    from wbqp.control.reference import Plan


@dataclass
class Command:
    """One executor tick: the desired twist, the reference pose it steered to, whether the goal is reached, whether
    it is valid, and the waypoint index (:class:`PathFollower`'s i; -1 for the executors without waypoints)."""

    x_ref: np.ndarray  #: (3,) reference position [m]
    R_ref: np.ndarray  #: (3, 3) reference orientation
    done: bool
    valid: bool = True
    #: (6,) desired tool twist [v; w], world axes [m/s, rad/s]
    twist: np.ndarray = field(default_factory=lambda: np.zeros(6))
    waypoint: int = -1


@runtime_checkable
class Executor(Protocol):
    """A reference follower (SPEC 4.3): the tool pose -> the desired twist, every tick."""

    def reset(self, p0: np.ndarray, R0: np.ndarray) -> None:
        """Start a run from the tool pose (p0 (3,) [m], R0 (3, 3)), world frame."""

    def command(self, t: float, p: np.ndarray, R: np.ndarray) -> Command:
        """The command at time t [s] for the believed tool pose (p, R). Never raises for finite inputs; a
        non-finite reference or pose gives ``valid = False`` and a zero twist. The returned arrays are reused."""


def orientation_error(R_ref: np.ndarray, R: np.ndarray) -> np.ndarray:
    """e_R = log(R_ref R^T) (3,) [rad], world axes: the rotation vector taking R to R_ref."""
    return pin.log3(R_ref @ R.T)


def cap_speed(v: np.ndarray, cap: float) -> None:
    """Scale v in place so that |v| <= cap (cap <= 0: no cap)."""
    n = math.sqrt(float(v @ v))
    if cap > 0.0 and n > cap:
        v *= cap / n


def finish_command(cmd: Command, p: np.ndarray, R: np.ndarray) -> Command:
    """``cmd`` as it is, or with a zero twist, ``valid = False`` and ``done = False`` when its twist, its reference
    or the pose (p, R) is not finite."""
    twist = cmd.twist
    if not all_finite(twist, cmd.x_ref, p, R):
        twist[:] = 0.0
        cmd.valid = False
        cmd.done = False
    return cmd


@kernel
def all_finite(twist: np.ndarray, x_ref: np.ndarray, p: np.ndarray, R: np.ndarray) -> bool:
    """Whether every entry of the twist (6,), the reference (3,), the position (3,) and the rotation (3, 3) is
    finite (:func:`finish_command`'s test, one call)."""
    return finite_vector(twist) and finite_vector(x_ref) and finite_vector(p) and finite_matrix(R)


def common_params(node: Node, speed_cap: float) -> dict[str, float]:
    """The keys of every executor section: ``goal_tolerance`` [m], ``k_rot`` [1/s] and ``speed_cap`` [m/s] (its
    default ``speed_cap``; 0: no cap)."""
    return {"goal_tolerance": node.number("goal_tolerance", 0.001, quantity="length"),
            "k_rot": node.number("k_rot", 1.0, quantity="gain"),
            "speed_cap": node.number("speed_cap", speed_cap, quantity="speed")}


#: ``type`` of an executor section -> its class (filled by subclassing :class:`LoadableExecutor`, in the order the
#: classes are imported: the order an unknown ``type``'s error lists them)
EXECUTOR_TYPES: dict[str, type[LoadableExecutor]] = {}


class LoadableExecutor(abc.ABC):
    """An executor an ``executor:`` section can name (module docstring). ``kind``: the section's ``type`` (None: not
    loadable, e.g. a subclass for a test); ``needs_dmp``: it steps the plan's DMP (learned primitives only)."""

    kind: ClassVar[str | None] = None
    #: the keys its section may hold (checked by ExecutorSpec.from_node before :meth:`from_node`)
    keys: ClassVar[tuple[str, ...]] = ()
    needs_dmp: ClassVar[bool] = False

    def __init_subclass__(cls, **kw):
        super().__init_subclass__(**kw)
        if cls.__dict__.get("kind"):
            EXECUTOR_TYPES[cls.kind] = cls

    @classmethod
    @abc.abstractmethod
    def from_node(cls, node: Node) -> dict[str, float]:
        """The keyword arguments of a section of this type (its keys checked), every default filled in."""

    @classmethod
    @abc.abstractmethod
    def from_plan(cls, pl: Plan, robot, base: np.ndarray, **params: float) -> Executor:
        """The executor over the plan ``pl`` (world frame) with the keyword arguments ``params``; ``base`` (x, y, yaw)
        is the base pose whose ``base_link`` the plan's DMP works in."""

    @abc.abstractmethod
    def reset(self, p0: np.ndarray, R0: np.ndarray) -> None:
        """:meth:`Executor.reset`."""

    @abc.abstractmethod
    def command(self, t: float, p: np.ndarray, R: np.ndarray) -> Command:
        """:meth:`Executor.command`."""
