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
   rows G x <= h + s; the relaxed rows are kept for the lower levels -> DEGRADED, info ``slack`` = max s. A row
   of an obstacle (a damper row, whose distance d is h's) is not relaxed past d = 0 in one tick:
   s <= max(max(d, 0) / dt - h, 0) (x = 0 always meets these caps when it meets the bounds); only when the capped
   rows cannot be met together (bounds that exclude x = 0) do they give without the caps. A solver that fails
   on either QP is retried with the second backend (quadprog, when installed); when the relaxed level 1 still
   fails, the first QP's x is the command (feasible for the relaxed rows by construction), and when that failed
   too, x = 0 clipped into the bounds if it meets the rows that are not relaxable;
3. only when none of these is a feasible point, or anything raises, the command is zero -> STOPPED.

A scan fault (:class:`~wbqp.control.interface.ScanMonitor`: missing, stale or invalid scan) takes the general
path with the base held still (``on_scan_fault: stop``, the default) or the base-obstacle rows on the remembered
points only (``memory``); the arm goes on with its own rows -> DEGRADED with the fault as the reason; a fault
before the first usable scan since the reset -> STOPPED. A desired twist beyond what the robot can produce
(:func:`~wbqp.control.interface.twist_caps`) is scaled down to it -> DEGRADED.
"""

from __future__ import annotations

import math

import numpy as np

from wbqp.control.interface import (
    TWIST_CLAMPED,
    ResolverInput,
    ResolverOutput,
    ScanMonitor,
    Status,
    clamp_twist,
    twist_caps,
)
from wbqp.control.qp.backends import DaqpDirect, QpsolversBackend, installed_qpsolvers
from wbqp.control.qp.hierarchy import solve_lower_levels
from wbqp.control.qp.kernel import make_kernel
from wbqp.control.qp.problem import QPData, VelocityPositionBounds, accumulate_cost, intersect_bounds
from wbqp.errors import InputError
from wbqp.tasks.base import TickContext, variable_columns
from wbqp.tasks.base_obstacle_damper import BaseObstacleDamper, damper_rows
from wbqp.tasks.frame_task import FrameTask, frame_task_velocity
from wbqp.tasks.velocity_limit import BaseVelocityLimit, base_velocity_rows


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
        second_backend: the backend of the fallbacks' retries; default quadprog when installed ("none": no retry).
        slack_eps: the small regularisation of x in the relaxation QP of fallback 2.
        active_tol: a bound or row within this of its limit counts as active (status DEGRADED).
    """

    name = "qp"

    def __init__(self, robot, tasks: list, bounds: list, rows: list, *, damping: float = 1e-3,
                 Wr: np.ndarray | None = None, base_locked: bool = False, backend=None,
                 slack_eps: float = 1e-6, active_tol: float = 1e-7, name: str = "qp", second_backend=None):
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
        self._second = second_backend  # built on first use (importing qpsolvers takes seconds)
        self.slack_eps = float(slack_eps)
        self.active_tol = float(active_tol)
        m = self.m = sum(int(r.max_rows) for r in self.rows)
        self._H = np.zeros((n, n))
        self._f = np.zeros(n)
        self._tmp = np.zeros((n, n))
        # [bounds; rows] as DAQP takes them: lower = [lb; cl], upper = [ub; cu]; upper is the tail of
        # limits = [-lb; ub; cu] and C the tail of M = [-I; I; C], so that limits - M x holds every slack at once
        # (x - lb, ub - x, cu - C x: the active-constraint test of the direct path)
        lower = np.full(n + m, -np.inf)
        self._limits = np.full(2 * n + m, np.inf)
        upper = self._limits[n:]
        self._lb, self._cl = lower[:n], lower[n:]
        self._ub, self._cu = upper[:n], upper[n:]
        self._M = np.zeros((2 * n + m, n))
        self._M[:n] = -np.eye(n)
        self._M[n:2 * n] = np.eye(n)
        self._C = self._M[2 * n:]
        self._slacks = np.zeros(2 * n + m)
        self._soft = np.zeros(m, bool)  # rows the infeasibility fallback may relax (obstacle dampers only)
        # per row, d = d_s + h * scale (the damper's distance from its h; NaN: a row without a distance)
        self._row_ds = np.full(m, np.nan)
        self._row_scale = np.full(m, np.nan)
        self._base_damper = next((r for r in self.rows if isinstance(r, BaseObstacleDamper)), None)
        self._monitor = None
        if self._base_damper is not None and robot.scanner is not None:
            self._monitor = ScanMonitor(robot.scanner, self._base_damper.max_scan_age, self._base_damper.max_invalid)
        self._caps = twist_caps(robot)
        self._twist = np.zeros(6)
        self._qp = QPData(self._H, self._f, self._lb, self._ub, self._C, self._cl, self._cu, stacked=(lower, upper))
        self._k_prev = m
        self._ctx = TickContext(robot, np.zeros(robot.nq), 0.01, None)  # type: ignore[arg-type]
        self._full = n == robot.nv
        self.last_qp: QPData | None = None
        self.last_x = np.zeros(n)  #: the last tick's solution over the variables (the solver's array, not a copy)
        self._direct = self._direct_parts()
        self._kernel = make_kernel(self, self._direct) if self._direct is not None else None
        if self._direct is not None:
            self._task, self._damper = self._direct["task"], self._direct["damper"]

    def set_scene(self, scene) -> None:
        """Give the constraints that use a known map (``set_scene``: the arm-obstacle dampers) the scene, in the
        odom frame the controller believes. The base dampers read the scan, not this."""
        for c in self.rows:
            if hasattr(c, "set_scene"):
                c.set_scene(scene)

    def reset(self, q0: np.ndarray) -> None:
        """Forget the backend's warm start."""
        reset = getattr(self.backend, "reset", None)
        if reset is not None:
            reset()
        for c in self.rows:
            if hasattr(c, "reset"):
                c.reset()
        if self._monitor is not None:
            self._monitor.reset()
        self.last_x = np.zeros(self.n)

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
            self._distance_rows(rc, k, r)
            k += r
        self._end_rows(k)
        return self._qp, objs, conflict, k

    def solve(self, inp: ResolverInput) -> ResolverOutput:
        """One tick: the scan's health and the twist's sanity first (module docstring), then the QP."""
        fault = self._monitor.check(inp) if self._monitor is not None else ""
        if not clamp_twist(inp.twist, self._caps, self._twist):
            return self._solve_scan_fault(inp, fault) if fault else self._solve_qp(inp)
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
                                  f"{fault} since the start: the scanner is blocked or inside an obstacle")
        damper = self._base_damper
        damper.scan_ok = False
        try:
            qp, objs, conflict, k = self.build(inp)
        finally:
            damper.scan_ok = True
        hold = damper.on_scan_fault == "stop"
        if hold:
            qp.lb[:3] = 0.0  # the base damper exists only with the base among the variables (columns 0..2)
            qp.ub[:3] = 0.0
        x, ok = self.backend.solve(qp)
        out = self._finish(qp, objs, conflict, k, x, ok)
        if out.status != Status.STOPPED:
            out.status = Status.DEGRADED
            out.reason = _join(f"{fault}: " + ("base stopped" if hold else "base on the remembered obstacles"),
                               out.reason)
        return out

    def _solve_qp(self, inp: ResolverInput) -> ResolverOutput:
        """The QP of a tick with a usable scan: the direct paths when they apply, else build + solve + finish."""
        if self._direct is not None and type(self.backend) is DaqpDirect:
            if self._kernel is not None:
                return self._solve_kernel(inp)
            return self._solve_direct(inp)
        qp, objs, conflict, k = self.build(inp)
        x, ok = self.backend.solve(qp)
        return self._finish(qp, objs, conflict, k, x, ok)

    def _finish(self, qp: QPData, objs: list, conflict: bool, k: int, x: np.ndarray, ok: bool) -> ResolverOutput:
        """Everything after the level-1 solve (x, ok): the fallbacks, the lower levels, the clip, the status."""
        self.last_qp = qp
        info: dict[str, float] = {"rows": float(k)}
        hard = qp
        reasons = ""
        if not ok:
            x, s, how = self._solve_with_slack(qp, k)
            if how is None:
                return ResolverOutput(np.zeros(self.robot.nv), Status.STOPPED, "qp infeasible, slack fallback failed", info)
            info["slack"] = float(s.max(initial=0.0))
            reasons = "constraints relaxed by slack" + how  # the value is info['slack']: one string per way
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
            reasons = _join(reasons, _CONFLICT)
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
        self.last_x = x
        for r in self.rows:  # the smallest obstacle distance per kind: d_obs (base, scanner), d_arm (arm, map)
            d_min = getattr(r, "d_min", math.inf)
            if math.isfinite(d_min):
                key = getattr(r, "info_key", "d_obs")
                info[key] = min(d_min, info.get(key, math.inf))
        return ResolverOutput(qd, Status.DEGRADED if reasons else Status.OK, reasons, info)

    # ---------------------------------------------------------------------------------------- direct path
    def _direct_parts(self) -> dict | None:
        """What :meth:`_solve_direct` needs, or None when the configuration is not its case: one priority level
        holding one frame task, the rows (if any) the base velocity limits then the base-obstacle dampers."""
        if len(self.tasks) != 1 or type(self.tasks[0]) is not FrameTask:
            return None
        rows = list(self.rows)
        base = rows.pop(0) if rows and type(rows[0]) is BaseVelocityLimit else None
        damper = rows.pop(0) if rows and type(rows[0]) is BaseObstacleDamper else None
        if rows:
            return None
        task = self.tasks[0]
        W = task.W
        diag = bool(np.all(W == np.diag(np.diagonal(W))))
        A = np.zeros((W.shape[0], self.n))
        r0 = 4 if base is not None else 0
        self._soft[:r0] = False
        self._soft[r0:] = True
        return {"task": task, "diag": diag, "w": np.diagonal(W)[:, None].copy(), "w_neg": -np.diagonal(W),
                "W_neg": -W, "A": A, "AT": A.T, "b_neg": np.zeros(W.shape[0]), "base": base, "damper": damper,
                "r0": r0, "C_base": memoryview(self._C[:r0]), "cu_base": memoryview(self._cu[:r0]),
                "C_obs": self._C[r0:], "cu_obs": self._cu[r0:],
                "bounds": VelocityPositionBounds.of(self.bounds, self._ctx)}

    def _solve_direct(self, inp: ResolverInput) -> ResolverOutput:
        """:meth:`build` + solve + :meth:`_finish` for the configurations of :meth:`_direct_parts` in fewer array
        operations and Python calls, with the same results (the same QP in the same buffers; the general code
        takes over for a failed solve):

        - the frame task's rows and cost in one pass: A = W J (W diagonal: w_i J_i), H = A^T A + lambda^2 Wr^T Wr,
          f = A^T (-W v) (= -A^T b exactly);
        - the base velocity rows and the damper rows written straight into the row buffer (a damper without scan
          memory or extrapolation: :func:`~wbqp.tasks.base_obstacle_damper.damper_rows` on the tick's points);
        - the active-constraint status first from DAQP's working set (a constraint with a nonzero multiplier sits on
          its limit), the tolerance test of :meth:`_active` only for the kind (bound, row) not found there."""
        p = self._direct
        robot, ctx, q = self.robot, self._ctx, inp.q
        robot.update(q)
        ctx.q, ctx.dt, ctx.inp = q, inp.dt, inp
        task = p["task"]
        J = robot.frame_jacobian_cached(task.fid)
        if not self._full:
            J = J[:, self.cols]
        v = inp.twist
        if task.gain != 0.0:
            M = robot.frame_placement_cached(task.fid)
            v = frame_task_velocity(inp.twist, task.gain, M.translation, M.rotation, inp.x_ref, inp.R_ref, task._v)
        A, AT, b_neg, H, f = p["A"], p["AT"], p["b_neg"], self._H, self._f
        if p["diag"]:
            np.multiply(p["w"], J, out=A)
            np.multiply(p["w_neg"], v, out=b_neg)
        else:
            np.matmul(task.W, J, out=A)
            np.matmul(p["W_neg"], v, out=b_neg)
        np.matmul(AT, A, out=H)
        H += self.reg
        np.matmul(AT, b_neg, out=f)
        lb, ub = self._lb, self._ub
        conflict = False
        fused = p["bounds"]
        if fused is not None:  # velocity then position limits
            conflict = fused(ctx, lb, ub)
        elif self.bounds:
            lo, hi = self.bounds[0].bounds(ctx)
            np.copyto(lb, lo)
            np.copyto(ub, hi)
            for bc in self.bounds[1:]:
                conflict |= intersect_bounds(lb, ub, *bc.bounds(ctx))
        else:
            lb.fill(-np.inf)
            ub.fill(np.inf)
        base, damper, k = p["base"], p["damper"], p["r0"]
        if base is not None:
            base_velocity_rows(float(q[2]), base.vx_max, base.vy_max, p["C_base"], p["cu_base"])
        d_min = math.inf
        if damper is not None:
            if damper.memory.size == 0 and damper.extrapolate <= 0.0:
                (_, h), d_min = damper_rows(q, inp.obstacle_points, damper.footprint, damper.d_s, damper.d_i,
                                            damper.xi, damper.max_rows, p["C_obs"], p["cu_obs"],
                                            max_gap=damper.max_gap, pieces=damper.pieces, reduce=damper.reduce)
            else:
                G, h = damper.inequality(ctx)
                d_min = damper.d_min
                p["C_obs"][:h.shape[0]] = G
                p["cu_obs"][:h.shape[0]] = h
            damper.d_min = d_min
            k += h.shape[0]
        self._end_rows(k)
        qp = self._qp
        x, ok = self.backend.solve(qp)
        if not ok or not math.isfinite(sum(x.tolist())):  # (builtins: a numpy reduction costs ~1 us here)
            self._direct_distance_rows(k)
            return self._finish(qp, [], conflict, k, x, ok)
        self.last_qp = qp
        np.maximum(x, lb, out=x)
        np.minimum(x, ub, out=x)
        lam = self.backend.multipliers.tolist()
        n = self.n
        bound = any(lam[:n])
        row = any(lam[n:n + k])
        if not (bound and row):  # the tolerance test of _active, every slack in two operations
            tol, sl = self.active_tol, self._slacks
            np.negative(lb, out=self._limits[:n])
            slacks = np.subtract(self._limits, np.matmul(self._M, x, out=sl), out=sl).tolist()
            bound = bound or min(slacks[:2 * n]) <= tol
            row = row or (k > 0 and min(slacks[2 * n:2 * n + k]) <= tol)
        return self._direct_output(x, k, d_min, conflict, bound, row)

    def _solve_kernel(self, inp: ResolverInput) -> ResolverOutput:
        """:meth:`_solve_direct` with the work around the DAQP call in the compiled kernel
        (:mod:`wbqp.control.qp.kernel`): the same QP in the same buffers, the same status. Whatever the kernel
        declines takes the Python code: a non-finite input the general path, a damper case (a point on or inside
        the footprint, more points than rows) :func:`~wbqp.tasks.base_obstacle_damper.damper_rows`."""
        robot, q, task, damper = self.robot, inp.q, self._task, self._damper
        robot.update(q)
        v = inp.twist
        if task.gain != 0.0:
            M = robot.frame_placement_cached(task.fid)
            v = frame_task_velocity(inp.twist, task.gain, M.translation, M.rotation, inp.x_ref, inp.R_ref, task._v)
        try:
            k, conflict, d_min, status = self._kernel.assemble(
                q, robot.frame_jacobian_cached(task.fid), v, inp.dt,
                inp.obstacle_points if damper is not None else None, self._k_prev)
        except (TypeError, ValueError):  # not float64 arrays of the expected shapes: the Python code converts them
            return self._solve_direct(inp)
        if status:
            p = self._direct
            ctx = self._ctx
            ctx.q, ctx.dt, ctx.inp = q, inp.dt, inp
            if status < 0:  # a non-finite input: the general code and its fallbacks
                qp, objs, conflict, k = self.build(inp)
                x, ok = self.backend.solve(qp)
                return self._finish(qp, objs, conflict, k, x, ok)
            (_, h), d_min = damper_rows(q, inp.obstacle_points, damper.footprint, damper.d_s, damper.d_i,
                                        damper.xi, damper.max_rows, p["C_obs"], p["cu_obs"], reduce=False)
            k += h.shape[0]
            self._end_rows(k)
        else:
            self._k_prev = k  # the kernel cleared the rows beyond k
        if damper is not None:
            damper.d_min = d_min
        qp = self._qp
        x, ok = self.backend.solve(qp)
        code = self._kernel.finish(x, self.backend.multipliers, k, self.active_tol) if ok else -1
        if code < 0:
            ctx = self._ctx
            ctx.q, ctx.dt, ctx.inp = q, inp.dt, inp
            self._direct_distance_rows(k)
            return self._finish(qp, [], conflict, k, x, ok)
        self.last_qp = qp
        return self._direct_output(x, k, d_min, bool(conflict), bool(code & 1), bool(code & 2))

    def _direct_output(self, x: np.ndarray, k: int, d_min: float, conflict: bool, bound: bool,
                       row: bool) -> ResolverOutput:
        """The output of the direct paths: x (clipped) over the variables, k rows, the damper's d_min, the
        status from (bounds conflict, a bound active, a row active)."""
        reasons = _REASONS[conflict, bound, row]
        if self._full:
            qd = x
        else:
            qd = np.zeros(self.robot.nv)
            qd[self.cols] = x
        self.last_x = x
        info = {"rows": float(k)}
        if d_min < math.inf:
            info["d_obs"] = d_min
        return ResolverOutput(qd, Status.DEGRADED if reasons else Status.OK, reasons, info)

    # ------------------------------------------------------------------------------------------- helpers
    def _distance_rows(self, rc, k: int, r: int) -> None:
        """Rows k..k + r are ``rc``'s: their distance parameters (d = d_s + h (d_i - d_s) / xi) for a damper."""
        if r and hasattr(rc, "xi") and hasattr(rc, "d_s") and hasattr(rc, "d_i"):
            self._row_ds[k:k + r] = rc.d_s
            self._row_scale[k:k + r] = (rc.d_i - rc.d_s) / rc.xi
        elif r:
            self._row_ds[k:k + r] = np.nan

    def _direct_distance_rows(self, k: int) -> None:
        """The rows' distance parameters of the direct paths (base velocity rows, then the damper's), before a
        fallback."""
        r0 = self._direct["r0"]
        self._row_ds[:r0] = np.nan
        damper = self._direct["damper"]
        if damper is not None:
            self._distance_rows(damper, r0, k - r0)

    def _end_rows(self, k: int) -> None:
        """k real rows this tick: the rows beyond them read 0 x <= inf (cleared only where last tick wrote)."""
        if k < self._k_prev:
            self._C[k:self._k_prev] = 0.0
            self._cu[k:self._k_prev] = np.inf
        self._k_prev = k

    def _active(self, qp: QPData, x: np.ndarray, k: int) -> str:
        """"bound", "row", "bound and row" or "" (a bound or one of the k real rows within ``active_tol``)."""
        tol = self.active_tol
        bound = float(np.subtract(x, qp.lb).min()) <= tol or float(np.subtract(qp.ub, x).min()) <= tol
        row = k > 0 and float(np.subtract(qp.cu[:k], qp.C[:k] @ x).min()) <= tol
        if bound and row:
            return "bound and row"
        return "bound" if bound else ("row" if row else "")

    def _solve_with_slack(self, qp: QPData, k: int) -> tuple[np.ndarray, np.ndarray, str | None]:
        """Fallback 2 (module docstring) in two well-conditioned steps: the smallest relaxation s >= 0 of the
        relaxable rows (the obstacle dampers; velocity-limit rows stay hard, s = 0 there), each obstacle row's s
        capped so that its distance stays >= 0 in one tick,
        min 1/2 (||s||^2 + eps ||x||^2) s.t. bounds and C x - s <= cu,
        then level 1 itself with the rows relaxed to cu + s (+ 1e-9). A single QP with the penalty rho ||s||^2
        would mix curvatures 1e6 and lambda^2 = 1e-6 and make the active-set solvers cycle.
        Returns (x, s, how): how None when no feasible point was found, else the note for the status reason
        ("" when the relaxed level 1 was solved)."""
        n = qp.n
        H = np.zeros((n + k, n + k))
        H[:n, :n] = self.slack_eps * np.eye(n)
        H[n:, n:] = np.eye(k)
        lb = np.concatenate([qp.lb, np.zeros(k)])
        soft = self._soft[:k]
        cap = np.where(soft, np.inf, 0.0)
        ds, scale = self._row_ds[:k], self._row_scale[:k]
        dist = soft & np.isfinite(ds)
        d = ds[dist] + qp.cu[:k][dist] * scale[dist]
        cap[dist] = np.maximum(np.maximum(d, 0.0) / self._ctx.dt - qp.cu[:k][dist], 0.0)
        C = np.hstack([qp.C[:k], -np.eye(k)])
        y = None
        for ub_s, note in ((cap, ""), (np.where(soft, np.inf, 0.0), ", rows contradictory: past d = 0")):
            phase1 = QPData(H, np.zeros(n + k), lb, np.concatenate([qp.ub, ub_s]), C, np.full(k, -np.inf),
                            qp.cu[:k].copy())
            y = self._solve_twice(phase1)
            if y is not None:
                break
            if not np.any(dist):
                break
        if y is None:  # no solver found the first QP's point: x = 0 in the bounds, when the hard rows allow it
            x = np.minimum(np.maximum(np.zeros(n), qp.lb), qp.ub)
            viol = qp.C[:k] @ x - qp.cu[:k]
            if np.any(viol[~soft] > 1e-9) or not np.all(qp.lb <= qp.ub):
                return np.zeros(n), np.zeros(k), None
            return x, np.maximum(viol, 0.0), ", first QP unsolved: x = 0 in the bounds"
        s = np.maximum(y[n:], 0.0)
        relaxed = QPData(qp.H, qp.f, qp.lb, qp.ub, qp.C, qp.cl, qp.cu.copy())
        relaxed.cu[:k] += s + 1e-9
        x = self._solve_twice(relaxed)
        if x is not None:
            return x, s, note
        return np.minimum(np.maximum(y[:n], qp.lb), qp.ub), s, note + ", relaxed QP unsolved: the first QP's point"

    @property
    def second_backend(self):
        """The backend of the fallbacks' retries: the one given, else quadprog when installed; None: no retry."""
        if self._second is None:
            self._second = QpsolversBackend("quadprog") if "quadprog" in installed_qpsolvers() else "none"
        return None if isinstance(self._second, str) else self._second

    def _solve_twice(self, qp: QPData) -> np.ndarray | None:
        """x of ``qp`` from the backend, else from the second backend; None when neither solves it."""
        x, ok = self.backend.solve(qp)
        if ok and np.all(np.isfinite(x)):
            return x
        second = self.second_backend
        if second is not None:
            x, ok = second.solve(qp)
            if ok and np.all(np.isfinite(x)):
                return x
        return None


def _join(reasons: str, more: str) -> str:
    """The status reasons so far with one more ("; "-separated)."""
    return f"{reasons}; {more}" if reasons else more


_ACTIVE = {(True, True): "bound and row", (True, False): "bound", (False, True): "row"}
_CONFLICT = "limits conflict (joint outside its limits or acceleration limit)"
#: the reasons of :meth:`QPResolver._finish` without slack and lower levels, by (conflict, bound active, row active)
_REASONS = {(c, b, r): _join(_CONFLICT if c else "", f"{_ACTIVE[b, r]} active" if b or r else "")
            for c in (False, True) for b in (False, True) for r in (False, True)}
