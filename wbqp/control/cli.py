"""``wbqp run``: one closed-loop run of an experiment with one controller, written to a run file."""

from __future__ import annotations

import argparse


def register(subparsers: argparse._SubParsersAction) -> None:
    from wbqp.cli import add_json_flag

    p = subparsers.add_parser("run", help="run one experiment goal with one controller in simulation",
                              description="Run one (primitive, goal) of an experiment YAML in the closed loop "
                                          "(reference -> executor -> resolver -> simulator -> scanner) and write "
                                          "the run file (docs/runfile.md).")
    p.add_argument("experiment", help="experiment YAML (docs/control.md)")
    p.add_argument("--controller", default="baseline",
                   help="baseline | qp (the robot's default config of that resolver) | a controller YAML path | "
                        "a shipped config name such as baseline_youbot_production (default: baseline)")
    p.add_argument("-o", "--output", required=True, help="run file to write (.npz)")
    p.add_argument("--goal", type=int, default=1, help="goal number of the primitive, from 1 (default 1)")
    p.add_argument("--primitive", default="1", help="primitive name or number, from 1 (default 1, the first)")
    p.add_argument("--seed", type=int, default=0, help="seed of the slip and scanner noise (default 0)")
    p.add_argument("--sim", choices=("kinematic", "mujoco"), default=None,
                   help="simulator backend (default: the YAML's simulation.backend, else kinematic; mujoco needs "
                        "wbqp[mujoco])")
    add_json_flag(p)
    p.set_defaults(func=_run)


def _run(args: argparse.Namespace) -> int:
    import numpy as np

    from wbqp.cli import emit
    from wbqp.control.experiment import load_experiment, run_experiment
    from wbqp.control.runfile import save_run
    from wbqp.dmp.metrics import path_errors
    from wbqp.errors import InputError

    if args.seed < 0:
        raise InputError(f"--seed: expected an integer >= 0, got {args.seed}")
    exp = load_experiment(args.experiment)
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
    emit(args, summary, text)
    return 0
