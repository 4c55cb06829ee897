"""A controller-agnostic safety filter (issue 18): any resolver's command projected onto the hard safety rows.

The thesis's baseline (split + WDLS) has no arm constraint, and giving it one would stop it being the thesis's
controller. A robot that runs it still needs the arm kept out of what the laser sees, so the filter wraps the
resolver (``inner``) and, per tick, replaces its command qd_cmd by the closest command that meets the hard
constraints::

    min_qd ||qd - qd_cmd||^2   s.t.  joint velocity and position limits, base velocity rows (base axes),
                                     base-obstacle dampers, arm-obstacle dampers

The constraints are the QP's own (:mod:`wbqp.tasks`), parsed from the same format as a QP config's
``constraints:`` section (:func:`wbqp.control.qp.config.constraint_parts`), and the projection is solved by the
QP resolver itself (:class:`~wbqp.control.qp.resolver.QPResolver` with the one task ||qd - qd_cmd||^2 and no
damping, DAQP): its scan-health check (a missing, stale or invalid scan holds the base), its slack fallback (rows
that cannot all be met, e.g. a link starting inside d_s, relaxed by the smallest slack, never past d = 0 for an
obstacle row) and its STOPPED when none of that gives a feasible point are the filter's.

Status: the inner resolver's status and reason when the filter changed its command by at most ``tolerance``
(max-norm over the joints [m/s, rad/s]); DEGRADED with "safety filter: command projected" (and the projection's
own reasons: which constraint kind was active, a scan fault, a relaxation) when it changed it by more; zero
command and STOPPED ("safety filter: ...") when the projection fails, or when anything raises. An inner STOPPED
with a zero command is passed on as it is (standing still is what the inner resolver decided; the dampers would
otherwise move a robot that starts inside d_s). Diagnostics: ``info["filter_change"]`` (the max-norm change),
``info["filter_d_obs"]`` / ``info["filter_d_arm"]`` (the smallest base / arm obstacle distance of the filter's rows).

Controller YAML: an optional section of any controller config (off when absent; the shipped baselines have none)::

    safety_filter:
      tolerance: 1.0e-6        # [m/s, rad/s] a larger change is reported (DEGRADED)
      constraints:             # a QP config's constraints section (docs/qp.md): velocity, joint_position,
        base_obstacles: {...}  # acceleration, base_obstacles, arm_obstacles; velocity and joint_position are on
        arm_obstacles: {...}   # by default as in a QP config

``wbqp/control/data/baseline_youbot_safe.yaml`` is the shipped example (the fault-injection suite's baseline).
"""

from __future__ import annotations

import numpy as np

from wbqp.config import Node
from wbqp.control.interface import TWIST_CLAMPED, Resolver, ResolverInput, ResolverOutput, Status
from wbqp.tasks.base import Objective, Task, TickContext, variable_columns

#: the controller-YAML key of the filter's section
SECTION = "safety_filter"
#: the status reason of a command the filter changed
PROJECTED = "safety filter: command projected"


class CommandTracking(Task):
    """The filter's one task: ||qd - qd_cmd||^2 over the variables (A = I, b = qd_cmd[cols]; set with :meth:`set`).
    Not a YAML type (no ``kind``)."""

    name = "command"
    priority = 0
    joint_rows = True

    def __init__(self, nv: int, cols: slice):
        n = len(range(*cols.indices(nv)))
        self.cols = cols
        self._A = np.eye(n)
        self._b = np.zeros(n)

    def set(self, qd_cmd: np.ndarray) -> None:
        self._b[:] = qd_cmd[self.cols]

    def objective(self, ctx: TickContext) -> Objective:
        return Objective(self._A, self._b)


class SafetyFilter(Resolver):
    """``inner``'s command projected onto the hard rows ``bounds`` and ``rows`` (module docstring); a
    :class:`~wbqp.control.interface.Resolver` of ``inner``'s ``kind``."""

    def __init__(self, inner: Resolver, robot, bounds: list, rows: list, *, base_locked: bool = False,
                 tolerance: float = 1e-6, backend=None, name: str | None = None):
        from wbqp.control.qp.resolver import QPResolver

        self.inner, self.robot = inner, robot
        self.name = name if name is not None else inner.name
        self.kind = inner.kind
        self.tolerance = float(tolerance)
        locked = base_locked or robot.base_locked
        self._task = CommandTracking(robot.nv, variable_columns(robot.nv, locked))
        self.projection = QPResolver(robot, [self._task], bounds, rows, damping=0.0, base_locked=locked,
                                     backend=backend, name=f"{self.name}/safety_filter")
        self._zero = np.zeros(robot.nv)

    def reset(self, q0: np.ndarray) -> None:
        self.inner.reset(q0)
        self.projection.reset(q0)

    def set_scene(self, scene, localised: bool = False) -> None:
        """The known map, for the inner resolver (when it uses one) and the filter's arm rows (``source`` scene or
        both, or scan when the robot localises in it)."""
        self.inner.set_scene(scene, localised)
        self.projection.set_scene(scene, localised)

    def solve(self, inp: ResolverInput) -> ResolverOutput:
        """One tick: the inner command, then its projection (module docstring). Never raises."""
        try:
            out = self.inner.solve(inp)
        except Exception as exc:  # noqa: BLE001 - the loop never raises: reported as a status
            return ResolverOutput(self._zero.copy(), Status.STOPPED, f"resolver error: {type(exc).__name__}: {exc}")
        try:
            return self._project(inp, out)
        except Exception as exc:  # noqa: BLE001
            return ResolverOutput(self._zero.copy(), Status.STOPPED,
                                  f"safety filter error: {type(exc).__name__}: {exc}", dict(out.info))

    def _project(self, inp: ResolverInput, out: ResolverOutput) -> ResolverOutput:
        qd = out.qd
        if out.status == Status.STOPPED and not np.any(qd):
            return out
        info = dict(out.info)
        if qd.shape != inp.q.shape or not np.all(np.isfinite(qd)):
            return ResolverOutput(self._zero.copy(), Status.STOPPED, "safety filter: inner command not finite", info)
        self._task.set(qd)
        p = self.projection.solve(inp)
        for key in ("d_obs", "d_arm"):
            if key in p.info:
                info[f"filter_{key}"] = p.info[key]
        why = "; ".join(r for r in p.reason.split("; ") if r and r != TWIST_CLAMPED)
        if p.status == Status.STOPPED or not np.all(np.isfinite(p.qd)):
            return ResolverOutput(self._zero.copy(), Status.STOPPED, f"safety filter: {why or 'projection failed'}",
                                  info)
        change = float(np.abs(p.qd - qd).max(initial=0.0))
        info["filter_change"] = change
        if not change > self.tolerance:
            return ResolverOutput(p.qd, out.status, out.reason, info)
        reason = f"{PROJECTED} ({why})" if why else PROJECTED
        return ResolverOutput(p.qd, Status.DEGRADED, f"{out.reason}; {reason}" if out.reason else reason, info)


def wrap_from_node(inner: Resolver, node: Node, robot) -> Resolver:
    """``inner`` wrapped by the filter of the controller YAML ``node``'s ``safety_filter`` section, or ``inner``
    itself without one (module docstring)."""
    if SECTION not in node:
        return inner
    from wbqp.control.qp.config import constraint_parts

    sf = node.child(SECTION)
    sf.check_keys(("tolerance", "constraints"))
    locked = inner.base_locked
    parts = constraint_parts(sf, robot, "locked" if locked else "free")
    tolerance = sf.number("tolerance", 1e-6, quantity="joint_speed")
    return SafetyFilter(inner, robot, parts.bounds, parts.rows, base_locked=parts.base_locked,
                        tolerance=tolerance)
