"""The contract of the task-priority QP's terms (SPEC 5): tasks, bound constraints and row constraints.

A **task** says, for the current tick, its weighted residual rows::

    cost_k = || W_k (J_k qd - v_k) ||^2 = || A qd - b ||^2,   A = W_k J_k (m x n),  b = W_k v_k (m,)

(:class:`Objective`). A **constraint** says either simple bounds ``lower <= qd <= upper`` (:class:`Bounds`) or
inequality rows ``G qd <= h`` (:class:`Inequality`). ``qd`` is the QP variable: the public joint velocities
[xdot, ydot, yawdot, arm...] (base in world axes), restricted to the columns ``cols`` of the resolver (all joints,
or the arm joints alone when the base is locked). Units: qd in m/s and rad/s; a task's rows are in its own
velocity units times its weight.

Everything the resolver, the YAML loader and the placo backend need is declared here, on the base classes
:class:`Task`, :class:`BoundConstraint` and :class:`RowConstraint`; each concrete type is one file of this
package that sets ``kind`` (its YAML name) and is registered by subclassing (:data:`TASK_TYPES`,
:data:`CONSTRAINT_TYPES`), so a new type is one new file (imported in ``wbqp/tasks/__init__.py``) and its test:

- ``from_node(node, robot, cols, built)``: the YAML parser of the type (``node`` a :class:`wbqp.config.Node`,
  ``built`` the terms made so far); its errors name the file and the key;
- ``objective(ctx)`` / ``bounds(ctx)`` / ``inequality(ctx)``: the rows of the tick;
- ``reset()`` (a new run), ``set_scene(scene)`` (the known map, for the terms that use one), ``info()`` (scalar
  diagnostics of the tick for the run file, e.g. ``{"d_obs": 0.21}``);
- ``scan_use()`` (the scan monitor a term that reads the base scan needs, and the QP columns to hold on a scan
  fault: :class:`ScanUse`) and ``scan_reach`` (how far from the base the term reads the tick's scan points,
  ``ctx.scan_points``);
- a row constraint's ``max_rows``, ``relaxable`` (the resolver's infeasibility fallback may relax its rows; every
  row constraint section takes ``relaxable: true|false`` in YAML, as placo's ``configure(name, "soft"|"hard")``)
  and ``row_distance()`` ((d_s, s) with the row's distance d = d_s + s h, for the fallback's one-tick cap);
- a task's ``joint_rows`` (True: each row acts on one variable with a constant weight, what placo expresses as a
  joints task), and ``bind_rows(A, b)`` (the resolver's stacked rows of the task's level to write into; the
  default takes over a task's ``_A``/``_b`` buffers, so a task that keeps its rows there needs nothing more).

Results are views into buffers owned by the term (reused every tick): copy them to keep them past the tick. The
terms depend on the robot model and on :class:`TickContext` only, never on the resolvers (``wbqp.control``).
"""

from __future__ import annotations

import abc
import math
from collections.abc import Iterable
from typing import Any, ClassVar, NamedTuple

import numpy as np


class Objective(NamedTuple):
    """Weighted residual rows of a task: cost = ||A qd - b||^2 (A (m, n), b (m,))."""

    A: np.ndarray
    b: np.ndarray


class Bounds(NamedTuple):
    """Simple bounds lower <= qd <= upper (both (n,); -inf / +inf for none)."""

    lower: np.ndarray
    upper: np.ndarray


class Inequality(NamedTuple):
    """Inequality rows G qd <= h (G (r, n), h (r,)); r may be 0."""

    G: np.ndarray
    h: np.ndarray


class ScanUse(NamedTuple):
    """What a term that reads the base scan asks of the resolver (:meth:`Term.scan_use`): the limits of the scan
    monitor it needs (:class:`~wbqp.scan.monitor.ScanMonitor`) and what to do while the scan is unusable (the
    context's ``scan_ok`` False).

    Attributes:
        max_scan_age: a scan older than this [s] is a fault.
        max_invalid: a scan with more than this share of its beams NaN or -inf is a fault.
        hold: the QP variable columns held at zero velocity on a fault (None: none held).
        on_fault: the status reason's words after the fault's ("base stopped").
    """

    max_scan_age: float
    max_invalid: float
    hold: slice | None
    on_fault: str


class TickContext:
    """What tasks and constraints read at one tick. ``robot.update(q)`` has been called for ``q``.

    The tick's data are the resolver input ``inp``'s (a :class:`~wbqp.control.interface.ResolverInput`, or any
    object with its attributes), taken by reference when it is read (:meth:`read`, or setting ``inp``): the caller's
    arrays, not copies, as plain attributes of the context (an attribute the input rebinds after that is not seen
    until the next read): ``q`` believed configuration (nq,), public layout; ``dt`` control period [s]; ``twist`` desired tool
    twist (6,) [m/s; rad/s], world-aligned, at the tool frame origin; ``x_ref``, ``R_ref`` reference tool position
    (3,) [m] and orientation (3, 3), world (odom) frame; ``qd_prev`` previous command (nv,); ``obstacle_points``
    (k, 2) scanner hits in the world (odom) frame [m]; ``scan_angles``, ``scan_ranges`` (B,) the scan's beam angles
    [rad] and ranges [m] (REP 117: +inf no return, -inf too close, NaN invalid).

    Attributes of the context itself:
        robot: the :class:`~wbqp.robots.RobotModel`.
        inp: the tick's resolver input (:meth:`read`).
        scan_ok: False while the scan is unusable (the resolver's scan monitor): the terms reading the scan then
            use what they remember only.
        scan_points: (k, 2) the base scan's points of the tick as the base-obstacle rows use them (the obstacle
            grid's points within ``scan_reach``; world frame [m]), set by the term that makes them (the base damper) for
            the terms after it in precedence (the arm's scan rows); None (each :meth:`read`) until then.
        scan_reach: [m] from the base origin, the farthest any of ``terms`` reads ``scan_points``
            (:attr:`Term.scan_reach`): the producer of the points keeps them that far.
    """

    __slots__ = (
        "R_ref",
        "_inp",
        "dt",
        "obstacle_points",
        "q",
        "qd_prev",
        "robot",
        "scan_angles",
        "scan_ok",
        "scan_points",
        "scan_ranges",
        "scan_reach",
        "twist",
        "x_ref",
    )

    def __init__(self, robot, inp: Any, terms: Iterable[Term] = ()):
        self.robot = robot
        self.scan_ok = True
        self.scan_reach = max((float(t.scan_reach) for t in terms), default=0.0)
        self.read(inp)

    def read(self, inp: Any) -> TickContext:
        """Take the tick's resolver input (its arrays by reference; nothing is copied) and clear ``scan_points``;
        returns self. The scan's attributes an input lacks read as empty (no points, no beams); None holds none."""
        self.inp = inp
        self.scan_points = None
        return self

    @property
    def inp(self) -> Any:
        """The tick's resolver input; setting it takes its attributes (as :meth:`read`, ``scan_points`` kept)."""
        return self._inp

    @inp.setter
    def inp(self, inp: Any) -> None:
        if inp is None:
            self._inp = None
            self.q = self.dt = self.twist = self.x_ref = self.R_ref = self.qd_prev = None
            self.obstacle_points = self.scan_angles = self.scan_ranges = None
            return
        # plain attributes, not properties: the terms read them many times a tick (a property is a Python call);
        # an input without one of these raises AttributeError before anything changed
        self.q, self.dt, self.twist, self.x_ref, self.R_ref, self.qd_prev = (inp.q, inp.dt, inp.twist, inp.x_ref,
                                                                             inp.R_ref, inp.qd_prev)
        self._inp = inp
        try:
            self.obstacle_points, self.scan_angles, self.scan_ranges = (inp.obstacle_points, inp.scan_angles,
                                                                        inp.scan_ranges)
        except AttributeError:  # an input without a scan
            self.obstacle_points = getattr(inp, "obstacle_points", _NO_POINTS)
            self.scan_angles = getattr(inp, "scan_angles", _NO_BEAMS)
            self.scan_ranges = getattr(inp, "scan_ranges", _NO_BEAMS)


_NO_POINTS = np.zeros((0, 2))
_NO_POINTS.setflags(write=False)
_NO_BEAMS = np.zeros(0)
_NO_BEAMS.setflags(write=False)


#: YAML ``type`` of a task -> its class; YAML section name of a constraint -> its class (filled by subclassing)
TASK_TYPES: dict[str, type] = {}
CONSTRAINT_TYPES: dict[str, type] = {}


class Term(abc.ABC):
    """What every task and constraint declares (module docstring). ``kind``: the YAML name (None: not loadable
    from YAML)."""

    kind: ClassVar[str | None] = None
    #: the keys its YAML mapping may hold (checked by :meth:`from_node` implementations through ``check_keys``)
    keys: ClassVar[tuple[str, ...]] = ()
    name: str = ""
    #: [m] from the base origin, the farthest the term reads the context's ``scan_points`` (0: it does not)
    scan_reach: float = 0.0

    def reset(self) -> None:
        """A new run: forget what the term remembers (scan memory...)."""

    def set_scene(self, scene, localised: bool = False) -> None:
        """The known map (a :class:`~wbqp.world.Scene` in the odom frame the controller believes), for the terms
        that use one; the others ignore it. ``localised``: the robot localises in this scene (it is its map, in
        the frame of the believed pose), so its 3-D geometry may stand for what the laser sees of it."""

    def info(self) -> dict[str, float]:
        """Scalar diagnostics of the last tick for the run file (merged by the resolver: the smallest value per
        key)."""
        return {}

    def scan_use(self) -> ScanUse | None:
        """The scan monitor the term needs and its policy on a scan fault (:class:`ScanUse`); None: the term needs
        no monitor."""
        return None

    @classmethod
    def from_node(cls, node, robot, cols: slice, built: list) -> Term | list[Term]:
        """The term(s) a YAML mapping describes (``built``: the terms made before, e.g. a scan source)."""
        raise TypeError(f"{cls.__name__} is not loadable from YAML (it declares no kind)")


class Task(Term):
    """A weighted least-squares task at a priority level (0 = highest): ``objective(ctx) -> Objective``.

    ``weight`` (>= 0) scales the task's rows (cost weight^2 ||...||^2) and may be changed between ticks
    (``task.weight = 2.0``): the setter rebuilds what depends on it (``_weighted``)."""

    priority: int = 0
    _weight: float = 1.0

    @property
    def weight(self) -> float:
        return self._weight

    @weight.setter
    def weight(self, value: float) -> None:
        value = float(value)
        if not (math.isfinite(value) and value >= 0.0):
            raise ValueError(f"task {self.name}: weight must be a finite number >= 0, got {value}")
        self._weight = value
        self._weighted()

    def _weighted(self) -> None:
        """Rebuild the cached rows that depend on ``weight`` (the task's constant parts)."""
    #: each row is w_i (qd_c - v_i) on one variable c with a constant weight w_i (placo: a joints task)
    joint_rows: ClassVar[bool] = False

    def __init_subclass__(cls, **kw):
        super().__init_subclass__(**kw)
        if cls.__dict__.get("kind"):
            TASK_TYPES[cls.kind] = cls

    @abc.abstractmethod
    def objective(self, ctx: TickContext) -> Objective:
        """The task's weighted rows (A, b) at this tick."""

    def bind_rows(self, A: np.ndarray, b: np.ndarray) -> bool:
        """Write the rows into ``A`` (m, n), ``b`` (m,) from now on: views of the resolver's stacked rows of the
        task's level (issue 25: the level's matrix is then assembled without a copy). A task whose rows live in the
        buffers ``_A`` and ``_b`` (written in place every tick and returned by :meth:`objective`, as every task
        here does) takes them over with their content; returns False, and nothing changes, for a task without such
        buffers of that shape (the resolver then copies its rows each tick)."""
        return _take_over(self, ("_A", "_b"), (A, b))


def _take_over(term: Term, names: tuple[str, ...], views: tuple[np.ndarray, ...]) -> bool:
    """The term's buffers ``names`` replaced by ``views`` (a resolver's, of the same shapes), their content copied
    (:meth:`Task.bind_rows`, :meth:`BoundConstraint.bind_bounds`); False, and nothing changed, when one of them is
    missing or of another shape."""
    own = [getattr(term, name, None) for name in names]
    if not all(isinstance(a, np.ndarray) and a.shape == v.shape for a, v in zip(own, views)):
        return False
    for name, a, v in zip(names, own, views):
        v[...] = a
        setattr(term, name, v)
    return True


class Constraint(Term):
    """A hard constraint; ``precedence`` orders the constraints of a YAML file (bounds: the earlier wins where
    two do not meet; rows: their order in the QP)."""

    precedence: ClassVar[int] = 100

    def __init_subclass__(cls, **kw):
        super().__init_subclass__(**kw)
        if cls.__dict__.get("kind"):
            CONSTRAINT_TYPES[cls.kind] = cls


class BoundConstraint(Constraint):
    """A hard constraint given as simple bounds on qd: ``bounds(ctx) -> Bounds``."""

    @abc.abstractmethod
    def bounds(self, ctx: TickContext) -> Bounds:
        """(lower, upper) at this tick."""

    def bind_bounds(self, lower: np.ndarray, upper: np.ndarray) -> bool:
        """Write the bounds into ``lower``, ``upper`` (n,) from now on: views of the resolver's stack of its bounds
        (the resolver then merges them without a copy). A constraint whose bounds live in the buffers ``_lo`` and
        ``_hi`` (returned by :meth:`bounds`, as every bound constraint here does) takes them over with their
        content, and its ``_bounds`` becomes their pair (the one :meth:`bounds` may return every tick); returns
        False, and nothing changes, for one without such buffers of that shape (the resolver then copies its bounds
        each tick, as it does whenever :meth:`bounds` returns other arrays)."""
        if not _take_over(self, ("_lo", "_hi"), (lower, upper)):
            return False
        self._bounds = Bounds(self._lo, self._hi)
        return True


class RowConstraint(Constraint):
    """A hard constraint given as inequality rows G qd <= h, at most ``max_rows`` of them."""

    max_rows: int = 0
    #: the resolver's infeasibility fallback may relax these rows by a slack (YAML ``relaxable``)
    relaxable: bool = False

    @abc.abstractmethod
    def inequality(self, ctx: TickContext) -> Inequality:
        """(G, h) at this tick, at most ``max_rows`` rows."""

    #: ``rows_into(ctx, G, h) -> int``, optional: the tick's rows (those of :meth:`inequality`, with the same effect
    #: on the term) written straight into the first rows of ``G`` (>= max_rows, n) and ``h``, every column of them
    #: (the QP's own rows: the resolver then copies nothing); returns how many. None: the resolver copies the rows
    #: :meth:`inequality` returns.
    rows_into = None

    def row_distance(self) -> tuple[float, float] | None:
        """(d_s, s) when each row's h is a distance's: d = d_s + s h (a velocity damper, s = (d_i - d_s) / xi);
        None for rows without a distance."""
        return None


class DamperInfo:
    """The smallest distance of a damper's tick as its diagnostic ``info_key`` (mixin of the obstacle dampers)."""

    info_key: ClassVar[str] = "d_obs"
    d_min: float = math.inf

    def info(self) -> dict[str, float]:
        return {self.info_key: self.d_min} if math.isfinite(self.d_min) else {}

    def row_distance(self) -> tuple[float, float]:
        """(d_s, 1 / gain): d = d_s + h / gain, the gain of the last tick's rows (``_gain``, set by the damper)."""
        return self.d_s, 1.0 / self._gain


def variable_columns(nv: int, base_locked: bool) -> slice:
    """The columns of the public qd that are QP variables: all ``nv``, or the arm (3..nv) with the base locked."""
    return slice(3, nv) if base_locked else slice(0, nv)


def n_columns(robot, cols: slice) -> int:
    """The number of QP variables of ``cols``."""
    return len(range(*cols.indices(robot.nv)))
