"""Recorded resolver inputs for ``wbqp bench --config``: a seeded run of an experiment, every tick's
:class:`~wbqp.control.interface.ResolverInput` with the command and status the resolver returned.

:func:`record_states` runs the experiment's closed loop (the same pieces as
:func:`wbqp.experiment.run.run_experiment`: the controller YAML, the plan, the executor, the seeded simulation
and scanner, :func:`wbqp.control.loop.run_loop`) with the resolver behind a recording proxy: ``reset(q0)`` keeps
q0, each ``solve`` keeps a deep copy of its input taken before the call and a copy of its output. The loop calls
``set_scene`` and ``reset`` on the proxy as it would on the resolver, so the run is the ``wbqp run`` of that
experiment, controller, primitive, goal and seed (cut after ``ticks`` ticks).

States file (``.npz``, :meth:`RecordedStates.save` / :func:`load_states`), T solve calls, P obstacle points in all::

    meta              JSON string: format, robot, experiment, config, primitive, goal, seed, outcome, wbqp version
    q0                (nq,)      the configuration the resolver was reset with
    t, dt, scan_time  (T,)
    q                 (T, nq)
    qd_prev           (T, nv)
    twist             (T, 6)
    x_ref             (T, 3)
    R_ref             (T, 3, 3)
    scan_angles       (B,)       the scanner's beam angles (the same every tick; B = 0 without a scanner)
    scan_ranges       (T, B)
    points            (P, 2)     every tick's obstacle_points, concatenated
    point_offsets     (T + 1,)   tick k's points are points[point_offsets[k]:point_offsets[k + 1]]
    qd                (T, nv)    the command the resolver returned
    status            (T,)       its status (0 ok, 1 degraded, 2 stopped)
    reason            (T,)       its reason (str)
"""

from __future__ import annotations

import copy
import json
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, TextIO

import numpy as np

from wbqp.control.interface import Resolver, ResolverInput, ResolverOutput, Status
from wbqp.errors import ConfigError, InputError
from wbqp.io import atomic_path, read_npz

FORMAT = 1
#: per-tick arrays of the file: key -> trailing shape (``nq``/``nv``/``B`` filled in by :func:`load_states`)
_TICK_KEYS = ("t", "dt", "scan_time", "q", "qd_prev", "twist", "x_ref", "R_ref", "scan_ranges", "qd", "status")


@dataclass
class RecordedStates:
    """A recorded sequence of resolver calls (module docstring): ``inputs[k]`` was given to ``solve`` at call k,
    which returned ``qd[k]``, ``status[k]``, ``reason[k]``; ``q0`` was given to ``reset``."""

    q0: np.ndarray
    inputs: list[ResolverInput]
    qd: np.ndarray
    status: np.ndarray
    reason: list[str]
    meta: dict[str, Any] = field(default_factory=dict)

    def __len__(self) -> int:
        return len(self.inputs)

    def head(self, n: int) -> RecordedStates:
        """The first ``n`` calls (all of them when there are fewer)."""
        return RecordedStates(self.q0, self.inputs[:n], self.qd[:n], self.status[:n], self.reason[:n],
                              dict(self.meta, ticks=min(n, len(self))))

    def save(self, path: str | Path) -> None:
        """Write the states file (module docstring) atomically (:func:`wbqp.io.atomic_path`)."""
        ins = self.inputs
        pts = [i.obstacle_points for i in ins]
        offsets = np.zeros(len(ins) + 1, np.int64)
        offsets[1:] = np.cumsum([p.shape[0] for p in pts])
        angles = ins[0].scan_angles if ins else np.zeros(0)
        with atomic_path(path, suffix=".npz") as tmp, open(tmp, "wb") as fh:
            np.savez_compressed(
                fh, meta=np.array(json.dumps(dict(self.meta, format=FORMAT))), q0=self.q0,
                t=np.array([i.t for i in ins], float), dt=np.array([i.dt for i in ins], float),
                scan_time=np.array([i.scan_time for i in ins], float), q=_stack(ins, "q"),
                qd_prev=_stack(ins, "qd_prev"), twist=_stack(ins, "twist"), x_ref=_stack(ins, "x_ref"),
                R_ref=_stack(ins, "R_ref"), scan_angles=np.asarray(angles, float),
                scan_ranges=_stack(ins, "scan_ranges"), points=np.concatenate(pts) if pts else np.zeros((0, 2)),
                point_offsets=offsets, qd=np.asarray(self.qd, float), status=np.asarray(self.status, np.int8),
                reason=np.array(self.reason, dtype=str))


def _stack(inputs: list[ResolverInput], name: str) -> np.ndarray:
    return np.array([np.asarray(getattr(i, name), float) for i in inputs], float)


def load_states(path: str | Path, robot) -> RecordedStates:
    """Read and check a states file for ``robot`` (module docstring); a wrong file is a
    :class:`~wbqp.errors.ConfigError` naming the file, the key and what was expected."""
    path = Path(path)
    if not path.exists():
        raise InputError(f"--states: {path}: no such file")
    npz = read_npz(path, "a states file written by wbqp bench --save-states")
    data = {}
    for key in ("meta", "q0", "scan_angles", "points", "point_offsets", "reason", *_TICK_KEYS):
        if key not in npz:
            raise ConfigError(path, key, "missing (a states file written by wbqp bench --save-states)")
        data[key] = npz[key]
    try:
        meta = json.loads(str(data["meta"]))
    except ValueError as exc:
        raise ConfigError(path, "meta", f"a JSON mapping: {exc}") from None
    if not isinstance(meta, dict):
        raise ConfigError(path, "meta", f"a JSON mapping, got {type(meta).__name__}")
    if meta.get("format") != FORMAT:
        raise ConfigError(path, "meta", f"format {FORMAT}, got {meta.get('format')!r}")
    if meta.get("robot") != robot.name:
        raise ConfigError(path, "meta", f"states of robot {robot.name!r} (the experiment's), got {meta.get('robot')!r}")
    T = data["t"].shape[0] if data["t"].ndim == 1 else -1
    if T < 1:
        raise ConfigError(path, "t", f"a vector of at least one tick time, got shape {data['t'].shape}")
    B = data["scan_angles"].shape[0] if data["scan_angles"].ndim == 1 else -1
    if B < 0:
        raise ConfigError(path, "scan_angles", f"a vector, got shape {data['scan_angles'].shape}")
    nq, nv = robot.nq, robot.nv
    shapes = {"q0": (nq,), "t": (T,), "dt": (T,), "scan_time": (T,), "q": (T, nq), "qd_prev": (T, nv), "twist": (T, 6),
              "x_ref": (T, 3), "R_ref": (T, 3, 3), "scan_ranges": (T, B), "qd": (T, nv), "status": (T,),
              "point_offsets": (T + 1,), "reason": (T,)}
    for key, shape in shapes.items():
        a = data[key]
        if a.shape != shape:
            raise ConfigError(path, key, f"shape {shape} ({T} ticks, robot {robot.name}), got {a.shape}")
        if key != "reason" and not np.issubdtype(a.dtype, np.number):
            raise ConfigError(path, key, f"numbers, got dtype {a.dtype}")
    for key in ("q0", "dt", "q", "qd_prev", "twist", "x_ref", "R_ref", "qd"):
        if not np.all(np.isfinite(data[key])):
            raise ConfigError(path, key, "finite numbers, got NaN or infinity")
    if np.any(data["dt"] <= 0):
        raise ConfigError(path, "dt", "control periods > 0")
    if not np.all(np.isin(data["status"], [int(s) for s in Status])):
        raise ConfigError(path, "status", f"status codes {[int(s) for s in Status]}")
    pts, off = data["points"], data["point_offsets"]
    if pts.ndim != 2 or pts.shape[1] != 2:
        raise ConfigError(path, "points", f"shape (P, 2), got {pts.shape}")
    if off[0] != 0 or off[-1] != pts.shape[0] or np.any(np.diff(off) < 0):
        raise ConfigError(path, "point_offsets", f"non-decreasing offsets from 0 to {pts.shape[0]} (the points' count)")
    angles = data["scan_angles"].astype(float)
    inputs = []
    for k in range(T):
        inputs.append(ResolverInput(float(data["t"][k]), float(data["dt"][k]), data["q"][k].astype(float),
                                    data["qd_prev"][k].astype(float), data["twist"][k].astype(float),
                                    data["x_ref"][k].astype(float), data["R_ref"][k].astype(float),
                                    pts[off[k]:off[k + 1]].astype(float), angles, data["scan_ranges"][k].astype(float),
                                    float(data["scan_time"][k])))
    meta = dict(meta, file=str(path), ticks=T)
    return RecordedStates(data["q0"].astype(float), inputs, data["qd"].astype(float), data["status"].astype(int),
                          [str(r) for r in data["reason"]], meta)


class _RecordingProxy(Resolver):
    """A resolver that records what the loop gives its inner resolver and what that returns (module docstring)."""

    def __init__(self, inner: Resolver, limit: int, progress=None):
        self.inner, self.name, self.kind = inner, inner.name, inner.kind
        self.limit, self.progress = limit, progress
        self.q0: np.ndarray | None = None
        self.inputs: list[ResolverInput] = []
        self.outputs: list[tuple[np.ndarray, int, str]] = []

    def set_scene(self, scene, localised: bool = False) -> None:
        self.inner.set_scene(scene, localised)

    def reset(self, q0: np.ndarray) -> None:
        self.q0 = np.array(q0, float)
        self.inner.reset(q0)

    def solve(self, inp: ResolverInput) -> ResolverOutput:
        snap = copy.deepcopy(inp)
        try:
            out = self.inner.solve(inp)
        except Exception:
            self._keep(snap, np.zeros_like(inp.q), int(Status.STOPPED), "resolver error")
            raise
        self._keep(snap, np.array(out.qd, float), int(out.status), out.reason)
        return out

    def _keep(self, snap: ResolverInput, qd: np.ndarray, status: int, reason: str) -> None:
        if len(self.inputs) < self.limit:
            self.inputs.append(snap)
            self.outputs.append((qd, status, reason))
            if self.progress is not None:
                self.progress.update()


def record_states(exp, config: str | Path, primitive: int = 0, goal: int = 0, seed: int = 0,
                  ticks: int | None = None, progress: TextIO | None = None) -> RecordedStates:
    """Record the resolver calls of one seeded run of ``exp`` (a loaded experiment) with the controller YAML
    ``config`` (module docstring), at most ``ticks`` of them (None: the whole run). ``progress``: a stream for a
    progress bar over the recorded calls."""
    from wbqp.control.loop import run_loop, tick_count
    from wbqp.control.registry import load_controller
    from wbqp.control.runfile import run_meta
    from wbqp.experiment.plan import plan
    from wbqp.experiment.run import localiser_for
    from wbqp.sim.setup import seeded_simulation

    robot = exp.robot
    resolver, cnode = load_controller(config, robot)
    dt = exp.simulation.dt
    max_time = exp.run.max_time
    total = tick_count(max_time, dt)
    if ticks is not None and ticks < total:
        max_time, total = (ticks - 1) * dt, ticks
    bar = None
    if progress is not None:
        from wbqp.experiment.batch.runner import Progress

        bar = Progress(total, progress, label="ticks recorded")
    proxy = _RecordingProxy(resolver, total, bar)
    if exp.scene is not None:  # as run_experiment does
        proxy.set_scene(exp.scene, exp.localised_in_scene)
    pl = plan(exp, primitive, goal)
    executor = exp.executor_for(cnode.string("type")).build(pl, robot, exp.base)
    sim, scanner = seeded_simulation(robot, exp.simulation, exp.start_of(primitive), exp.scene, seed)
    run = exp.run
    result = run_loop(robot, proxy, executor, sim, scanner, max_time=max_time, scan_every=run.scan_every,
                      end_on_stop=run.end_on_stop, stall_time=run.stall_time, localiser=localiser_for(exp, scanner))
    if bar is not None and bar.done < bar.total:  # the run ended before the tick budget
        bar.total = bar.done
        bar._draw()
    if not proxy.inputs:
        raise InputError(f"{exp.path}: the run made no resolver call (outcome {result.outcome})")
    meta = run_meta(robot, experiment=exp.name, experiment_file=str(exp.path), config=str(config),
                    controller=resolver.name, primitive=exp.primitive(primitive).name,
                    primitive_index=primitive, goal_index=goal, seed=seed, outcome=result.outcome,
                    loop_ticks=result.ticks, ticks=len(proxy.inputs))
    qd = np.array([o[0] for o in proxy.outputs], float)
    return RecordedStates(proxy.q0, proxy.inputs, qd, np.array([o[1] for o in proxy.outputs], int),
                          [o[2] for o in proxy.outputs], meta)
