"""QPResolver: the task-priority QP of SPEC 5 behind the shared resolver interface.

Per tick: ``robot.update(q)``; level 1 (the tasks of the smallest priority number) is assembled into preallocated
buffers (:mod:`wbqp.control.qp.problem`) with every hard constraint: bounds intersected by precedence (the order of
``bounds``: velocity limits, then position limits, then acceleration limits), rows stacked (base velocity in base
axes, base-obstacle dampers) and padded to a fixed count so the DAQP workspace is reused. Lower levels follow
(:mod:`wbqp.control.qp.hierarchy`).

Fallbacks, so that nothing escapes (docs/qp.md; fallback 2 is :mod:`wbqp.control.qp.slack`):
1. bounds that do not meet (a joint outside its limits beyond what its velocity limit can undo in one tick, an
   acceleration limit against a position limit) collapse onto the earlier constraint's nearer end -> DEGRADED;
2. an infeasible level 1 (start inside the safety distance, dampers pushing from both sides): the rows are relaxed
   by the smallest slack s >= 0 that makes them feasible (a first QP over (x, s)), then level 1 is solved with the
   rows G x <= h + s; the relaxed rows are kept for the lower levels -> DEGRADED, info ``slack`` = max s. A row
   of an obstacle (a damper row, whose distance d is h's) is not relaxed past d = 0 in one tick:
   s <= max(max(d, 0) / dt - h, 0) (x = 0 always meets these caps when it meets the bounds); only when the capped
   rows cannot be met together (bounds that exclude x = 0) do they give without the caps. A solver that fails
   on either QP is retried with the second backend (quadprog, when installed); when the relaxed level 1 still
   fails, the first QP's x is the command (feasible for the relaxed rows by construction), and when that failed
   too, x = 0 clipped into the bounds if it meets the rows that are not relaxable;
3. only when none of these is a feasible point, or anything raises, the command is zero -> STOPPED.

Levenberg-Marquardt damping (``lm_damping`` lambda_LM > 0; issue 27): the damping of level 1 at tick k is

    lambda_k^2 = lambda^2 + lambda_LM^2 rho_(k-1)^2,    rho = min(1, ||A_1 x - b_1|| / ||b_1||)

rho the share of the weighted level-1 targets (the twist) that the previous command did not realise. A realised
twist leaves rho ~ 0 and the configured lambda alone. An unrealisable one (the arm at the edge of its workspace
with the base held; a link pressed against an obstacle; a base wedged at a door jamb) leaves rho ~ 1, and without
this term the least-squares optimum spends the whole velocity range on the directions of tiny task gain that
remain: at a fold of the task map (x(theta) ~ x_0 - c theta^2, the stretched arm) the undamped Euler step
theta <- theta (1 - 2 c |v| dt / lambda^2) overshoots and flips sign every tick unless lambda^2 >= 2 c |v| dt
(lambda = 1e-3 gave a gain of about 500: measured, a youBot at a doorway with the base held reversed arm joints 3
and 4 between +-1.57 rad/s 48 times a second), and against an obstacle a witness normal that tilts by a few
degrees between ticks (a mesh's nearest feature switching) moves the optimum from one vertex of the constraint set
to another (TIAGo wedged at a jamb: torso and arm reversing 20-50 times a second, the base yaw travelling 28 rad
for 0.1 rad net). With lambda_LM the blocked robot damps its own motion (the Levenberg-Marquardt step of a
problem whose target cannot be met, Sugihara 2011) and comes to rest where it is stuck; a twist it realises again
brings rho, and the damping, back down within a tick. The lower levels use the same lambda_k.

A scan fault (:class:`~wbqp.scan.monitor.ScanMonitor`: a missing, stale, blind, implausible or frozen scan) takes
the general path with the base held still (``on_scan_fault: stop``, the default) or the base-obstacle rows on the
remembered points only (``memory``); the arm goes on with its own rows -> DEGRADED with the fault as the reason; a
fault before the first usable scan since the reset -> STOPPED. A desired twist beyond what the robot can produce
(:func:`~wbqp.control.interface.twist_caps`) is scaled down to it -> DEGRADED.
"""

from __future__ import annotations

import math

import numpy as np

from wbqp.control.interface import (
    TWIST_CLAMPED,
    Resolver,
    ResolverInput,
    ResolverOutput,
    Status,
    clamp_twist,
    twist_caps,
)
from wbqp.control.qp.backends import DaqpDirect, QpsolversBackend, SolveResult, installed_qpsolvers
from wbqp.control.qp.hierarchy import LowerLevels
from wbqp.control.qp.problem import (
    Level1,
    QPData,
    assemble_level,
    clip_and_check,
    put_rows,
    stack_objectives,
)
from wbqp.control.qp.slack import Relaxation, solve_with_slack
from wbqp.errors import InputError
from wbqp.jit import kernel
from wbqp.scan.beams import own_intervals
from wbqp.scan.monitor import ScanMonitor
from wbqp.tasks.base import Term, TickContext, variable_columns


def _term_name(term) -> str:
    name = getattr(term, "name", None)
    return name if isinstance(name, str) and name else type(term).__name__


class QPResolver(Resolver):
    """Weighted, lexicographic QP resolver (module docstring).

    Args:
        robot: the RobotModel.
        tasks: objects with ``name``, ``priority`` and ``objective(ctx)``; level order = sorted priorities.
        bounds: bound constraints in precedence order (``bounds(ctx)``).
        rows: row constraints (``inequality(ctx)``, ``max_rows``).
        damping: lambda (>= 0) of lambda^2 ||Wr qd||^2.
        lm_damping: lambda_LM (>= 0) [m/rad] of the Levenberg-Marquardt term (module docstring): the damping of a
            tick is lambda_k^2 = lambda^2 + lambda_LM^2 rho_(k-1)^2. 0: off (the configured lambda alone).
        Wr: (n, n) regularisation weight over the variables (n = nv, or n_arm with the base locked); Wq^-1 for the
            WDLS's joint weight Wq. Default identity.
        base_locked: the base is not a variable (its command is 0).
        backend: a backend object (``solve(QPData) -> SolveResult``), default :class:`DaqpDirect`.
        second_backend: the backend of the fallbacks' retries; default quadprog when installed ("none": no retry).
        slack_eps: the small regularisation of x in the relaxation QP of fallback 2.
        active_tol: a bound or row within this of its limit counts as active (status DEGRADED).
    """

    name = "qp"
    kind = "qp"

    def __init__(self, robot, tasks: list, bounds: list, rows: list, *, damping: float = 1e-3, lm_damping: float = 0.0,
                 Wr: np.ndarray | None = None, base_locked: bool = False, backend=None,
                 slack_eps: float = 1e-6, active_tol: float = 1e-7, name: str = "qp", second_backend=None):
        self.robot, self.name = robot, name
        self.base_locked = base_locked or robot.base_locked
        self.cols = variable_columns(robot.nv, self.base_locked)
        n = self.n = len(range(*self.cols.indices(robot.nv)))
        if not tasks:
            raise InputError("QP resolver: at least one task is needed")
        if damping < 0 or lm_damping < 0:
            raise InputError(f"QP resolver: damping and lm_damping must be >= 0, got {damping}, {lm_damping}")
        Wr = np.eye(n) if Wr is None else np.asarray(Wr, dtype=float)
        if Wr.shape != (n, n):
            raise InputError(f"QP resolver: Wr must be {n} x {n}, got {Wr.shape}")
        self.damping, self.lm_damping = float(damping), float(lm_damping)
        self._WrWr = Wr.T @ Wr
        self.reg = self.damping ** 2 * self._WrWr
        self._rho = 0.0  # the unrealised share of the last tick's level-1 targets (module docstring)
        prios = sorted({t.priority for t in tasks})
        self.levels = [[t for t in tasks if t.priority == p] for p in prios]
        self.tasks, self.bounds, self.rows = list(tasks), list(bounds), list(rows)
        self.backend = backend if backend is not None else DaqpDirect()
        self._second = second_backend  # built on first use (importing qpsolvers takes seconds)
        self.slack_eps = float(slack_eps)
        self.active_tol = float(active_tol)
        m = self.m = sum(int(r.max_rows) for r in self.rows)
        self._H = np.zeros((n, n))
        self._f = np.zeros(n)
        # each level's tasks' weighted rows, stacked (grown by stack_objectives when a tick has more rows); the tasks
        # of a level of several write straight into their rows of it (Task.bind_rows), _bound[i] their views
        self._stacks = [(np.zeros((max(6, n), n)), np.zeros(max(6, n))) for _ in self.levels]
        self._bound: list[tuple | None] = [self._bind(level) for level in self.levels]
        self._direct: list[np.ndarray | None] = [None] * len(self.levels)  # a one-task level's contiguous rows
        self._lower = LowerLevels(n, m)
        self._lower_levels = list(enumerate(self.levels[1:], 1))  # (index, tasks) of the levels after the first
        # [bounds; rows] as DAQP takes them: lower = [lb; cl], upper = [ub; cu]
        lower = np.full(n + m, -np.inf)
        upper = np.full(n + m, np.inf)
        self._lb, self._cl = lower[:n], lower[n:]
        self._ub, self._cu = upper[:n], upper[n:]
        self._C = np.zeros((m, n))
        # the row constraints that write their rows straight into the QP's (RowConstraint.rows_into), else None
        self._into = [getattr(rc, "rows_into", None) for rc in self.rows]
        self._row_views = [(self._C[k:], self._cu[k:]) for k in range(m + 1)]  # (C[k:], cu[k:]): rows from k on
        # the bound constraints' intervals, stacked (each writes into its own, Term.bind_bounds)
        self._bstack = np.zeros((max(len(self.bounds), 1), 2, n))
        self._bviews = [(self._bstack[i, 0], self._bstack[i, 1]) for i in range(len(self.bounds))]
        for bc, (lo, hi) in zip(self.bounds, self._bviews):
            if callable(getattr(bc, "bind_bounds", None)):
                bc.bind_bounds(lo, hi)
        self._soft = np.zeros(m, bool)  # rows the infeasibility fallback may relax (obstacle dampers only)
        # per row, d = d_s + h * scale (the damper's distance from its h; NaN: a row without a distance)
        self._row_ds = np.full(m, np.nan)
        self._row_scale = np.full(m, np.nan)
        self._spans = [(0, 0)] * len(self.rows)
        self._all = (*self.tasks, *self.bounds, *self.rows)
        # the scan monitor and fault policy of the first term that reads the base scan (the base damper)
        self._scan_use = next((u for u in (c.scan_use() for c in self._all) if u is not None), None)
        self._monitor = None
        if self._scan_use is not None and robot.scanner is not None:
            self._monitor = ScanMonitor(robot.scanner, self._scan_use.max_scan_age, self._scan_use.max_invalid,
                                        inside=own_intervals(robot))
        self._caps = twist_caps(robot)
        self._twist = np.zeros(6)
        self._qp = QPData(self._H, self._f, self._lb, self._ub, self._C, self._cl, self._cu, stacked=(lower, upper))
        self._k_prev = m
        self._objs: list = [None] * len(self.levels[0])  # level 1's objectives of the tick (build)
        self._level = Level1(self._qp, self._objs, False, 0)
        self._ctx = TickContext(robot, None, self._all)
        self._full = n == robot.nv
        # the variables whose velocity limit is not 0: a locked joint sits at its bounds on every tick, which is not
        # a limit the motion ran into (the activity test of the status skips it)
        locked = np.asarray(robot.v_max, dtype=float)[self.cols] == 0.0
        self._moving = np.flatnonzero(~locked)
        # the terms that report diagnostics (Term.info overridden)
        self._informed = [c for c in self._all if type(c).info is not Term.info]
        self._single = len(self.levels) == 1  # no lower level (_finish's common tick)
        self.last_qp: QPData | None = None
        self._warmed = False  # the first reset warms the kernels up (reset)
        self.last_x = np.zeros(n)  #: the last tick's solution over the variables (the solver's array, not a copy)

    def set_scene(self, scene, localised: bool = False) -> None:
        """Give every task and constraint the known map (``set_scene``; the arm-obstacle dampers use it), in the
        odom frame the controller believes (``localised``: the robot localises in it). The base dampers read the
        scan, not this."""
        for c in self._all:
            c.set_scene(scene, localised)

    def reset(self, q0: np.ndarray) -> None:
        """A new run from q0: forget the backend's warm start and what the terms remember. The first reset of a
        resolver runs one tick on a made-up input first (:meth:`_warm_up`), so that the compiled kernels are loaded
        (or compiled) now and not in the run's first tick."""
        if not self._warmed:
            self._warmed = True
            self._warm_up(q0)
        reset = getattr(self.backend, "reset", None)
        if reset is not None:
            reset()
        for c in self._all:
            c.reset()
        if self._monitor is not None:
            self._monitor.reset()
        self.last_x = np.zeros(self.n)
        self._rho = 0.0
        self.reg = self.damping ** 2 * self._WrWr

    def _warm_up(self, q0: np.ndarray) -> None:
        """One tick at q0 with a small twist and a scan of hits 0.5 m from the scanner on every other beam (so that
        every kernel of the tick meets its argument types); its result and everything it leaves are dropped by the
        reset that follows. Never raises: a failure here is the first tick's to report."""
        robot = self.robot
        q = np.array(q0, dtype=float)
        if q.shape != (robot.nq,) or not np.all(np.isfinite(q)):
            return
        try:
            x_ref, R_ref = robot.frame_pose(q)
            inp = ResolverInput(0.0, 0.01, q, np.zeros(robot.nv), np.array([0.02, 0.0, 0.0, 0.0, 0.0, 0.0]), x_ref,
                                R_ref, scan_time=0.0)
            if robot.scanner is not None:
                inp.scan_angles = robot.scanner.angles()
                inp.scan_ranges = np.where(np.arange(inp.scan_angles.shape[0]) % 2 == 0, 0.5, np.inf)
            self.solve(inp)
        except Exception:  # noqa: BLE001, S110 - the warm-up only loads code; the real ticks report their own errors
            pass

    # ----------------------------------------------------------------------------------------------- tick
    def build(self, inp: ResolverInput) -> Level1:
        """Assemble level 1: the QP, the level-1 objectives, the bounds conflict, the number of real rows (one
        Level1 object, rewritten every tick as the QP's buffers are)."""
        robot, ctx = self.robot, self._ctx
        robot.update(inp.q)
        ctx.read(inp)
        if self.lm_damping > 0.0:
            np.multiply(self._WrWr, self.damping ** 2 + (self.lm_damping * self._rho) ** 2, out=self.reg)
        objs = self._objs  # one list, rewritten every tick (as the Level1 that holds it)
        for i, t in enumerate(self.levels[0]):
            objs[i] = t.objective(ctx)
        A1, b1 = objs[0]
        if len(objs) == 1 and A1 is self._direct[0]:  # _stack's common case, inline: one task, its own rows
            rows1 = A1.shape[0]
        else:
            A1, b1, rows1 = self._stack(0, objs)
        bstack = self._bstack
        for bc, views in zip(self.bounds, self._bviews):
            lo, hi = bc.bounds(ctx)
            if lo is not views[0] or hi is not views[1]:  # not (or no longer) written into the stack
                views[0][...] = lo
                views[1][...] = hi
        # H = A^T A + reg, f = -A^T b; the first bound as it is, the others by precedence
        conflict = assemble_level(A1, b1, rows1, self.reg, self._H, self._f, bstack, len(self._bviews), self._lb,
                                  self._ub)
        k = 0
        C, cu = self._C, self._cu
        spans, below = self._spans, self._row_views
        for i, (rc, into) in enumerate(zip(self.rows, self._into)):
            if into is not None:  # the constraint writes its rows straight into the QP's
                r = into(ctx, *below[k])
                if not 0 <= r <= rc.max_rows:
                    raise ValueError(f"{_term_name(rc)}: {r} rows written, expected 0 to its max_rows {rc.max_rows}")
                end = k + r
            else:
                G, h = rc.inequality(ctx)
                end = put_rows(C, cu, k, G, h)
                if end < 0:
                    raise ValueError(f"{_term_name(rc)}: rows G {np.shape(G)}, h {np.shape(h)}; expected "
                                     f"({h.shape[0]}, {C.shape[1]}) within its {C.shape[0] - k} rows left")
            spans[i] = k, end - k  # which rows are whose (for the fallback: relaxable, distances)
            k = end
        if k != self._k_prev:
            self._end_rows(k)
        level = self._level  # one object, rewritten every tick (as the QP's buffers are)
        level.objectives, level.conflict, level.rows, level.stacked = objs, conflict, k, (A1, b1, rows1)
        return level

    def solve(self, inp: ResolverInput) -> ResolverOutput:
        """One tick: the scan's health and the twist's sanity first (module docstring), then the QP."""
        fault = self._monitor.check(inp) if self._monitor is not None else ""
        if not clamp_twist(inp.twist, self._caps, self._twist):
            if fault:
                return self._solve_scan_fault(inp, fault)
            level = self.build(inp)  # _solve_qp, inline (the common tick)
            return self._finish(level, self.backend.solve(level.qp))
        desired, inp.twist = inp.twist, self._twist
        try:
            out = self._solve_scan_fault(inp, fault) if fault else self._solve_qp(inp)
        finally:
            inp.twist = desired
        if out.status == Status.OK:
            out.status = Status.DEGRADED
        out.reason = _join(out.reason, TWIST_CLAMPED)
        return out

    def _solve_scan_fault(self, inp: ResolverInput, fault: str) -> ResolverOutput:
        """A tick with an unusable scan (module docstring): the general path, the base held or on the memory."""
        if not self._monitor.started:
            return ResolverOutput(np.zeros(self.robot.nv), Status.STOPPED,
                                  f"{fault} since the start: no usable scan yet")
        use = self._scan_use
        self._ctx.scan_ok = False
        try:
            level = self.build(inp)
        finally:
            self._ctx.scan_ok = True
        qp = level.qp
        hold = use.hold
        if hold is not None:  # the columns the term holds on a fault (the base damper's "stop": the base)
            qp.lb[hold] = 0.0
            qp.ub[hold] = 0.0
        out = self._finish(level, self.backend.solve(qp))
        if out.status != Status.STOPPED:
            out.status = Status.DEGRADED
            out.reason = _join(f"{fault}: {use.on_fault}", out.reason)
        return out

    def _solve_qp(self, inp: ResolverInput) -> ResolverOutput:
        """The QP of a tick with a usable scan: build + solve + finish."""
        level = self.build(inp)
        return self._finish(level, self.backend.solve(level.qp))

    def _finish(self, level1: Level1, sol: SolveResult) -> ResolverOutput:
        """Everything after the level-1 solve: the fallbacks, the lower levels, the clip, the status."""
        qp, conflict, k, x = level1.qp, level1.conflict, level1.rows, sol.x
        self.last_qp = qp
        if sol.ok and self._single and not self.lm_damping > 0.0:  # the common tick: no fallback, no lower level
            check = clip_and_check(x, qp.lb, qp.ub, qp.C, qp.cu, k, self._moving, self.active_tol)
            if check >= 0:
                self.last_x = x
                reasons = _REASONS[conflict][check]
                return ResolverOutput(self._public(x), _DEGRADED if reasons else _OK, reasons,
                                      self._term_info({"rows": float(k)}))
        info: dict[str, float] = {"rows": float(k)}
        hard = qp
        reasons = ""
        if not sol.ok:
            relax = self._relax(qp, k)
            if relax.how is None:
                return ResolverOutput(np.zeros(self.robot.nv), Status.STOPPED, "qp infeasible, slack fallback failed", info)
            x, s = relax.x, relax.s
            info["slack"] = float(s.max(initial=0.0))
            reasons = "constraints relaxed by slack" + relax.how  # the value is info['slack']: one string per way
            hard = QPData(qp.H, qp.f, qp.lb, qp.ub, qp.C, qp.cl, qp.cu.copy())
            hard.cu[:k] += s + 1e-9
        A1, b1, rows1 = level1.stacked
        if len(self.levels) > 1:
            ctx = self._ctx
            lower = [self._stack(i, [t.objective(ctx) for t in level]) for i, level in self._lower_levels]
            x, failed = self._lower.solve(x, (A1, rows1), lower, self.reg, hard, k, self.backend)
            if failed:
                reasons = _join(reasons, f"{failed} lower level(s) failed, higher solution kept")
        # not finite -> -1; else x clipped into the bounds (the lower levels' 1e-9 margins never leave a bound) and
        # the activity of a bound (1) and a row (2)
        check = clip_and_check(x, hard.lb, hard.ub, hard.C, hard.cu, k, self._moving, self.active_tol)
        if check < 0:
            return ResolverOutput(np.zeros(self.robot.nv), Status.STOPPED, "non-finite QP solution", info)
        if conflict:
            reasons = _join(reasons, _CONFLICT)
        if check:
            reasons = _join(reasons, _ACTIVE[check])
        qd = self._public(x)
        self.last_x = x
        if self.lm_damping > 0.0:
            info["damping"] = math.sqrt(self.damping ** 2 + (self.lm_damping * self._rho) ** 2)
            self._rho = unrealised(A1, b1, rows1, x)
        return ResolverOutput(qd, _DEGRADED if reasons else _OK, reasons, self._term_info(info))

    def _public(self, x: np.ndarray) -> np.ndarray:
        """The command (nv,) of the solution x over the variables (a new array)."""
        if self._full:
            return x.copy()
        qd = np.zeros(self.robot.nv)
        qd[self.cols] = x
        return qd

    def _term_info(self, info: dict[str, float]) -> dict[str, float]:
        """``info`` with the terms' diagnostics, the smallest per key (d_obs: base, d_arm: arm)."""
        for c in self._informed:
            d = c.info()
            if info.keys().isdisjoint(d):  # new keys only (the common case): as they come
                info.update(d)
                continue
            for key, value in d.items():
                old = info.get(key)
                info[key] = value if old is None else min(value, old)  # min(value, inf) is value
        return info

    # ------------------------------------------------------------------------------------------- helpers
    def _distance_rows(self, rc, k: int, r: int) -> None:
        """Rows k..k + r are ``rc``'s: their distance parameters (d = d_s + s h, ``row_distance``), NaN without."""
        if r:
            dist = rc.row_distance()
            if dist is None:
                self._row_ds[k:k + r] = np.nan
            else:
                self._row_ds[k:k + r], self._row_scale[k:k + r] = dist

    def _end_rows(self, k: int) -> None:
        """k real rows this tick: the rows beyond them read 0 x <= inf (cleared only where last tick wrote)."""
        if k < self._k_prev:
            self._C[k:self._k_prev] = 0.0
            self._cu[k:self._k_prev] = np.inf
        self._k_prev = k

    def _bind(self, level: list) -> tuple | None:
        """For a level of several tasks with fixed rows (their ``_A``), one stacked buffer whose row blocks the
        tasks write into (``bind_rows``): (A, b, rows, the tasks' views); None when a task does not take it."""
        if len(level) < 2:
            return None
        shapes = [getattr(t, "_A", None) for t in level]
        if not all(isinstance(A, np.ndarray) and A.ndim == 2 and A.shape[1] == self.n for A in shapes):
            return None
        rows = sum(A.shape[0] for A in shapes)
        A, b = np.zeros((rows, self.n)), np.zeros(rows)
        views, k = [], 0
        for t, At in zip(level, shapes):
            r = At.shape[0]
            Av, bv = A[k:k + r], b[k:k + r]
            if not t.bind_rows(Av, bv):
                return None  # (the tasks bound before keep writing into views of A: harmless, the copy path reads them)
            views.append(Av)
            k += r
        return A, b, rows, views

    def _stack(self, i: int, objs: list) -> tuple[np.ndarray, np.ndarray, int]:
        """Level i's objectives stacked into its buffers: (A, b, rows); a level of one task takes the task's own
        arrays when they are contiguous, and the tasks bound to their rows of the level's buffer (``_bind``) have
        written them there (nothing to stack)."""
        bound = self._bound[i]
        if bound is not None and len(objs) == len(bound[3]) and all(o[0] is v for o, v in zip(objs, bound[3])):
            return bound[0], bound[1], bound[2]
        if len(objs) == 1:
            A, b = objs[0]
            if A is self._direct[i] or (A.flags.c_contiguous and b.flags.c_contiguous and A.dtype == np.float64
                                        and b.dtype == np.float64):
                self._direct[i] = A  # the same array next tick: no check
                return A, b, A.shape[0]
        A, b, rows = stack_objectives(objs, *self._stacks[i])
        self._stacks[i] = A, b
        return A, b, rows

    def _relax(self, qp: QPData, k: int) -> Relaxation:
        """Fallback 2 (module docstring; :func:`~wbqp.control.qp.slack.solve_with_slack`) over this tick's k real
        rows: which are relaxable and their distances, from the rows' owners."""
        for rc, (k0, r) in zip(self.rows, self._spans):  # the rows' owners of this tick
            self._soft[k0:k0 + r] = rc.relaxable
            self._distance_rows(rc, k0, r)
        return solve_with_slack(qp, k, self._soft[:k], self._row_ds[:k], self._row_scale[:k], self._ctx.dt,
                                self.slack_eps, self._solve_twice)

    @property
    def second_backend(self):
        """The backend of the fallbacks' retries: the one given, else quadprog when installed; None: no retry."""
        if self._second is None:
            self._second = QpsolversBackend("quadprog") if "quadprog" in installed_qpsolvers() else "none"
        return None if isinstance(self._second, str) else self._second

    def _solve_twice(self, qp: QPData) -> np.ndarray | None:
        """x of ``qp`` from the backend, else from the second backend; None when neither solves it."""
        sol = self.backend.solve(qp)
        if sol.ok and np.all(np.isfinite(sol.x)):
            return sol.x
        second = self.second_backend
        if second is not None:
            sol = second.solve(qp)
            if sol.ok and np.all(np.isfinite(sol.x)):
                return sol.x
        return None


@kernel
def unrealised(A: np.ndarray, b: np.ndarray, rows: int, x: np.ndarray) -> float:
    """rho = min(1, ||A x - b|| / ||b||) over the first ``rows`` stacked level-1 rows (A, b) at the command x: the
    share of the weighted targets the command does not realise (0 without targets)."""
    res = 0.0
    target = 0.0
    for i in range(rows):
        r = -b[i]
        for j in range(x.shape[0]):
            r += A[i, j] * x[j]
        res += r * r
        target += b[i] * b[i]
    return min(1.0, math.sqrt(res / target)) if target > 0.0 else 0.0


def _join(reasons: str, more: str) -> str:
    """The status reasons so far with one more ("; "-separated)."""
    return f"{reasons}; {more}" if reasons else more


_CONFLICT = "limits conflict (joint outside its limits or acceleration limit)"
_ACTIVE = ("", "bound active", "row active", "bound and row active")
#: the reasons of a tick without a fallback or a lower level: [bounds conflict][clip_and_check's activity]
_REASONS = (_ACTIVE, (_CONFLICT, *(_join(_CONFLICT, a) for a in _ACTIVE[1:])))
_OK, _DEGRADED = Status.OK, Status.DEGRADED  # (a module global reads faster than an Enum member)
