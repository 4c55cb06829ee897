"""Per-phase time of a resolver's tick without editing the resolver: timing wrappers on its parts' methods.

:class:`PhaseTimer` looks up, by name, the resolver's ``robot`` (method ``update``), ``backend`` (``solve``),
``tasks`` (each one's ``objective``), ``bounds`` (``bounds``) and ``rows`` (``inequality``); what is missing is
skipped (:attr:`PhaseTimer.skipped` says what). :meth:`PhaseTimer.install` sets each method as an instance attribute
wrapping the bound method (``obj.objective = wrapper``); :meth:`PhaseTimer.remove` deletes those attributes again
(or puts back an instance attribute that was there before), so the objects are as they were.

A wrapper adds its call's *exclusive* time (minus the time of wrapped calls made inside it, e.g. a row constraint
calling ``robot.update``) to its phase for the current tick; :meth:`PhaseTimer.end_tick` closes the tick. Each
wrapper costs a few hundred nanoseconds per call (:func:`wrapper_overhead_ns` measures it); that time lands in
the phase it wraps and in "other".
"""

from __future__ import annotations

import math
import time
from typing import Any

import numpy as np

from wbqp.tasks.base import Term

#: (resolver attribute, method of each object, phase label prefix); a list attribute means "each element"
TARGETS = (("robot", "update", "robot.update"), ("backend", "solve", "backend.solve"),
           ("tasks", "objective", "task"), ("bounds", "bounds", "bounds"), ("rows", "inequality", "rows"))


def _label(prefix: str, obj: Any, many: bool) -> str:
    if not many:
        return prefix
    name = obj.name if isinstance(obj, Term) else None  # a task or constraint; a foreign part is named by its class
    kind = type(obj).__name__
    return f"{prefix} {name} ({kind})" if isinstance(name, str) and name else f"{prefix} {kind}"


def _flatten(value: Any) -> list:
    out = []
    for v in value:
        out.extend(_flatten(v) if isinstance(v, (list, tuple)) else [v])
    return out


class PhaseTimer:
    """Timing wrappers on one resolver's parts (module docstring)."""

    def __init__(self, resolver: Any):
        self.resolver = resolver
        self.labels: list[str] = []
        self.skipped: list[str] = []
        self._targets: list[tuple[Any, str, int]] = []
        seen: set[tuple[int, str]] = set()
        for attr, method, prefix in TARGETS:
            value = getattr(resolver, attr, None)
            if value is None:
                self.skipped.append(f"{attr} (no such attribute)")
                continue
            many = isinstance(value, (list, tuple))
            objs = _flatten(value) if many else [value]
            for obj in objs:
                if not callable(getattr(obj, method, None)):
                    self.skipped.append(f"{attr}: {type(obj).__name__} has no {method}()")
                    continue
                if (id(obj), method) in seen:
                    continue
                seen.add((id(obj), method))
                label = _label(prefix, obj, many)
                while label in self.labels:
                    label += "'"
                self.labels.append(label)
                self._targets.append((obj, method, len(self.labels) - 1))
        self.tick_ns = np.zeros(len(self.labels), np.int64)
        self.tick_calls = np.zeros(len(self.labels), np.int64)
        self.ns: list[np.ndarray] = []
        self.calls: list[np.ndarray] = []
        self._stack: list[int] = []
        self._installed: list[tuple[Any, str, bool, Any]] = []

    @property
    def installed(self) -> bool:
        return bool(self._installed)

    def install(self) -> None:
        """Wrap every target's method (an instance attribute each)."""
        if self._installed:
            return
        for obj, method, idx in self._targets:
            had = method in getattr(obj, "__dict__", {})
            before = obj.__dict__[method] if had else None
            try:
                setattr(obj, method, self._wrapper(getattr(obj, method), idx))
            except (AttributeError, TypeError):  # __slots__, a read-only attribute: not timed
                self.skipped.append(f"{self.labels[idx]} (cannot set an instance attribute)")
                continue
            self._installed.append((obj, method, had, before))

    def remove(self) -> None:
        """Undo :meth:`install`: the objects' methods are their own again."""
        for obj, method, had, before in reversed(self._installed):
            if had:
                setattr(obj, method, before)
            else:
                delattr(obj, method)
        self._installed = []

    def __enter__(self):
        self.install()
        return self

    def __exit__(self, *exc) -> None:
        self.remove()

    def _wrapper(self, fn, idx: int):
        clock, stack, tick_ns, tick_calls = time.perf_counter_ns, self._stack, self.tick_ns, self.tick_calls

        def timed(*args, **kwargs):
            stack.append(0)
            t0 = clock()
            try:
                return fn(*args, **kwargs)
            finally:
                elapsed = clock() - t0
                inner = stack.pop()
                tick_ns[idx] += elapsed - inner
                tick_calls[idx] += 1
                if stack:
                    stack[-1] += elapsed

        timed.__wrapped__ = fn
        return timed

    def end_tick(self) -> None:
        """Keep the current tick's per-phase times and start the next tick at zero."""
        self.ns.append(self.tick_ns.copy())
        self.calls.append(self.tick_calls.copy())
        self.tick_ns[:] = 0
        self.tick_calls[:] = 0
        self._stack.clear()

    def summary(self, total_ns: np.ndarray, quiet: np.ndarray | None = None) -> list[dict]:
        """Per phase over the ticks: calls per tick (mean), median and mean time per tick [us]; then "other" =
        ``total_ns`` (the timed ``solve`` of each tick) minus the phases, and "total". ``quiet`` (bool per tick):
        also the median and mean over those ticks only (``median_us_quiet``, ``mean_us_quiet``)."""
        ns = np.array(self.ns, float).reshape(-1, len(self.labels))
        calls = np.array(self.calls, float).reshape(-1, len(self.labels))
        total = np.asarray(total_ns, float)[:ns.shape[0]]
        cols = [(label, ns[:, j], float(calls[:, j].mean()) if len(calls) else 0.0)
                for j, label in enumerate(self.labels)]
        cols += [("other", total - ns.sum(axis=1), 1.0), ("total", total, 1.0)]
        out = []
        for label, x, c in cols:
            row = {"phase": label, "calls_per_tick": c, "median_us": float(np.median(x) / 1e3) if len(x) else 0.0,
                   "mean_us": float(x.mean() / 1e3) if len(x) else 0.0}
            if quiet is not None:
                xq = x[np.asarray(quiet, bool)[:len(x)]]
                row["median_us_quiet"] = float(np.median(xq) / 1e3) if len(xq) else math.nan
                row["mean_us_quiet"] = float(xq.mean() / 1e3) if len(xq) else math.nan
            out.append(row)
        return out


def wrapper_overhead_ns(calls: int = 2000, repeats: int = 25) -> float:
    """The extra time [ns] of one wrapped call over the bare call (a method doing nothing): the fastest of
    ``repeats`` batches of ``calls`` each, so that a batch the machine's load interrupted does not count."""

    class _Nop:
        def objective(self, ctx):
            return ctx

    obj = _Nop()
    timer = PhaseTimer.__new__(PhaseTimer)
    timer.tick_ns, timer.tick_calls, timer._stack = np.zeros(1, np.int64), np.zeros(1, np.int64), []
    wrapped = timer._wrapper(obj.objective, 0)
    bare = obj.objective
    clock = time.perf_counter_ns
    best = []
    for fn in (bare, wrapped):
        runs = []
        for _ in range(repeats):
            t0 = clock()
            for _ in range(calls):
                fn(None)
            runs.append((clock() - t0) / calls)
        best.append(min(runs))
    return best[1] - best[0]
