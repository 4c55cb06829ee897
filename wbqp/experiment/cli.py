"""``wbqp run``: one closed-loop run of an experiment with one controller, written to a run file; ``wbqp compare``:
run every controller of an experiment on the same references and noise, write the tables, the report and the
figures; ``wbqp sweep``: a comparison at every point of a grid (docs/control.md, docs/experiment.md)."""

from __future__ import annotations

import argparse


def register(subparsers: argparse._SubParsersAction) -> None:
    from wbqp.cli import add_json_flag, add_output_arg, seed_arg

    p = subparsers.add_parser("run", help="run one experiment goal with one controller in simulation",
                              description="Run one (primitive, goal) of an experiment YAML in the closed loop "
                                          "(reference -> executor -> resolver -> simulator -> scanner) and write "
                                          "the run file (docs/runfile.md).")
    p.add_argument("experiment", help="experiment YAML (docs/control.md)")
    p.add_argument("--controller", default="baseline",
                   help="baseline | qp (the robot's default config of that resolver) | a controller YAML path | "
                        "a shipped config name such as baseline_youbot_production (default: baseline)")
    add_output_arg(p, "-o", "--output", required=True, help="run file to write (.npz)")
    p.add_argument("--goal", type=int, default=1, help="goal number of the primitive, from 1 (default 1)")
    p.add_argument("--primitive", default="1", help="primitive name or number, from 1 (default 1, the first)")
    p.add_argument("--seed", type=seed_arg, default=0, help="seed of the slip and scanner noise (default 0)")
    p.add_argument("--sim", choices=("kinematic", "mujoco"), default=None,
                   help="simulator backend (default: the YAML's simulation.backend, else kinematic; mujoco needs "
                        "wbqp[mujoco])")
    add_json_flag(p)
    p.set_defaults(func=_run)

    p = subparsers.add_parser(
        "compare", help="compare controllers on an experiment (summary.csv, report.md, figures, run files)",
        description="Run every controller x primitive x goal x trial of EXPERIMENT.yaml with the same references "
                    "and noise seeds, in parallel, resumable; write DIR/summary.csv, runs.csv, timing.csv, "
                    "report.md, *.png and runs/*.npz, and print the table.")
    p.add_argument("experiment", help="experiment YAML (see experiments/)")
    add_output_arg(p, "--out", kind="folder", required=True,
                   help="output folder (re-running resumes: finished runs are kept)")
    add_selection_flags(p)
    p.add_argument("--sim", choices=("kinematic", "mujoco"), default=None,
                   help="simulator backend (default: the YAML's simulation.backend, else kinematic; mujoco needs "
                        "wbqp[mujoco])")
    p.add_argument("--no-figures", action="store_true", help="skip the PNG figures")
    p.add_argument("--html", action="store_true", help="also write one meshcat HTML per primitive and goal")
    p.add_argument("--quiet", action="store_true", help="no progress bar")
    add_engine_flags(p)
    add_json_flag(p)
    p.set_defaults(func=_compare)

    s = subparsers.add_parser(
        "sweep", help="a grid over YAML values of an experiment or its controllers, a comparison at each point",
        description="Run a full comparison at every point of the grid given by --set (repeatable), write "
                    "DIR/sweep.csv (one row per grid point and controller), sweep_<key>.png (each metric against "
                    "each swept value), sweep.md and each point's comparison in DIR/points/<id>/ (docs/experiment.md).")
    s.add_argument("experiment", help="experiment YAML (see experiments/)")
    s.add_argument("--set", dest="sets", action="append", required=True, metavar="KEY=V1,V2,...",
                   help="a swept key and its values, e.g. controllers.qp.tasks[frame].weight=0.5,1,2 or "
                        "simulation.slip.multiplicative=0,0.05 (values are YAML; commas inside [] belong to a value)")
    add_output_arg(s, "--out", kind="folder", required=True, help="output folder (re-running resumes every point)")
    add_selection_flags(s)
    s.add_argument("--no-figures", action="store_true", help="skip the PNG figures")
    s.add_argument("--quiet", action="store_true", help="no progress bar")
    add_engine_flags(s)
    add_json_flag(s)
    s.set_defaults(func=_sweep)


def add_selection_flags(p: argparse.ArgumentParser) -> None:
    """The runs of a comparison (compare and sweep): trials, workers, seed, controllers, primitives, goals, slip."""
    from wbqp.cli import quantity_arg, seed_arg
    from wbqp.ranges import MAX_TRIALS

    p.add_argument("--trials", type=quantity_arg(integer=True, min=1, max=MAX_TRIALS), default=None,
                   help="trials per goal (default: the YAML's compare.trials)")
    p.add_argument("--workers", type=quantity_arg(integer=True, min=1, max=MAX_WORKERS), default=None,
                   help="parallel worker processes (default 1; --engine ray: CPUs of the local instance, default "
                        "all)")
    p.add_argument("--seed", type=seed_arg, default=None, help="sweep seed (default: the YAML's compare.seed or 0)")
    p.add_argument("--controllers", default=None,
                   help="comma-separated controller names or YAML paths (default: the YAML's controllers)")
    p.add_argument("--primitives", default=None,
                   help="comma-separated primitive names or numbers, from 1 (default: all)")
    p.add_argument("--goals", default=None, help="comma-separated goal numbers, from 1 (default: all)")
    p.add_argument("--no-slip", action="store_true", help="switch the base slip off")
    p.add_argument("--no-localisation", action="store_true",
                   help="switch the experiment's localisation off: the controller believes odometry")


#: the most worker processes of a comparison
MAX_WORKERS = 1024


def add_engine_flags(p: argparse.ArgumentParser) -> None:
    """``--engine local|ray`` and ``--address`` (compare and sweep)."""
    p.add_argument("--engine", choices=("local", "ray"), default="local",
                   help="local: a process pool (default); ray: Ray tasks (pip install 'wbqp[ray]')")
    p.add_argument("--address", default=None,
                   help="with --engine ray: join this cluster ('auto' or HOST:PORT of `ray start --head`); "
                        "default: start a local Ray instance")


def workers_of(args: argparse.Namespace) -> int:
    """--workers, defaulting to 1 process locally and to every CPU of a local Ray instance."""
    import os

    if args.workers is not None:
        return args.workers
    return 1 if args.engine == "local" else os.cpu_count() or 1


def _csv(text: str | None) -> tuple[str, ...] | None:
    if text is None:
        return None
    items = tuple(s.strip() for s in text.split(",") if s.strip())
    return items or None


def _goals(text: str | None) -> tuple[int, ...] | None:
    from wbqp.errors import InputError

    items = _csv(text)
    if items is None:
        return None
    try:
        return tuple(int(s) for s in items)
    except ValueError:
        raise InputError(f"--goals: expected comma-separated integers, got {text!r}") from None


def _compare(args: argparse.Namespace) -> int:
    from wbqp.cli import emit
    from wbqp.experiment.analysis.report import text_table
    from wbqp.experiment.compare import compare, summary_json

    opts = _options(args, sim=args.sim, html=args.html)
    result = compare(args.experiment, args.out, opts)
    s = result.stats
    text = "\n".join([
        text_table(result.table_header, result.table), "",
        (f"{s.ran} runs in {s.seconds:.1f} s ({s.runs_per_second:.2f} runs/s), {s.skipped} reused, "
        f"{sum(r.failed for r in result.records)} failed with an error; outputs in {result.out}/ "
        f"(summary.csv, timing.csv, report.md, {len(result.files) - 4} figure/HTML files)")])
    emit(args, summary_json(result), text)
    return 0


def _options(args: argparse.Namespace, **extra):
    """The CompareOptions of the flags compare and sweep share (add_selection_flags, add_engine_flags), plus ``extra``."""
    from wbqp.experiment.compare import CompareOptions

    return CompareOptions(trials=args.trials, seed=args.seed, controllers=_csv(args.controllers),
                          primitives=_csv(args.primitives), goals=_goals(args.goals), workers=workers_of(args),
                          no_slip=args.no_slip, no_localisation=args.no_localisation, figures=not args.no_figures, progress=not args.quiet,
                          engine=args.engine, address=args.address, **extra)


def _sweep(args: argparse.Namespace) -> int:
    from wbqp.cli import emit
    from wbqp.experiment.analysis.report import text_table
    from wbqp.experiment.sweep import parse_set, sweep, sweep_json

    axes = [parse_set(text) for text in args.sets]
    opts = _options(args)
    result = sweep(args.experiment, axes, args.out, opts)
    rate = result.ran / result.seconds if result.seconds > 0 else float("nan")
    text = "\n".join([
        text_table(result.header, result.table), "",
        (f"{len(result.rows)} rows ({len(result.rows) // max(1, len({r['controller'] for r in result.rows}))} grid "
         f"points); {result.ran} runs in {result.seconds:.1f} s ({rate:.2f} runs/s), {result.skipped} reused; "
         f"outputs in {result.out}/ ({', '.join(result.files)}; points/<id>/ per grid point)")])
    emit(args, sweep_json(result), text)
    return 0


def _run(args: argparse.Namespace) -> int:
    import sys

    import numpy as np

    from wbqp.cli import emit
    from wbqp.control.runfile import save_run
    from wbqp.dmp.metrics import path_errors
    from wbqp.experiment.run import run_experiment, run_warnings
    from wbqp.experiment.spec import load_experiment

    exp = load_experiment(args.experiment)
    for warning in run_warnings(exp, args.sim):
        print(f"wbqp: warning: {warning}", file=sys.stderr)
    primitive = exp.select_primitive(args.primitive)
    goal = exp.select_goal(primitive, args.goal)
    result, arrays, meta = run_experiment(exp, args.controller, goal=goal, seed=args.seed, primitive=primitive,
                                          backend=args.sim)
    save_run(args.output, arrays, meta)
    ee_true, ee_bel = arrays["ee_true"][:, :3], arrays["ee_believed"][:, :3]
    pe = path_errors(ee_true, arrays["path_planned"])
    summary = {"output": str(args.output), "outcome": result.outcome, "ticks": result.ticks,
               "duration_s": float(arrays["t"][-1]),
               "goal_error_true_mm": 1e3 * float(np.linalg.norm(ee_true[-1] - arrays["goal"])),
               "goal_error_believed_mm": 1e3 * float(np.linalg.norm(ee_bel[-1] - arrays["goal"])),
               "path_error_mm": {"executed_to_planned": 1e3 * pe.forward, "planned_to_executed": 1e3 * pe.reverse,
                                 "hausdorff": 1e3 * pe.hausdorff},
               "s_min_min": float(np.nanmin(arrays["s_min"])) if np.any(np.isfinite(arrays["s_min"])) else None,
               "status_counts": {name: int(np.count_nonzero(arrays["status"] == code))
                                 for code, name in enumerate(("ok", "degraded", "stopped"))},
               "tick_us_median": float(np.median(arrays["tick_us"])), "controller": meta["controller"]}
    text = (f"{args.output}: {result.outcome} after {arrays['t'][-1]:.2f} s ({result.ticks} ticks), "
            f"controller {meta['controller']}\n"
            f"  goal error true {summary['goal_error_true_mm']:.2f} mm, believed "
            f"{summary['goal_error_believed_mm']:.2f} mm\n"
            f"  path error executed->planned {1e3 * pe.forward:.2f} mm, planned->executed {1e3 * pe.reverse:.2f} mm, "
            f"max {1e3 * pe.hausdorff:.2f} mm\n"
            f"  status ok/degraded/stopped {'/'.join(str(v) for v in summary['status_counts'].values())}, "
            f"resolver median {summary['tick_us_median']:.0f} us")
    if "q_believed" in arrays:  # the run localised: its error beside the odometry's drift
        from wbqp.experiment.analysis.metrics import localisation_metrics

        loc = localisation_metrics(arrays["q_true"], arrays["q_believed"], arrays["loc_status"])
        summary["localisation"] = {**loc, "odom_drift_mm": 1e3 * float(np.linalg.norm(
            arrays["q_true"][-1, :2] - arrays["q_odom"][-1, :2]))}
        text += (f"\n  localisation error median {loc['loc_err_median_mm']:.2f} mm, p99 {loc['loc_err_p99_mm']:.2f} "
                 f"mm, final {loc['loc_err_final_mm']:.2f} mm (odometry drift "
                 f"{summary['localisation']['odom_drift_mm']:.2f} mm), {int(loc['loc_fault_ticks'])} fault ticks")
    emit(args, summary, text)
    return 0
