"""An ``executor:`` section (an experiment's, the ROS controller's parameters), parsed by the executor it names:
:class:`ExecutorSpec` asks :data:`~wbqp.control.executors.base.EXECUTOR_TYPES` for the ``type``'s class, checks the
section's keys against its ``keys`` and keeps the keyword arguments its ``from_node`` returns; :meth:`ExecutorSpec.build`
makes the executor over a plan with its ``from_plan``.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING, Any

from wbqp.config import Node
from wbqp.control.executors.base import EXECUTOR_TYPES, Executor
from wbqp.errors import ConfigError

if TYPE_CHECKING:
    import numpy as np

    from wbqp.control.reference import Plan

#: the executor of a section that names none (``type`` absent)
DEFAULT_EXECUTOR = "path_progress"


@dataclass(frozen=True)
class ExecutorSpec:
    """An ``executor:`` section: the executor type and its keyword arguments, checked at load; :meth:`build` makes
    the executor over a plan. ``data`` is the section as written (run-file ``meta.executor``)."""

    kind: str = "path_progress"
    params: tuple[tuple[str, float], ...] = ()
    data: dict[str, Any] = field(default_factory=lambda: {"type": "path_progress"}, compare=False, repr=False)
    file: Path | None = field(default=None, compare=False, repr=False)
    key: str = field(default="executor", compare=False, repr=False)

    @classmethod
    def from_node(cls, ex: Node, extra_keys: Sequence[str] = ()) -> ExecutorSpec:
        """Check an ``executor:`` section (``extra_keys``: the keys its owner reads itself, the experiment's
        ``by_controller``). Without a ``type`` it is :data:`DEFAULT_EXECUTOR` (issue 27: the thesis's
        ``path_follower`` holds still behind a waypoint it cannot reach exactly; the thesis experiments name it)."""
        kind = ex.string("type", DEFAULT_EXECUTOR, choices=tuple(EXECUTOR_TYPES))
        executor = EXECUTOR_TYPES[kind]
        ex.check_keys([*executor.keys, *extra_keys])
        return cls(kind, tuple(executor.from_node(ex).items()), ex.data, ex.file, ex.path or "executor")

    @classmethod
    def from_dict(cls, data: dict[str, Any], file: str | Path | None = None, key: str = "executor") -> ExecutorSpec:
        """:meth:`from_node` for a plain mapping (``{"type": "time_tracker", "K": 5.0}``)."""
        return cls.from_node(Node(dict(data), file, key))

    @property
    def needs_dmp(self) -> bool:
        """The executor steps the plan's DMP: it needs a learned primitive."""
        return EXECUTOR_TYPES[self.kind].needs_dmp

    def kwargs(self) -> dict[str, float]:
        """The executor's keyword arguments."""
        return dict(self.params)

    def build(self, pl: Plan, robot, base: np.ndarray) -> Executor:
        """The executor over the plan ``pl`` (world frame); ``base`` (x, y, yaw) is the base pose whose ``base_link``
        the plan's DMP works in (used by ``online_dmp``)."""
        if self.needs_dmp and pl.dmp is None:
            raise ConfigError(self.file, f"{self.key}.type", f"{self.kind} needs a learned primitive (learn: true)")
        return EXECUTOR_TYPES[self.kind].from_plan(pl, robot, base, **self.kwargs())
