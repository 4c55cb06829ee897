"""The benchmark of issue 6: one problem, every solver, interleaved in one process.

Problem (same for every method): the robot's tool frame follows a moving target (a 0.3 m circle with a
0.05 m vertical wave, period 10 s, in front of the base: the base has to move) with v = xd_ref + 5 (x_ref - x)
and w = 5 log3(R0 R^T) (the initial orientation held); end-effector task with position weight 1 and orientation
weight 0.01 (Wx = diag(1, 1, 1, 0.01, 0.01, 0.01)), damping lambda = 1e-3, joint position limits (gain 0.5) and
velocity limits (base in base axes), 8 base-obstacle rows (one per footprint sector, d_s 0.05, d_i 1.5, xi 0.3) from
a 360-degree scan of a walled room. dt = 0.01 s.

Per tick and method, timed: kinematics + build + solve + integrate (q += qd dt). Not timed, shared: the executor
(from wbqp's kinematics of that method's own state) and the scan. The methods run interleaved tick by tick, each on
its own state:

- ``wbqp`` / ``daqp-direct``: the QPResolver's default path;
- ``wbqp-qpsolvers`` / <solver>: the same resolver with each installed qpsolvers solver;
- ``pink``: pin-pink's FrameTask (position cost 1, orientation cost 0.01, target = current pose moved by the
  twist dt), its ``build_ik`` with damping lambda^2, the same limit and obstacle rows appended (G dq <= h dt),
  solved with DAQP through qpsolvers (its fastest solver here);
- ``placo``: placo's KinematicsSolver driven by wbqp's placo backend (the same task description).
"""

from __future__ import annotations

import dataclasses
import math
import os
import platform
import time
from typing import TextIO

import numpy as np
import pinocchio as pin

from wbqp.control.interface import ResolverInput

DT = 0.01
GAIN = 5.0
CONFIG = {
    "damping": 1e-3,
    "tasks": [{"type": "frame", "Wx": [1.0, 1.0, 1.0, 0.01, 0.01, 0.01]}],
    "constraints": {"velocity": {"scale": 1.0}, "joint_position": {"gain": 0.5},
                    "base_obstacles": {"d_s": 0.05, "d_i": 1.5, "xi": 0.3, "sectors": 8, "decay": 0.0,
                                       "reduce": False}},
}
ROOM = {"obstacles": [{"type": "box", "center": [0.3, 1.3, 0.3], "size": [3.2, 0.1, 0.6]},
                      {"type": "box", "center": [0.3, -1.3, 0.3], "size": [3.2, 0.1, 0.6]},
                      {"type": "box", "center": [1.9, 0.0, 0.3], "size": [0.1, 2.7, 0.6]},
                      {"type": "box", "center": [-1.3, 0.0, 0.3], "size": [0.1, 2.7, 0.6]}]}


def target(t: float, x0: np.ndarray, phase: float) -> tuple[np.ndarray, np.ndarray]:
    """Moving target x_ref(t) and its velocity (a 0.3 m circle plus a 0.05 m vertical wave, period 10 s)."""
    w = 2.0 * math.pi / 10.0
    a = w * t + phase
    x = x0 + np.array([0.3 * (math.cos(a) - math.cos(phase)), 0.3 * (math.sin(a) - math.sin(phase)),
                       0.05 * math.sin(2 * a)])
    xd = np.array([-0.3 * w * math.sin(a), 0.3 * w * math.cos(a), 0.1 * w * math.cos(2 * a)])
    return x, xd


class _Method:
    """One benchmarked method: its own state, a timed ``step(inp) -> qd`` and the integration."""

    def __init__(self, method: str, backend: str, robot, q0: np.ndarray, step):
        self.method, self.backend, self.step = method, backend, step
        self.q = q0.copy()
        self.times: list[float] = []
        self.errors: list[float] = []
        self.inp = ResolverInput(0.0, DT, self.q, np.zeros(robot.nv), np.zeros(6), np.zeros(3), np.eye(3))


def _pink_step(robot, parts, position_cost: float = 1.0, orientation_cost: float = 0.01, frame: str | None = None):
    """pink's pipeline on the same problem (module docstring): ``parts`` (:func:`wbqp.control.qp.config.qp_parts`)
    gives the damping, the bounds and the rows; pink's FrameTask on ``frame`` (default the tool frame) with the
    costs of wbqp's W = weight Wx (pink weighs its rows by the cost itself). The step of the input's ``dt``."""
    import pink
    import qpsolvers
    from pink.tasks import FrameTask

    model = robot.pin_model
    config = pink.Configuration(model, model.createData(), robot.to_pin(robot.neutral()).copy())
    frame = frame or robot.tool_frame
    task = FrameTask(frame, position_cost=position_cost, orientation_cost=orientation_cost)
    lam2 = parts.damping ** 2
    from wbqp.control.qp.problem import intersect_bounds
    from wbqp.tasks import TickContext

    ctx = TickContext(robot, None, [*parts.bounds, *parts.rows])
    lo, hi = np.zeros(robot.nv), np.zeros(robot.nv)
    lbp, ubp = np.zeros(model.nv), np.zeros(model.nv)
    vidx = np.array([robot.to_pin_v(e).argmax() for e in np.eye(robot.nv)])

    def step(inp: ResolverInput) -> np.ndarray:
        q, dt = inp.q, inp.dt
        config.update(robot.to_pin(q))
        T = config.get_transform_frame_to_world(frame)
        v = inp.twist
        task.set_target(pin.SE3(pin.exp3(v[3:] * dt) @ T.rotation, T.translation + v[:3] * dt))
        problem = pink.build_ik(config, [task], dt, damping=lam2, limits=[])
        ctx.read(inp)
        lo[:] = -np.inf
        hi[:] = np.inf
        for bc in parts.bounds:  # the same bound code as wbqp's resolver
            intersect_bounds(lo, hi, *bc.bounds(ctx))
        lbp[vidx] = lo * dt
        ubp[vidx] = hi * dt
        rows = [rc.inequality(ctx) for rc in parts.rows]
        if rows:
            G = np.zeros((sum(h.shape[0] for _, h in rows), model.nv))
            G[:, vidx] = np.vstack([G for G, _ in rows])
            problem.G, problem.h = G, np.concatenate([h for _, h in rows]) * dt
        problem.lb, problem.ub = lbp, ubp
        sol = qpsolvers.solve_problem(problem, solver="daqp")
        return robot.from_pin_v(sol.x) / dt

    return step


def run_bench(robot_name: str, steps: int, seed: int = 0, progress: TextIO | None = None) -> dict:
    """Run every method for ``steps`` ticks, interleaved; returns the JSON-ready result. ``progress``: a stream for
    a progress bar over the ticks (none by default)."""
    import qpsolvers

    from wbqp.config import Node
    from wbqp.control.qp.backends import QpsolversBackend, installed_qpsolvers
    from wbqp.control.qp.config import qp_from_mapping, qp_parts
    from wbqp.control.qp.placo_backend import PlacoResolver
    from wbqp.robots import load_robot
    from wbqp.sim import RobotScanner
    from wbqp.world import Scene
    from wbqp.world.footprint import sector_points

    robot = load_robot(robot_name)
    q0 = robot.neutral()
    if "home" in robot.configurations and robot.name == "youbot":
        q0[3:] = [2.95, 1.0, -1.6, 2.2, 2.95]  # arm bent forward, away from the candle singularity
    rng = np.random.default_rng(seed)
    phase = float(rng.uniform(0, 2 * math.pi))
    x0, R0 = robot.frame_pose(q0)
    scan_spec = dataclasses.replace(robot.scanner, angle_min=-math.pi, angle_max=math.pi * (1 - 2 / 360), beams=360)
    scanner = RobotScanner(robot, Scene.from_dict(ROOM), spec=scan_spec)
    scan = scanner.scan(q0)

    methods = []
    default = qp_from_mapping(CONFIG, robot)
    methods.append(_Method("wbqp", "daqp-direct", robot, q0, lambda inp, r=default: r.solve(inp).qd))
    for s in installed_qpsolvers():
        res = qp_from_mapping(CONFIG, robot)
        res.backend = QpsolversBackend(s)
        methods.append(_Method("wbqp-qpsolvers", s, robot, q0, lambda inp, r=res: r.solve(inp).qd))
    pink_parts = qp_parts(Node(CONFIG, None), robot)
    methods.append(_Method("pink", "daqp", robot, q0, _pink_step(robot, pink_parts, 1.0, 0.01)))
    placo = PlacoResolver(robot, qp_parts(Node(CONFIG, None), robot), dt=DT)
    methods.append(_Method("placo", "placo", robot, q0, lambda inp, r=placo: r.solve(inp).qd))

    damper = default.rows[-1]
    shared: list[float] = []
    bar = _progress(steps, progress, "ticks")
    for k in range(steps):
        if bar:
            bar.update()
        t = k * DT
        x_ref, xd_ref = target(t, x0, phase)
        for m in methods:
            x, R = robot.frame_pose(m.q)
            m.errors.append(float(np.linalg.norm(x_ref - x)))
            inp = m.inp
            inp.t = t
            inp.twist[:3] = xd_ref + GAIN * (x_ref - x)
            inp.twist[3:] = GAIN * pin.log3(R0 @ R.T)
            inp.x_ref[:] = x_ref
            scanner.scan(m.q, out=scan)
            pb = scanner.points_in_base(scan)
            pb = pb[~np.isnan(pb[:, 0])]
            c, s = math.cos(m.q[2]), math.sin(m.q[2])
            pw = m.q[:2] + pb @ np.array([[c, s], [-s, c]])
            t0 = time.perf_counter()  # shared, not timed: the scan reduced to one point per footprint sector
            inp.obstacle_points = sector_points(m.q, pw, robot.footprint, damper.d_i, damper.max_rows)
            if m is methods[0]:
                shared.append(time.perf_counter() - t0)
            t0 = time.perf_counter()
            qd = m.step(inp)
            m.q += qd * DT
            m.times.append(time.perf_counter() - t0)
            inp.qd_prev[:] = qd

    results = []
    for m in methods:
        us = np.array(m.times) * 1e6
        err = np.array(m.errors) * 1e3
        results.append({"method": m.method, "backend": m.backend, "median_us": float(np.median(us)),
                        "p95_us": float(np.percentile(us, 95)), "err_mean_mm": float(err.mean()),
                        "err_max_mm": float(err.max())})
    return {"machine": _machine(), "robot": robot.name, "steps": steps, "dt": DT,
            "obstacle_rows": damper.max_rows,
            "scan_points": int(pw.shape[0]), "scan_reduction_median_us": float(np.median(shared) * 1e6), "qpsolvers": qpsolvers.__version__,
            "results": results}


def _machine() -> dict:
    cpu = platform.processor() or platform.machine()
    try:
        with open("/proc/cpuinfo") as fh:
            cpu = next((ln.split(":", 1)[1].strip() for ln in fh if ln.startswith("model name")), cpu)
    except OSError:
        pass
    return {"cpu": cpu, "cores": os.cpu_count(), "python": platform.python_version(), "numpy": np.__version__,
            "load_1min": os.getloadavg()[0]}


def format_results(data: dict) -> str:
    """The human-readable table and the ratios of issue 6."""
    res = data["results"]
    lines = [(f"wbqp bench: {data['robot']}, {data['steps']} ticks, dt {data['dt']} s, "
             f"{data['obstacle_rows']} obstacle rows; {data['machine']['cpu']} (load {data['machine']['load_1min']:.1f})"),
             f"{'method':16s} {'backend':12s} {'median us':>10s} {'p95 us':>10s} {'err mean mm':>12s} {'err max mm':>11s}"]
    for r in res:
        lines.append(f"{r['method']:16s} {r['backend']:12s} {r['median_us']:10.1f} {r['p95_us']:10.1f} "
                     f"{r['err_mean_mm']:12.3f} {r['err_max_mm']:11.3f}")
    by = {r["method"]: r for r in res}
    w = by["wbqp"]["median_us"]
    if "placo" in by:
        lines.append(f"wbqp / placo time: {w / by['placo']['median_us']:.2f} (target <= 2)")
    if "pink" in by:
        lines.append(f"pink / wbqp time: {by['pink']['median_us'] / w:.2f} (target >= 3, issue 25; issue 6 asked 4)")
    lines.append(f"scan ({data['scan_points']} points) -> one point per footprint sector, shared and not timed: "
                 f"{data['scan_reduction_median_us']:.1f} us median")
    return "\n".join(lines)


def _progress(steps: int, stream: TextIO | None, label: str):
    from wbqp.experiment.batch.runner import Progress

    return Progress(steps, stream, label=label) if stream is not None else None


def run_breakdown(robot_name: str, steps: int, seed: int = 0, progress: TextIO | None = None) -> dict:
    """Per-phase time of wbqp's resolver on the benchmark problem (median microseconds per tick): the benchmark's
    loop for the ``wbqp`` method alone (the same target, scan and shared reduction each tick), each tick's ``solve``
    timed whole and per phase by the timing wrappers of :class:`wbqp.bench.phases.PhaseTimer` (``robot.update``,
    each task, bound and row constraint, the backend; "other" = the solve minus the phases), ``tick`` with the
    integration, ``scan_reduction`` outside the tick (the scan to one point per footprint sector, shared)."""
    from wbqp.control.qp.config import qp_from_mapping
    from wbqp.robots import load_robot
    from wbqp.sim import RobotScanner
    from wbqp.world import Scene

    robot = load_robot(robot_name)
    q = robot.neutral()
    if robot.name == "youbot":
        q[3:] = [2.95, 1.0, -1.6, 2.2, 2.95]
    phase = float(np.random.default_rng(seed).uniform(0, 2 * math.pi))
    scanner = RobotScanner(robot, Scene.from_dict(ROOM), spec=dataclasses.replace(
        robot.scanner, angle_min=-math.pi, angle_max=math.pi * (1 - 2 / 360), beams=360))
    return _generic_breakdown(robot, qp_from_mapping(CONFIG, robot), q, scanner, steps, phase, progress)


def _generic_breakdown(robot, res, q: np.ndarray, scanner, steps: int, phase: float,
                       progress: TextIO | None) -> dict:
    """The loop of :func:`run_breakdown` for ``res``."""
    from wbqp.bench.phases import PhaseTimer
    from wbqp.world.footprint import sector_points

    damper = res.rows[-1]
    x0, R0 = robot.frame_pose(q)
    scan = scanner.scan(q)
    inp = ResolverInput(0.0, DT, q, np.zeros(robot.nv), np.zeros(6), np.zeros(3), np.eye(3))
    timer = PhaseTimer(res)
    clock = time.perf_counter_ns
    tick, solve, reduction = np.zeros(steps), np.zeros(steps, np.int64), np.zeros(steps)
    bar = _progress(steps, progress, "ticks")
    res.reset(q)
    with timer:
        for k in range(steps):
            if bar:
                bar.update()
            x_ref, xd_ref = target(k * DT, x0, phase)
            x, R = robot.frame_pose(q)
            inp.twist[:3] = xd_ref + GAIN * (x_ref - x)
            inp.twist[3:] = GAIN * pin.log3(R0 @ R.T)
            inp.x_ref[:] = x_ref
            scanner.scan(q, out=scan)
            pb = scanner.points_in_base(scan)
            pb = pb[~np.isnan(pb[:, 0])]
            c, s = math.cos(q[2]), math.sin(q[2])
            pw = q[:2] + pb @ np.array([[c, s], [-s, c]])
            t0 = clock()
            inp.obstacle_points = sector_points(q, pw, robot.footprint, damper.d_i, damper.max_rows)
            t1 = clock()
            qd = res.solve(inp).qd
            t2 = clock()
            q += qd * DT
            t3 = clock()
            reduction[k], solve[k], tick[k] = t1 - t0, t2 - t1, t3 - t1
            timer.end_tick()
            inp.qd_prev[:] = qd
    med = {p["phase"]: p["median_us"] for p in timer.summary(solve) if p["phase"] != "total"}
    med.update(tick=float(np.median(tick) / 1e3), scan_reduction=float(np.median(reduction) / 1e3))
    return {"robot": robot.name, "steps": steps, "path": "generic", "median_us": med}


def format_breakdown(data: dict) -> str:
    """The per-phase table of :func:`run_breakdown`."""
    lines = [(f"wbqp resolver, per phase ({data['robot']}, {data['steps']} ticks, median us per tick; "
              "timing wrappers on the resolver's parts, wbqp.bench.phases):")]
    w = max([18, *map(len, data["median_us"])])
    lines += [f"  {k:{w}s} {v:8.1f}" for k, v in data["median_us"].items()]
    return "\n".join(lines)
