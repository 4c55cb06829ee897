"""``wbqp bench --config``: the full resolver tick of a shipped configuration on recorded states, against its peers.

The states (:mod:`wbqp.bench.states`: recorded from a seeded run of the experiment, or read from ``--states``) are
replayed in their order through fresh resolvers, each reset with the recorded q0 and given the experiment's scene
as the loop does; every ``solve`` is timed with ``time.perf_counter_ns``. The contenders take turns tick by tick
(the order rotated every tick), so the machine's load hits them alike:

- ``wbqp``: the configuration (every level, task and constraint of it, scan memory, arm rows against the scene);
  its commands and statuses are checked against the recorded ones;
- ``wbqp+phases``: the same configuration with timing wrappers on its parts (:mod:`wbqp.bench.phases`): the
  per-phase breakdown; also checked against the recording;
- ``baseline``: the experiment's baseline controller (the robot's shipped baseline config) on the same inputs;
- ``wbqp-1level`` / ``placo``: the configuration collapsed into one soft level with hard rows (placo has a hard and
  a soft level: every task at priority 0, weighted together instead of lexicographically; the tasks placo cannot
  express, manipulability, dropped), through wbqp's QP and through placo (``backend: placo``);
- ``wbqp-frame`` / ``pink``: the one-level problem "frame task + limits" (the configuration's frame task, its
  velocity and position limits with the base velocity rows, no obstacle rows), through wbqp's QP and through
  pin-pink (FrameTask with the same weights, the same bounds and rows; skipped with a note when pink is missing).

The resolvers all see the recorded inputs, not their own closed loop: only ``wbqp`` reproduces the recorded
commands; placo and pink are compared with wbqp on their problem (max |qd difference|, for information).
"""

from __future__ import annotations

import copy
import gc
import os
import time
from dataclasses import dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING, Any, TextIO

import numpy as np

from wbqp.control.interface import Resolver, ResolverInput, ResolverOutput, Status
from wbqp.errors import ConfigError, InputError, WbqpError

if TYPE_CHECKING:
    from wbqp.control.qp.config import QPParts

#: the limits kept in the "frame task + limits" problem (the constraints' keys of a ``type: qp`` YAML)
LIMIT_KEYS = ("velocity", "joint_position", "acceleration")
#: task types placo's backend cannot express (dropped from the one-level problem)
NOT_IN_PLACO = ("manipulability",)


@dataclass
class Contender:
    """One replayed resolver: its own robot (its own experiment load), input buffer and results."""

    name: str
    problem: str
    resolver: Any
    T: int
    nv: int
    reference: str | None = None  #: the contender of the same problem whose commands this one's are compared with
    phases: Any = None
    inp: ResolverInput | None = None
    ns: np.ndarray = field(init=False)
    cpu_ns: np.ndarray = field(init=False)
    qd: np.ndarray = field(init=False)
    status: np.ndarray = field(init=False)
    reason: list = field(init=False)

    def __post_init__(self):
        self.ns = np.zeros(self.T, np.int64)
        self.cpu_ns = np.zeros(self.T, np.int64)
        self.qd = np.zeros((self.T, self.nv))
        self.status = np.zeros(self.T, int)
        self.reason = [""] * self.T


class _PinkResolver(Resolver):
    """pink's pipeline (:func:`wbqp.bench.runner._pink_step`) behind ``solve`` / ``reset``."""

    name = "pink"

    def __init__(self, robot, parts: QPParts, position_cost: float, orientation_cost: float, frame: str):
        from wbqp.bench.runner import _pink_step

        self._step = _pink_step(robot, parts, position_cost, orientation_cost, frame)

    def reset(self, q0: np.ndarray) -> None:
        """pink keeps no state between ticks."""

    def solve(self, inp: ResolverInput) -> ResolverOutput:
        return ResolverOutput(self._step(inp), Status.OK)


def _load_into(dst: ResolverInput, src: ResolverInput) -> None:
    """Fill a contender's own input buffer with a recorded input, in place where the shapes allow (as the loop
    reuses its buffers); the obstacle points are a new array each tick, as in the loop."""
    dst.t, dst.dt, dst.scan_time = src.t, src.dt, src.scan_time
    for name in ("q", "qd_prev", "twist", "x_ref", "R_ref", "scan_angles", "scan_ranges"):
        a, b = getattr(src, name), getattr(dst, name)
        if b.shape == a.shape:
            np.copyto(b, a)
        else:
            setattr(dst, name, np.array(a, float))
    dst.obstacle_points = src.obstacle_points.copy()


def qp_mapping(config: Path) -> dict:
    """The ``type: qp`` mapping of a controller YAML (an error naming the file otherwise)."""
    from wbqp.config import load_yaml

    node = load_yaml(config)
    if not isinstance(node.data, dict) or node.data.get("type") != "qp":
        raise ConfigError(config, "type", "a 'type: qp' controller config (wbqp bench --config times the QP)")
    return copy.deepcopy(node.data)


def one_level_mapping(data: dict) -> tuple[dict, list[str]]:
    """The configuration collapsed into one soft level (placo's problem; module docstring) and the dropped tasks."""
    d = copy.deepcopy(data)
    tasks, dropped = [], []
    for t in d.get("tasks", []):
        if t.get("type") in NOT_IN_PLACO:
            dropped.append(str(t.get("name", t.get("type"))))
            continue
        tasks.append(dict(t, priority=0))
    d["tasks"] = tasks
    d["backend"] = "daqp-direct"
    d["lm_damping"] = 0.0  # placo's damping is fixed: the one-level problem has no Levenberg-Marquardt term
    return d, dropped


def frame_limits_mapping(data: dict) -> dict:
    """The one-level problem "frame task + limits" of the configuration (pink's problem; module docstring)."""
    d = copy.deepcopy(data)
    frames = [t for t in d.get("tasks", []) if t.get("type") == "frame"]
    if not frames:
        raise InputError("the configuration has no frame task")
    d["tasks"] = [dict(frames[0], priority=0)]
    d["constraints"] = {k: v for k, v in (d.get("constraints") or {}).items() if k in LIMIT_KEYS}
    d["backend"] = "daqp-direct"
    d["lm_damping"] = 0.0  # pink's damping is fixed too
    return d


def _pink_costs(task: dict) -> tuple[float, float] | str:
    """(position cost, orientation cost) of pink's FrameTask for a wbqp frame task (its rows W (J qd - v) with
    W = weight Wx; pink's cost is W itself), or why pink cannot take it."""
    if float(task.get("gain", 0.0)) != 0.0:
        return "the frame task has pose feedback (gain > 0), pink's target would differ"
    Wx = np.asarray(task.get("Wx", [1.0] * 6), float)
    Wx = np.diag(Wx) if Wx.ndim == 1 else Wx
    w = float(task.get("weight", 1.0))
    wp, wo = Wx[0, 0], Wx[3, 3]
    if Wx.shape != (6, 6) or np.any(Wx != np.diag([wp] * 3 + [wo] * 3)):
        return "the frame task's Wx is not diag(wp, wp, wp, wo, wo, wo)"
    return w * wp, w * wo


def build_contenders(exp_path: Path, config: Path, T: int, notes: list[str], phases: bool = True,
                     peers: bool = True) -> list[Contender]:
    """Every contender of the module docstring, each on its own load of the experiment (its own robot)."""
    from wbqp.bench.phases import PhaseTimer
    from wbqp.config import Node
    from wbqp.control.qp.config import qp_from_mapping, qp_parts
    from wbqp.control.registry import controller_path, load_controller
    from wbqp.experiment.spec import load_experiment

    data = qp_mapping(config)

    def fresh():
        return load_experiment(exp_path)

    out: list[Contender] = []
    name = config.name

    def add(cname, problem, resolver, exp, reference=None, timer=None):
        if exp.scene is not None:
            resolver.set_scene(exp.scene, exp.localised_in_scene)
        c = Contender(cname, problem, resolver, T, exp.robot.nv, reference, timer)
        c.inp = ResolverInput(0.0, 0.01, np.zeros(exp.robot.nq), np.zeros(exp.robot.nv), np.zeros(6), np.zeros(3),
                              np.eye(3))
        out.append(c)

    levels = len({int(t.get("priority", 0 if t.get("type") == "frame" else 1)) for t in data.get("tasks", [])})
    desc = f"{name}: {levels} level(s), {len(data.get('tasks', []))} tasks, constraints " + \
        ", ".join(sorted((data.get("constraints") or {}).keys()))
    exp = fresh()
    add("wbqp", desc, load_controller(config, exp.robot)[0], exp, reference="recorded")
    if phases:
        exp = fresh()
        r = load_controller(config, exp.robot)[0]
        timer = PhaseTimer(r)
        add("wbqp+phases", f"{name}, with phase timing wrappers", r, exp, reference="recorded", timer=timer)
        if timer.skipped:
            notes.append("phase wrappers skipped: " + "; ".join(timer.skipped))
    if not peers:
        return out
    exp = fresh()
    try:
        bpath = controller_path("baseline", exp.robot.name, exp.controllers, exp.path.parent)
        add("baseline", Path(bpath).name + " (split + WDLS)", load_controller(bpath, exp.robot)[0], exp)
    except WbqpError as exc:
        notes.append(f"baseline skipped: {exc}")
    one, dropped = one_level_mapping(data)
    how = (f"{name} collapsed to one soft level with hard rows (placo has one soft level: the tasks are weighted "
           "together, not lexicographically)" + (f"; dropped (no placo equivalent): {', '.join(dropped)}"
                                                 if dropped else ""))
    try:
        exp = fresh()
        placo = qp_from_mapping(one, exp.robot, config, backend="placo")
        exp1 = fresh()
        add("wbqp-1level", how, qp_from_mapping(one, exp1.robot, config), exp1)
        add("placo", "the same one-level problem, placo's KinematicsSolver (wbqp's placo backend)", placo, exp,
            reference="wbqp-1level")
        notes.append("placo: " + how)
    except (WbqpError, ImportError) as exc:
        notes.append(f"placo skipped: {exc}")
    fl = frame_limits_mapping(data)
    fl_desc = "frame task + limits (" + ", ".join(fl["constraints"]) + "; base velocity rows), no obstacle rows"
    exp = fresh()
    add("wbqp-frame", fl_desc, qp_from_mapping(fl, exp.robot, config), exp)
    costs = _pink_costs(fl["tasks"][0])
    try:
        import pink  # noqa: F401
    except ImportError:
        costs = "pin-pink is not installed (pip install pin-pink)"
    if isinstance(costs, str):
        notes.append(f"pink skipped: {costs}")
    else:
        exp = fresh()
        parts = qp_parts(Node(fl, config), exp.robot)
        frame = fl["tasks"][0].get("frame", exp.robot.tool_frame)
        add("pink", f"the same frame + limits problem, pink FrameTask (costs {costs[0]:g}, {costs[1]:g}) + DAQP",
            _PinkResolver(exp.robot, parts, costs[0], costs[1], frame), exp, reference="wbqp-frame")
    return out


def replay(states, contenders: list[Contender], progress: TextIO | None = None) -> None:
    """Replay the recorded inputs in order through every contender, interleaved (module docstring)."""
    clock, cpu = time.perf_counter_ns, time.thread_time_ns
    T, n = len(states), len(contenders)
    for c in contenders:
        c.resolver.reset(states.q0.copy())
    bar = None
    if progress is not None:
        from wbqp.experiment.batch.runner import Progress

        bar = Progress(T, progress, label="ticks replayed")
    timers = [c.phases for c in contenders if c.phases is not None]
    gc.collect()
    try:
        for t in timers:
            t.install()
        for k in range(T):
            src = states.inputs[k]
            for j in range(n):
                c = contenders[(j + k) % n]
                inp = c.inp
                _load_into(inp, src)
                solve = c.resolver.solve
                c0 = cpu()
                t0 = clock()
                try:
                    out = solve(inp)
                except Exception as exc:  # noqa: BLE001 - reported as a stopped tick, as the loop does
                    out = ResolverOutput(np.zeros(c.nv), Status.STOPPED, f"resolver error: {type(exc).__name__}")
                t1 = clock()
                c.cpu_ns[k] = cpu() - c0
                c.ns[k] = t1 - t0
                c.qd[k] = out.qd
                c.status[k] = int(out.status)
                c.reason[k] = out.reason
                if c.phases is not None:
                    c.phases.end_tick()
            if bar is not None:
                bar.update()
    finally:
        for t in timers:
            t.remove()


def _stats(ns: np.ndarray) -> dict:
    us = np.asarray(ns, float) / 1e3
    return {"median_us": float(np.median(us)), "p95_us": float(np.percentile(us, 95)),
            "p99_us": float(np.percentile(us, 99)), "max_us": float(us.max()), "mean_us": float(us.mean())}


def quiet_ticks(wall_ns: np.ndarray, cpu_ns: np.ndarray) -> np.ndarray:
    """The ticks whose solve the machine did not interrupt (for long): wall time - the thread's CPU time <=
    5 % of the wall time + 5 us. Their phase times are what the code costs, not the waits for a core (on a loaded
    machine a long phase is interrupted more often, so the medians over all ticks overstate it). Long ticks are
    interrupted more often, so these ticks lean to the short ones."""
    wall, cpu = np.asarray(wall_ns, float), np.asarray(cpu_ns, float)
    return wall - cpu <= 0.05 * wall + 5000.0


def _loadavg() -> str:
    try:
        with open("/proc/loadavg") as fh:
            return fh.read().strip()
    except OSError:
        return " ".join(f"{v:.2f}" for v in os.getloadavg())


def run_config_bench(exp_path: str | Path, config: str, states_file: str | Path | None = None,
                     primitive: str = "1", goal: int = 1, seed: int = 0, ticks: int | None = None,
                     save_states: str | Path | None = None, progress: TextIO | None = None,
                     phases: bool = True, peers: bool = True) -> dict:
    """The benchmark of the module docstring; returns the JSON-ready result."""
    from wbqp.bench.phases import wrapper_overhead_ns
    from wbqp.bench.runner import _machine
    from wbqp.bench.states import load_states, record_states
    from wbqp.control.registry import controller_path
    from wbqp.experiment.spec import load_experiment

    exp_path = Path(exp_path)
    if not exp_path.is_file():
        raise InputError(f"--experiment: {exp_path}: no such file")
    exp = load_experiment(exp_path)
    try:
        cpath = controller_path(config, exp.robot.name, exp.controllers, exp.path.parent)
    except WbqpError as exc:
        raise InputError(f"--config: {exc}") from None
    qp_mapping(cpath)  # a type: qp config, before the recording
    load_start = _loadavg()
    t_start = time.perf_counter()
    if states_file is not None:
        states = load_states(states_file, exp.robot)
        if ticks is not None:
            states = states.head(ticks)
        source = f"loaded from {states_file}"
    else:
        p = exp.select_primitive(primitive)
        g = exp.select_goal(p, goal)
        states = record_states(exp, cpath, primitive=p, goal=g, seed=seed, ticks=ticks, progress=progress)
        source = (f"recorded: {exp.name} primitive {p + 1} ({states.meta['primitive']}), goal {g + 1}, seed {seed}, "
                  f"outcome {states.meta['outcome']}")
    if save_states is not None:
        states.save(save_states)
    notes: list[str] = []
    if states_file is not None and states.meta.get("experiment") not in (None, exp.name):
        notes.append(f"the states were recorded on experiment {states.meta.get('experiment')!r}, replayed with the "
                     f"scene of {exp.name!r}")
    if states_file is not None and Path(str(states.meta.get("config", ""))).name != cpath.name:
        notes.append(f"the states were recorded with {Path(str(states.meta.get('config', ''))).name}, replayed with "
                     f"{cpath.name}: the check against the recording compares two configurations")
    contenders = build_contenders(exp_path, cpath, len(states), notes, phases=phases, peers=peers)
    replay(states, contenders, progress)
    wall = time.perf_counter() - t_start
    by = {c.name: c for c in contenders}
    results = []
    for c in contenders:
        r = {"contender": c.name, "problem": c.problem, **_stats(c.ns),
             "cpu": _stats(c.cpu_ns),
             "status_counts": {s.name.lower(): int(np.count_nonzero(c.status == int(s))) for s in Status}}
        if c.reference == "recorded":
            r["check"] = {"against": "recorded", "max_abs_qd_diff": float(np.abs(c.qd - states.qd).max()),
                          "statuses_equal": int(np.count_nonzero(c.status == states.status)),
                          "reasons_equal": int(sum(a == b for a, b in zip(c.reason, states.reason))),
                          "ticks": len(states)}
        elif c.reference in by:
            ref = by[c.reference]
            d = np.abs(c.qd - ref.qd).max(axis=1)
            r["agreement"] = {"against": ref.name, "max_abs_qd_diff": float(d.max()),
                              "median_abs_qd_diff": float(np.median(d))}
        results.append(r)
    med = {r["contender"]: r["median_us"] for r in results}
    ratios = {}
    for key, a, b in (("wbqp_1level/placo", "wbqp-1level", "placo"), ("pink/wbqp_frame", "pink", "wbqp-frame"),
                      ("wbqp/baseline", "wbqp", "baseline"), ("wbqp/wbqp_1level", "wbqp", "wbqp-1level"),
                      ("wbqp/pink", "wbqp", "pink")):  # the full tick against pink's frame + limits tick (issue 25)
        if a in med and b in med and med[b] > 0:
            ratios[key] = med[a] / med[b]
    wb = next((r for r in results if r["contender"] == "wbqp"), None)
    if wb is not None and wb["median_us"] > 0:
        ratios["wbqp_p99/median"] = wb["p99_us"] / wb["median_us"]  # issue 25: at most 3
    from wbqp.jit import describe

    data = {"machine": dict(_machine(), loadavg_start=load_start, loadavg_end=_loadavg(), jit=describe()),
            "experiment": str(exp_path), "config": str(cpath), "robot": exp.robot.name, "states": source,
            "states_meta": {k: v for k, v in states.meta.items() if k != "file"}, "ticks": len(states),
            "contenders": [c.name for c in contenders], "interleave": "tick by tick, order rotated every tick",
            "results": results, "ratios": ratios, "notes": notes, "wall_s": wall}
    if "wbqp+phases" in by:
        c = by["wbqp+phases"]
        ov = wrapper_overhead_ns()
        calls = float(np.sum([np.sum(x) for x in c.phases.calls])) / max(len(c.phases.calls), 1)
        quiet = quiet_ticks(c.ns, c.cpu_ns)
        data["phases"] = {"contender": "wbqp+phases", "per_tick": c.phases.summary(c.ns, quiet),
                          "quiet_ticks": int(np.count_nonzero(quiet)),
                          "wrapper_overhead_ns_per_call": ov, "wrapped_calls_per_tick": calls,
                          "wrapper_overhead_us_per_tick": ov * calls / 1e3}
    return data


def format_config_bench(data: dict) -> str:
    """The human-readable form of :func:`run_config_bench`'s result."""
    m = data["machine"]
    head = f"  {'contender':12s} {'median us':>10s} {'p95 us':>9s} {'p99 us':>9s} {'max us':>9s} {'mean us':>9s}"
    lines = [(f"wbqp bench --config {Path(data['config']).name} --experiment {data['experiment']}: "
              f"{data['ticks']} ticks, {data['states']}"),
             (f"machine: {m['cpu']}, {m['cores']} cores; /proc/loadavg at start {m['loadavg_start']}, "
              f"at end {m['loadavg_end']}; {m.get('jit', '')}"),
             (f"contenders interleaved {data['interleave']}; wall time of each solve (perf_counter_ns), and the "
              "thread's CPU time (thread_time_ns: without the waits for a core on a loaded machine):"),
             head + f"  {'cpu median':>10s} {'cpu p99':>9s}  ok/degraded/stopped"]
    for r in data["results"]:
        sc, cp = r["status_counts"], r["cpu"]
        lines.append(f"  {r['contender']:12s} {r['median_us']:10.1f} {r['p95_us']:9.1f} {r['p99_us']:9.1f} "
                     f"{r['max_us']:9.1f} {r['mean_us']:9.1f}  {cp['median_us']:10.1f} {cp['p99_us']:9.1f}  "
                     f"{sc['ok']}/{sc['degraded']}/{sc['stopped']}")
    lines.append("problems:")
    lines += [f"  {r['contender']:12s} {r['problem']}" for r in data["results"]]
    lines.append("replay check (commands and statuses against the recording, tolerance 1e-9):")
    for r in data["results"]:
        if "check" in r:
            ch = r["check"]
            ok = ch["max_abs_qd_diff"] <= 1e-9 and ch["statuses_equal"] == ch["ticks"]
            lines.append(f"  {r['contender']:12s} max |qd - recorded| {ch['max_abs_qd_diff']:.3g}, statuses equal "
                         f"{ch['statuses_equal']}/{ch['ticks']}, reasons equal {ch['reasons_equal']}/{ch['ticks']}"
                         f"  {'OK' if ok else 'MISMATCH'}")
    agree = [r for r in data["results"] if "agreement" in r]
    if agree:
        lines.append("same problem, other solver (information, not a check):")
        for r in agree:
            a = r["agreement"]
            lines.append(f"  {r['contender']:12s} vs {a['against']}: max |qd difference| {a['max_abs_qd_diff']:.3g}, "
                         f"median {a['median_abs_qd_diff']:.3g}")
    if data["ratios"]:
        lines.append("ratios of the medians, same run: " + ", ".join(f"{k} {v:.2f}" for k, v in data["ratios"].items()))
    if "phases" in data:
        ph = data["phases"]
        lines.append(f"phases of wbqp+phases (exclusive time per tick; wrappers ~{ph['wrapper_overhead_ns_per_call']:.0f} "
                     f"ns per call x {ph['wrapped_calls_per_tick']:.1f} calls = "
                     f"~{ph['wrapper_overhead_us_per_tick']:.1f} us per tick, included):")
        lines.append(f"  {'phase':48s} {'calls':>6s} {'median us':>10s} {'mean us':>9s}   over the {ph['quiet_ticks']} "
                     "ticks not interrupted (wall - cpu <= 5 % + 5 us): median, mean us")
        for p in ph["per_tick"]:
            lines.append(f"  {p['phase']:48s} {p['calls_per_tick']:6.1f} {p['median_us']:10.1f} {p['mean_us']:9.1f}"
                         f"   {p['median_us_quiet']:10.1f} {p['mean_us_quiet']:9.1f}")
    for n in data["notes"]:
        lines.append(f"note: {n}")
    lines.append("micro problem (one level, one frame task, 8 base rows): wbqp bench without --config")
    return "\n".join(lines)

