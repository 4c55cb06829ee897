"""QPResolver: the task-priority QP of SPEC 5 behind the shared resolver interface.

Per tick: ``robot.update(q)``; level 1 (the tasks of the smallest priority number) is assembled into preallocated
buffers (:mod:`wbqp.control.qp.problem`) with every hard constraint: bounds intersected by precedence (the order of
``bounds``: velocity limits, then position limits, then acceleration limits), rows stacked (base velocity in base
axes, base-obstacle dampers) and padded to a fixed count so the DAQP workspace is reused. Lower levels follow
(:mod:`wbqp.control.qp.hierarchy`).

Fallbacks, so that nothing escapes (docs/qp.md):
1. bounds that do not meet (a joint outside its limits beyond what its velocity limit can undo in one tick, an
   acceleration limit against a position limit) collapse onto the earlier constraint's nearer end -> DEGRADED;
2. an infeasible level 1 (start inside the safety distance, dampers pushing from both sides): the rows are relaxed
   by the smallest slack s >= 0 that makes them feasible (a first QP over (x, s)), then level 1 is solved with the
   rows G x <= h + s; the relaxed rows are kept for the lower levels -> DEGRADED, info ``slack`` = max s;
3. if that fails too (numerical failure), or anything raises, the command is zero -> STOPPED.
"""

from __future__ import annotations

import math

import numpy as np

from wbqp.control.interface import ResolverInput, ResolverOutput, Status
from wbqp.control.qp.hierarchy import solve_lower_levels
from wbqp.control.qp.problem import QPData, accumulate_cost, intersect_bounds
from wbqp.errors import InputError
from wbqp.tasks.base import TickContext, variable_columns


class QPResolver:
    """Weighted, lexicographic QP resolver (module docstring).

    Args:
        robot: the RobotModel.
        tasks: objects with ``name``, ``priority`` and ``objective(ctx)``; level order = sorted priorities.
        bounds: bound constraints in precedence order (``bounds(ctx)``).
        rows: row constraints (``inequality(ctx)``, ``max_rows``).
        damping: lambda (>= 0) of lambda^2 ||Wr qd||^2.
        Wr: (n, n) regularisation weight over the variables (n = nv, or n_arm with the base locked); Wq^-1 for the
            WDLS's joint weight Wq. Default identity.
        base_locked: the base is not a variable (its command is 0).
        backend: a backend object (``solve(QPData) -> (x, ok)``), default :class:`DaqpDirect`.
        slack_eps: the small regularisation of x in the relaxation QP of fallback 2.
        active_tol: a bound or row within this of its limit counts as active (status DEGRADED).
    """

    name = "qp"

    def __init__(self, robot, tasks: list, bounds: list, rows: list, *, damping: float = 1e-3,
                 Wr: np.ndarray | None = None, base_locked: bool = False, backend=None,
                 slack_eps: float = 1e-6, active_tol: float = 1e-7, name: str = "qp"):
        from wbqp.control.qp.backends import DaqpDirect

        self.robot, self.name = robot, name
        self.base_locked = base_locked or robot.base_locked
        self.cols = variable_columns(robot.nv, self.base_locked)
        n = self.n = len(range(*self.cols.indices(robot.nv)))
        if not tasks:
            raise InputError("QP resolver: at least one task is needed")
        if damping < 0:
            raise InputError(f"QP resolver: damping must be >= 0, got {damping}")
        Wr = np.eye(n) if Wr is None else np.asarray(Wr, dtype=float)
        if Wr.shape != (n, n):
            raise InputError(f"QP resolver: Wr must be {n} x {n}, got {Wr.shape}")
        self.damping = float(damping)
        self.reg = self.damping ** 2 * (Wr.T @ Wr)
        prios = sorted({t.priority for t in tasks})
        self.levels = [[t for t in tasks if t.priority == p] for p in prios]
        self.tasks, self.bounds, self.rows = list(tasks), list(bounds), list(rows)
        self.backend = backend if backend is not None else DaqpDirect()
        self.slack_eps = float(slack_eps)
        self.active_tol = float(active_tol)
        m = self.m = sum(int(r.max_rows) for r in self.rows)
        self._H = np.zeros((n, n))
        self._f = np.zeros(n)
        self._tmp = np.zeros((n, n))
        lower, upper = np.full(n + m, -np.inf), np.full(n + m, np.inf)  # [bounds; rows], as DAQP takes them
        self._lb, self._cl = lower[:n], lower[n:]
        self._ub, self._cu = upper[:n], upper[n:]
        self._C = np.zeros((m, n))
        self._soft = np.zeros(m, bool)  # rows the infeasibility fallback may relax (obstacle dampers only)
        self._qp = QPData(self._H, self._f, self._lb, self._ub, self._C, self._cl, self._cu, stacked=(lower, upper))
        self._k_prev = m
        self._ctx = TickContext(robot, np.zeros(robot.nq), 0.01, None)  # type: ignore[arg-type]
        self._full = n == robot.nv
        self.last_qp: QPData | None = None
        self.last_x = np.zeros(n)

    def reset(self, q0: np.ndarray) -> None:
        """Forget the backend's warm start."""
        reset = getattr(self.backend, "reset", None)
        if reset is not None:
            reset()
        for c in self.rows:
            if hasattr(c, "reset"):
                c.reset()
        self.last_x[:] = 0.0

    # ----------------------------------------------------------------------------------------------- tick
    def build(self, inp: ResolverInput) -> tuple[QPData, list, bool, int]:
        """Assemble level 1: returns (qp, level-1 objectives, bounds conflict, number of real rows)."""
        robot, ctx = self.robot, self._ctx
        robot.update(inp.q)
        ctx.q, ctx.dt, ctx.inp = inp.q, inp.dt, inp
        H, f = self._H, self._f
        objs = [t.objective(ctx) for t in self.levels[0]]
        if len(objs) == 1:  # H = A^T A + reg, f = -A^T b, written in place
            A, b = objs[0]
            np.matmul(A.T, A, out=H)
            H += self.reg
            np.matmul(A.T, b, out=f)
            np.negative(f, out=f)
        else:
            np.copyto(H, self.reg)
            f.fill(0.0)
            accumulate_cost(objs, H, f, self._tmp)
        lb, ub = self._lb, self._ub
        conflict = False
        if self.bounds:
            lo, hi = self.bounds[0].bounds(ctx)  # the first bound as it is, the others by precedence
            np.copyto(lb, lo)
            np.copyto(ub, hi)
            for bc in self.bounds[1:]:
                lo, hi = bc.bounds(ctx)
                conflict |= intersect_bounds(lb, ub, lo, hi)
        else:
            lb.fill(-np.inf)
            ub.fill(np.inf)
        k = 0
        C, cu = self._C, self._cu
        for rc in self.rows:
            G, h = rc.inequality(ctx)
            r = h.shape[0]
            C[k:k + r] = G
            cu[k:k + r] = h
            self._soft[k:k + r] = getattr(rc, "relaxable", False)
            k += r
        if k < self._k_prev:  # rows beyond the real ones: 0 x <= inf (cleared only where last tick wrote)
            C[k:self._k_prev] = 0.0
            cu[k:self._k_prev] = np.inf
        self._k_prev = k
        return self._qp, objs, conflict, k

    def solve(self, inp: ResolverInput) -> ResolverOutput:
        qp, objs, conflict, k = self.build(inp)
        self.last_qp = qp
        info: dict[str, float] = {"rows": float(k)}
        x, ok = self.backend.solve(qp)
        hard = qp
        reasons = ""
        if not ok:
            x, s, ok = self._solve_with_slack(qp, k)
            if not ok:
                return ResolverOutput(np.zeros(self.robot.nv), Status.STOPPED, "qp infeasible, slack fallback failed", info)
            info["slack"] = float(s.max(initial=0.0))
            reasons = f"constraints relaxed by slack {info['slack']:.3g}"
            hard = QPData(qp.H, qp.f, qp.lb, qp.ub, qp.C, qp.cl, qp.cu.copy())
            hard.cu[:k] += s + 1e-9
        if len(self.levels) > 1:
            first = np.vstack([A for A, _ in objs])
            lower = []
            ctx = self._ctx
            for level in self.levels[1:]:
                lobjs = [t.objective(ctx) for t in level]
                lower.append((np.vstack([A for A, _ in lobjs]), np.concatenate([b for _, b in lobjs])))
            x, failed = solve_lower_levels(x, first, lower, self.reg, hard, self.backend)
            if failed:
                reasons = _join(reasons, f"{failed} lower level(s) failed, higher solution kept")
        if not math.isfinite(float(x.sum())):
            return ResolverOutput(np.zeros(self.robot.nv), Status.STOPPED, "non-finite QP solution", info)
        if conflict:
            reasons = _join(reasons, "limits conflict (joint outside its limits or acceleration limit)")
        np.maximum(x, hard.lb, out=x)  # clipped into the bounds: the lower levels' 1e-9 margins never leave a bound
        np.minimum(x, hard.ub, out=x)
        active = self._active(hard, x, k)
        if active:
            reasons = _join(reasons, f"{active} active")
        if self._full:
            qd = x.copy()
        else:
            qd = np.zeros(self.robot.nv)
            qd[self.cols] = x
        self.last_x[:] = x
        for r in self.rows:
            d_min = getattr(r, "d_min", math.inf)
            if math.isfinite(d_min):
                info["d_obs"] = min(d_min, info.get("d_obs", math.inf))
        return ResolverOutput(qd, Status.DEGRADED if reasons else Status.OK, reasons, info)

    # ------------------------------------------------------------------------------------------- helpers
    def _active(self, qp: QPData, x: np.ndarray, k: int) -> str:
        """"bound", "row", "bound and row" or "" (a bound or one of the k real rows within ``active_tol``)."""
        tol = self.active_tol
        bound = float(np.subtract(x, qp.lb).min()) <= tol or float(np.subtract(qp.ub, x).min()) <= tol
        row = k > 0 and float(np.subtract(qp.cu[:k], qp.C[:k] @ x).min()) <= tol
        if bound and row:
            return "bound and row"
        return "bound" if bound else ("row" if row else "")

    def _solve_with_slack(self, qp: QPData, k: int) -> tuple[np.ndarray, np.ndarray, bool]:
        """Fallback 2 in two well-conditioned steps: the smallest relaxation s >= 0 of the relaxable rows (the
        obstacle dampers; velocity-limit rows stay hard, s = 0 there),
        min 1/2 (||s||^2 + eps ||x||^2) s.t. bounds and C x - s <= cu (feasible: x = 0 meets the bounds and the
        velocity rows),
        then level 1 itself with the rows relaxed to cu + s (+ 1e-9). A single QP with the penalty rho ||s||^2
        would mix curvatures 1e6 and lambda^2 = 1e-6 and make the active-set solvers cycle."""
        n = qp.n
        H = np.zeros((n + k, n + k))
        H[:n, :n] = self.slack_eps * np.eye(n)
        H[n:, n:] = np.eye(k)
        lb = np.concatenate([qp.lb, np.zeros(k)])
        ub = np.concatenate([qp.ub, np.where(self._soft[:k], np.inf, 0.0)])
        C = np.hstack([qp.C[:k], -np.eye(k)])
        phase1 = QPData(H, np.zeros(n + k), lb, ub, C, np.full(k, -np.inf), qp.cu[:k].copy())
        y, ok = self.backend.solve(phase1)
        if not ok:
            return np.zeros(n), np.zeros(k), False
        s = np.maximum(y[n:], 0.0)
        relaxed = QPData(qp.H, qp.f, qp.lb, qp.ub, qp.C, qp.cl, qp.cu.copy())
        relaxed.cu[:k] += s + 1e-9
        x, ok = self.backend.solve(relaxed)
        return x, s, ok


def _join(reasons: str, more: str) -> str:
    """The status reasons so far with one more ("; "-separated)."""
    return f"{reasons}; {more}" if reasons else more
