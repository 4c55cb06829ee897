"""The scan-fault policy of the QP resolver comes from its terms (``Term.scan_use``, ``Term.scan_reach``: the task
contract of wbqp/tasks/base.py), not from a concrete damper type: any row constraint that declares a
:class:`ScanUse` gets the scan monitored and its columns held on a fault; the base damper declares the base's."""

from __future__ import annotations

import numpy as np
import pytest

from wbqp.control.interface import ResolverInput, Status
from wbqp.control.qp.resolver import QPResolver
from wbqp.control.safety import CommandTracking
from wbqp.robots import load_robot
from wbqp.scan.monitor import SCAN_STALE
from wbqp.tasks import ArmObstacleDamper, BaseObstacleDamper
from wbqp.tasks.base import Inequality, RowConstraint, ScanUse, TickContext, variable_columns


@pytest.fixture(scope="module")
def youbot():
    return load_robot("youbot")


class _Watcher(RowConstraint):
    """No rows; reads the scan and asks for joint column 3 held on a fault (``use`` None: asks nothing)."""

    name = "watcher"

    def __init__(self, n: int, use: ScanUse | None):
        self._G, self._h, self._use = np.zeros((0, n)), np.zeros(0), use

    def inequality(self, ctx: TickContext) -> Inequality:
        return Inequality(self._G, self._h)

    def scan_use(self) -> ScanUse | None:
        return self._use


def _ticks(robot, row):
    """Two ticks of a resolver tracking qd = 0.1 everywhere: a fresh open-space scan, then a stale one."""
    cols = variable_columns(robot.nv, False)
    task = CommandTracking(robot.nv, cols)
    task.set(np.full(robot.nv, 0.1))
    resolver = QPResolver(robot, [task], [], [row])
    resolver.reset(robot.neutral())
    q = robot.neutral()
    x, R = robot.frame_pose(q)
    out = []
    for t, stamp in ((0.0, 0.0), (1.0, 0.0)):
        inp = ResolverInput(t, 0.01, q, np.zeros(robot.nv), np.zeros(6), x, R,
                            scan_angles=robot.scanner.angles(), scan_ranges=np.full(robot.scanner.beams, np.inf),
                            scan_time=stamp)
        out.append(resolver.solve(inp))
    return out


def test_a_term_that_declares_a_scan_use_gets_the_scan_monitored_and_its_columns_held(youbot):
    n = youbot.nv
    fresh, stale = _ticks(youbot, _Watcher(n, ScanUse(0.2, 0.95, slice(3, 4), "joint held")))
    assert fresh.status == Status.OK and fresh.qd == pytest.approx(np.full(n, 0.1), abs=1e-4)
    assert stale.status == Status.DEGRADED and stale.reason.startswith(f"{SCAN_STALE}: joint held")
    assert stale.qd[3] == 0.0 and np.delete(stale.qd, 3) == pytest.approx(np.full(n - 1, 0.1), abs=1e-4)
    fresh, stale = _ticks(youbot, _Watcher(n, None))  # no term asks: no monitor, a stale scan is no fault
    assert stale.status == Status.OK and stale.qd == pytest.approx(np.full(n, 0.1), abs=1e-4)


def test_the_base_damper_declares_the_base_held_or_its_memory(youbot):
    cols = variable_columns(youbot.nv, False)
    stop = BaseObstacleDamper(youbot, cols, max_scan_age=0.3, max_invalid=0.5).scan_use()
    assert stop == ScanUse(0.3, 0.5, slice(0, 3), "base stopped")
    memory = BaseObstacleDamper(youbot, cols, on_scan_fault="memory").scan_use()
    assert memory == ScanUse(0.2, 0.95, None, "base on the remembered obstacles")


def test_the_context_reach_is_the_farthest_reader_of_the_scan_points(youbot):
    cols = variable_columns(youbot.nv, False)
    base = BaseObstacleDamper(youbot, cols)
    scene_arm = ArmObstacleDamper(youbot, cols, source="scene")
    scan_arm = ArmObstacleDamper(youbot, cols, source="scan", d_i=0.2)
    assert base.scan_reach == scene_arm.scan_reach == 0.0
    assert scan_arm.scan_reach == pytest.approx(scan_arm.horizon() + 0.2 + 0.005)
    assert TickContext(youbot, None, [base, scene_arm]).scan_reach == 0.0
    assert TickContext(youbot, None, [base, scan_arm, scene_arm]).scan_reach == scan_arm.scan_reach
