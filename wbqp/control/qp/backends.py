"""QP backends: DAQP called directly (the default, fast path) and every installed qpsolvers solver.

A backend solves a :class:`~wbqp.control.qp.problem.QPData` and returns a :class:`SolveResult` (x, ok). DAQP and
quadprog (active-set, exact up to round-off) run with tightened defaults; the first-order solvers (OSQP, ProxQP...)
solve the whitened QP (identity Hessian, :func:`~wbqp.control.qp.problem.whitened`) with tight tolerances, then the
QP as it is if that fails, and their result goes through the active-set polish (agreement measured in tests/qp,
docs/qp.md).
"""

from __future__ import annotations

import contextlib
import functools
import io
import os
import sys
import warnings
from typing import NamedTuple, Protocol

import numpy as np

from wbqp.control.qp import daqp_native
from wbqp.control.qp.problem import QPData, polish, whitened
from wbqp.errors import InputError

#: DAQP's "infinite" bound (it treats |b| >= 1e30 as no bound).
DAQP_INF = 1e30

#: Settings per qpsolvers solver so that their solutions agree to 1e-6 (SPEC 5; FACTS: ProxQP needs its
#: duality-gap check, OSQP's default eps 1e-3 leaves limits violated).
QPSOLVERS_SETTINGS: dict[str, dict] = {
    "daqp": {"primal_tol": 1e-10},
    # The resolver's QPs are badly conditioned (curvature lambda^2 = 1e-6 in the task's null space): an error e in
    # the optimality conditions moves x by e / lambda^2, so the first-order solvers need e ~ 1e-13 for 1e-6 in x.
    # ProxQP also flags some of these feasible problems as primal infeasible after one iteration; its "closest
    # primal feasible" mode solves them: it is tried second (:data:`QPSOLVERS_RETRY`), being slow (it runs to
    # max_iter: 300 iterations, ~5 ms here, instead of ~0.4 ms); every result is checked against the constraints.
    "proxqp": {"eps_abs": 1e-13, "eps_rel": 0.0, "check_duality_gap": True, "eps_duality_gap_abs": 1e-13,
               "eps_duality_gap_rel": 0.0, "max_iter": 10000},
    # OSQP: ADMM to 1e-10 then its active-set polishing with refinement gives the exact solution.
    "osqp": {"eps_abs": 1e-10, "eps_rel": 1e-10, "max_iter": 400000, "polishing": True, "polish_refine_iter": 10,
             "verbose": False},
    "quadprog": {},
    "clarabel": {"tol_gap_abs": 1e-10, "tol_gap_rel": 1e-10, "tol_feas": 1e-10},
    "highs": {},
    "cvxopt": {"abstol": 1e-10, "reltol": 1e-10, "feastol": 1e-10},
    "ecos": {"abstol": 1e-10, "reltol": 1e-10, "feastol": 1e-10},
    "scs": {"eps_abs": 1e-10, "eps_rel": 1e-10},
    "piqp": {"eps_abs": 1e-10, "eps_rel": 0.0},
}


#: Settings added for a second attempt when the first one fails.
QPSOLVERS_RETRY: dict[str, dict] = {"proxqp": {"primal_infeasibility_solving": True, "max_iter": 300}}

#: Solvers whose result goes through :func:`~wbqp.control.qp.problem.polish` (first-order methods: with the
#: curvature lambda^2 = 1e-6 of the damping in the task's null space, a solution that is optimal to 1e-7 in the
#: objective can still be 0.5 away in x; their active set is right, and the KKT solve on it is exact).
POLISHED = ("osqp", "proxqp", "scs", "clarabel", "piqp", "ecos", "cvxopt")


#: Solvers whose reported status is checked as well (qpsolvers' ``found``): ProxQP returns its last iterate with
#: PROXQP_PRIMAL_INFEASIBLE, which can be feasible but far from the optimum.
STATUS_CHECKED = ("proxqp",)


class SolveResult(NamedTuple):
    """A backend's answer to one QP: ``x`` the solution, ``ok`` False when the solver reports infeasibility or
    failure (``x`` is then meaningless). Immutable (a named tuple: the cheapest such object to make every tick)."""

    x: np.ndarray
    ok: bool


class Backend(Protocol):
    name: str

    def solve(self, qp: QPData) -> SolveResult:
        """The solution of ``qp`` and whether the solver found one."""


class DaqpDirect:
    """DAQP without the qpsolvers layer: one model per problem shape, updated in place each tick (its workspace is
    allocated once; the previous active set is its warm start). Bounds beyond +-1e30 are none. The models call
    DAQP's C functions from a compiled kernel (:mod:`~wbqp.control.qp.daqp_native`; ``native=False`` or a daqp
    whose layout is not verified: through ``daqp.Model``): the same x either way. A failed update (bounds that
    cross on a warm problem) is a failed solve, as a failed setup is."""

    name = "daqp-direct"

    def __init__(self, primal_tol: float = 1e-10, native: bool = True):
        self.primal_tol = primal_tol
        self.native = native and daqp_native.AVAILABLE
        self._models: dict[tuple[int, int], object] = {}
        self._bufs: dict[tuple[int, int], tuple[np.ndarray, ...]] = {}
        self._blower: dict[tuple[int, int], np.ndarray] = {}
        self._lam = np.zeros(0)
        # id(QPData) -> (the QPData, its model, its stacked limits, its f) of the warm stacked solves (a resolver's
        # level 1 and lower levels)
        self._warm: dict[int, tuple] = {}

    @property
    def multipliers(self) -> np.ndarray:
        """The multipliers of the last solve ([bounds; rows]; nonzero = in DAQP's final working set), a copy."""
        return self._lam.copy()

    def reset(self) -> None:
        """Forget warm starts."""
        self._models.clear()
        self._warm.clear()

    def solve(self, qp: QPData) -> SolveResult:
        warm = self._warm.get(id(qp))
        if warm is not None and warm[0] is qp and warm[2] is qp.stacked and warm[3] is qp.f:
            # the same buffers as a warm solve before (f and both limits the arrays the model holds, _holds): H and
            # A named. DAQP refreshes what H changes (its factor, then v from f, M from A, d from the limits: all
            # read from those arrays, so their new values), and A's flag re-checks the limits and brings back the
            # sense of rows that were zero (the padding that turns real). Measured: the same x, bit for bit, as
            # naming f and bupper too, 0.8 us less a tick cold. H alone is not enough (DAQP 0.11 then keeps a padded
            # row that turns real ignored: a wrong x).
            model = warm[1]
            bl, bu = qp.stacked
            return self._result((qp.f.shape[0], qp.C.shape[0]), model,
                                model.update_solve(_WARM, qp.H, qp.f, qp.C, bu, bl))
        n, m = qp.f.shape[0], qp.C.shape[0]
        key = (n, m)
        model = self._models.get(key)
        if model is not None and m and qp.stacked is not None and self._blower.get(key) is qp.stacked[0] \
                and _holds(qp.stacked[0]):
            # the resolver's buffers, warm: the model holds the lower-limit array it was last given (its address)
            # and reads its new values when the limits are flagged, as bupper does
            bl, bu = qp.stacked
            flag = model.update_solve(_ALL, qp.H, qp.f, qp.C, bu, bl)
            self._forget(model)  # it holds this QP's arrays now, no other's (a backend shared by two resolvers)
            if _holds(qp.f) and _holds(bu):  # the model now holds f and both limits: the warm path
                self._warm[id(qp)] = (qp, model, qp.stacked, qp.f)
            return self._result(key, model, flag)
        bufs = self._bufs.get(key)
        if bufs is None:  # a problem without rows gets one empty row (0 x <= inf): DAQP's update needs one
            mm = max(m, 1)
            bufs = self._bufs[key] = (np.full(n + mm, DAQP_INF), np.full(n + mm, -DAQP_INF),
                                      np.zeros(n + mm, dtype=np.int32), np.zeros((mm, n)))
        bu, bl, sense, C0 = bufs
        if m and qp.stacked is not None:  # the resolver's buffers: DAQP takes +-inf as no bound
            bl, bu = qp.stacked
        else:
            np.minimum(qp.ub, DAQP_INF, out=bu[:n])  # the upper limits are never -inf, the lower never +inf
            np.maximum(qp.lb, -DAQP_INF, out=bl[:n])
            if m:
                np.minimum(qp.cu, DAQP_INF, out=bu[n:])
                np.maximum(qp.cl, -DAQP_INF, out=bl[n:])
        C = qp.C if m else C0
        if model is None:
            model = self._setup(qp.H, qp.f, C, bu, bl, sense)
            if model is None:  # DAQP's setup failed (H not positive definite, bounds that cross): no multipliers
                self._lam = np.zeros(0)
                return SolveResult(np.zeros(n), False)
            self._models[key] = model
            flag = model.update_solve(0, qp.H, qp.f, C, bu, bl)  # as daqp.Model.solve after its setup
        else:
            flag = model.update_solve(_ALL, qp.H, qp.f, C, bu, bl)
        self._blower[key] = bl
        self._forget(model)
        return self._result(key, model, flag)

    def _setup(self, H, f, C, bu, bl, sense):
        """A model set up with this QP, or None when DAQP's setup fails (its answer is then a failed solve, every
        time the shape is met: the next problem may be solvable). A native model whose workspace does not read
        back as laid out turns this backend to the wrapper's (:class:`~wbqp.control.qp.daqp_native.LayoutMismatch`)."""
        args = (H, f, C, bu, bl, sense, self.primal_tol)  # each model makes the contiguous copies it needs
        model = daqp_native.new_model(self.native)
        try:
            ok = model.setup(*args)
        except daqp_native.LayoutMismatch:
            self.native = False
            model = daqp_native.new_model(False)
            ok = model.setup(*args)
        return model if ok else None

    def _result(self, key: tuple[int, int], model, flag: int) -> SolveResult:
        if flag < 0:
            self._drop(key)
        self._lam = model.lam
        return SolveResult(model.x.copy(), flag >= 0)

    def _drop(self, key: tuple[int, int]) -> None:
        """A failed solve can leave a bad working set: the next one of this shape starts cold."""
        self._forget(self._models.pop(key, None))

    def _forget(self, model) -> None:
        """No warm shortcut to ``model`` any more (set up or updated from other buffers, or dropped)."""
        for k in [k for k, w in self._warm.items() if w[1] is model]:
            del self._warm[k]


#: the update masks of DaqpDirect: a warm tick names H and A; the others everything
_WARM = daqp_native.RINV | daqp_native.M
_ALL = daqp_native.RINV | daqp_native.M | daqp_native.V | daqp_native.D


def _holds(a: np.ndarray) -> bool:
    """Whether a model given ``a`` keeps it rather than a copy: C-contiguous, writable, native float64 (daqp.Model
    and the wrapper's model convert a copy of any other array, whose later changes they never see; the warm paths
    read the limits from the array the model was set up with)."""
    return a.dtype == np.float64 and a.flags.c_contiguous and a.flags.writeable


class QpsolversBackend:
    """Any solver of qpsolvers (``solver`` a name of ``qpsolvers.available_solvers``) with the agreement settings
    of :data:`QPSOLVERS_SETTINGS`. Two-sided rows become G x <= h rows; infinite bounds are dropped. A result that
    violates the constraints by more than ``feasibility_tol`` counts as a failure."""

    def __init__(self, solver: str):
        import qpsolvers

        if solver not in qpsolvers.available_solvers:
            raise InputError(f"qpsolvers backend '{solver}' is not installed "
                             f"(installed: {', '.join(qpsolvers.available_solvers)})")
        self._solve_problem, self._Problem = qpsolvers.solve_problem, qpsolvers.Problem
        self.solver = solver
        self.name = f"qpsolvers:{solver}"
        self.settings = dict(QPSOLVERS_SETTINGS.get(solver, {}))
        self.retry = QPSOLVERS_RETRY.get(solver)
        self.feasibility_tol = 1e-6

    def reset(self) -> None:
        """No state."""

    def solve(self, qp: QPData) -> SolveResult:
        """First-order solvers (:data:`POLISHED`) try the whitened QP first (:func:`whitened`: identity Hessian,
        x = M y), then the QP as it is, each with the normal then the retry settings. A feasible result whose active
        set polishes into a certified optimum (:func:`~wbqp.control.qp.problem.polish`) is taken whatever the
        solver's status; else a feasible result is taken only when the solver reports success (for the solvers of
        :data:`STATUS_CHECKED`)."""
        forms: list[tuple[QPData, np.ndarray | None]] = []
        if self.solver in POLISHED:
            w = whitened(qp)
            if w is not None:
                forms.append(w)
        forms.append((qp, None))
        attempts = [self.settings] if self.retry is None else [self.settings, {**self.settings, **self.retry}]
        for form, M in forms:
            args = _qpsolvers_form(form)
            for settings in attempts:
                x, found = self._attempt(form, *args, settings)
                if x is None:
                    continue
                if M is not None:
                    x = M @ x
                if self.solver in POLISHED:
                    xp = polish(qp, x)
                    if xp is not None:
                        return SolveResult(xp, True)
                if found or self.solver not in STATUS_CHECKED:
                    return SolveResult(x, True)
        return SolveResult(np.zeros(qp.n), False)

    def _attempt(self, qp: QPData, G, h, lb, ub, settings: dict) -> tuple[np.ndarray | None, bool]:
        """(x or None when missing, non-finite or infeasible beyond ``feasibility_tol``, the solver's success)."""
        with warnings.catch_warnings(), _quiet_stdout(self.solver == "osqp"):  # failures are reported via ok
            warnings.simplefilter("ignore")
            sol = self._solve_problem(self._Problem(qp.H, qp.f, G, h, lb=lb, ub=ub), solver=self.solver, **settings)
        x = sol.x
        if x is None or not np.all(np.isfinite(x)) or qp.max_violation(x) > self.feasibility_tol:
            return None, False
        return np.asarray(x, dtype=float), bool(sol.found)


def _qpsolvers_form(qp: QPData) -> tuple:
    """(G, h, lb, ub) of qpsolvers for ``qp``: two-sided rows as G x <= h, infinite limits dropped, partial bounds
    as rows."""
    up = np.isfinite(qp.cu)
    lo = np.isfinite(qp.cl)
    G = np.vstack([qp.C[up], -qp.C[lo]]) if qp.C.shape[0] else None
    h = np.concatenate([qp.cu[up], -qp.cl[lo]]) if qp.C.shape[0] else None
    if G is not None and G.shape[0] == 0:
        G = h = None
    bl = np.isfinite(qp.lb)
    bu = np.isfinite(qp.ub)
    lb = ub = None
    if np.all(bl) and np.all(bu):
        lb, ub = qp.lb, qp.ub
    elif np.any(bl) or np.any(bu):
        eye = np.eye(qp.n)
        rows = [eye[bu], -eye[bl]]
        rhs = [qp.ub[bu], -qp.lb[bl]]
        if G is not None:
            rows.insert(0, G)
            rhs.insert(0, h)
        G, h = np.vstack(rows), np.concatenate(rhs)
    return G, h, lb, ub


@contextlib.contextmanager
def _quiet_stdout(enabled: bool):
    """Silence the C library's stdout (OSQP prints "Polishing not needed..." even with verbose off)."""
    if not enabled:
        yield
        return
    sys.stdout.flush()
    saved = os.dup(1)
    devnull = os.open(os.devnull, os.O_WRONLY)
    try:
        os.dup2(devnull, 1)
        with contextlib.redirect_stdout(io.StringIO()):  # and what goes through Python's sys.stdout
            yield
    finally:
        _libc().fflush(None)  # the C library's buffered output goes to /dev/null, not to the restored stdout
        os.dup2(saved, 1)
        os.close(saved)
        os.close(devnull)


@functools.cache
def _libc():
    import ctypes
    import ctypes.util

    return ctypes.CDLL(ctypes.util.find_library("c"))


def installed_qpsolvers() -> list[str]:
    """Names of the installed qpsolvers solvers that take dense problems (sorted)."""
    import qpsolvers

    return sorted(s for s in qpsolvers.available_solvers if s in QPSOLVERS_SETTINGS)


def make_backend(name: str) -> Backend:
    """``daqp-direct`` (default) or ``qpsolvers:<solver>``."""
    if name == "daqp-direct":
        return DaqpDirect()
    if name.startswith("qpsolvers:"):
        return QpsolversBackend(name.split(":", 1)[1])
    raise InputError(f"unknown QP backend {name!r}; expected 'daqp-direct', 'qpsolvers:<solver>' or 'placo'")
