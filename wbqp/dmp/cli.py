"""``wbqp dmp learn | roll | study``: learn a primitive from a demo YAML, roll it out to CSV, run the parameter
study of SPEC section 7. Only argparse at module level; the handlers import numpy and the DMP code."""

from __future__ import annotations

import argparse


def register(subparsers: argparse._SubParsersAction) -> None:
    from wbqp.cli import add_json_flag, add_output_arg, quantity_arg
    from wbqp.ranges import MAX_BFS

    dmp = subparsers.add_parser("dmp", help="Dynamic Movement Primitives: learn, roll out, parameter study")
    sub = dmp.add_subparsers(dest="dmp_command", metavar="SUBCOMMAND", required=True)

    learn = sub.add_parser("learn", help="learn a primitive YAML from a demo YAML")
    learn.add_argument("demo", metavar="DEMO.yaml")
    add_output_arg(learn, "-o", "--output", required=True, metavar="PRIM.yaml")
    learn.add_argument("--n-bfs", type=quantity_arg(integer=True, min=1, max=MAX_BFS), default=50,
                       help="basis functions per dof (default 50)")
    learn.add_argument("--dt", type=quantity_arg("time_step", min=0.0, strict_min=True), default=0.01,
                       help="integration step, s (default 0.01)")
    learn.add_argument("--formulation", choices=("classic", "robust"), default="classic")
    learn.add_argument("--integrator", choices=("euler", "exact"), default="euler")
    learn.add_argument("--name", default=None, help="primitive name (default: the demo file's stem)")
    learn.add_argument("--labels", default="", help="comma-separated labels, e.g. pick,reach")
    add_json_flag(learn)
    learn.set_defaults(func=_learn)

    roll = sub.add_parser("roll", help="roll a primitive out to a CSV (t, one column per dof)")
    roll.add_argument("primitive", metavar="PRIM.yaml")
    add_output_arg(roll, "-o", "--output", required=True, metavar="PATH.csv")
    roll.add_argument("--goal", type=quantity_arg("demo_position"), nargs="+", default=None, metavar="G",
                      help="goal, one value per dof")
    roll.add_argument("--start", type=quantity_arg("demo_position"), nargs="+", default=None, metavar="Y0",
                      help="start, one per dof")
    roll.add_argument("--q-goal", type=quantity_arg(min=-1.0, max=1.0), nargs=4, default=None,
                      metavar=("QX", "QY", "QZ", "QW"),
                      help="orientation goal of a pose primitive (unit quaternion x y z w)")
    roll.add_argument("--tau", type=quantity_arg("time_scale", min=0.0, strict_min=True), default=1.0,
                      help="speed factor, > 1 faster (default 1)")
    roll.add_argument("--dt", type=quantity_arg("time_step", min=0.0, strict_min=True), default=None,
                      help="integration step, s (default: the primitive's)")
    roll.add_argument("--duration", type=quantity_arg("time_scale", min=0.0, strict_min=True), default=1.0,
                      help="run time in phase time (default 1, the demo's; > 1 keeps integrating after it)")
    add_json_flag(roll)
    roll.set_defaults(func=_roll)

    study = sub.add_parser("study", help="the parameter study of SPEC section 7: CSV and PNG figures")
    add_output_arg(study, "-o", "--output", kind="folder", required=True, metavar="DIR")
    study.add_argument("--repeats", type=quantity_arg(integer=True, min=1, max=1000), default=3,
                       help="timing repeats per setting (default 3)")
    add_json_flag(study)
    study.set_defaults(func=_study)


def _learn(args: argparse.Namespace) -> int:
    from pathlib import Path

    from wbqp.cli import emit
    from wbqp.dmp import DiscreteDMP, PoseDMP, load_demo, save_primitive

    demo = load_demo(args.demo)
    labels = [s.strip() for s in args.labels.split(",") if s.strip()]
    kwargs = {"n_bfs": args.n_bfs, "dt": args.dt, "formulation": args.formulation, "integrator": args.integrator,
              "name": args.name or Path(args.demo).stem, "labels": labels, "source": str(args.demo)}
    cls = PoseDMP if demo.orientations is not None else DiscreteDMP
    dmp = cls.from_demo(demo, **kwargs)
    save_primitive(args.output, dmp)
    data = {"output": args.output, "name": kwargs["name"], "kind": "pose" if cls is PoseDMP else "discrete",
            "n_dofs": dmp.n_dofs, "n_bfs": args.n_bfs, "formulation": args.formulation, "samples": demo.n_samples}
    emit(args, data, f"learned '{data['name']}' ({data['kind']}, {dmp.n_dofs} dofs, {args.n_bfs} basis "
                     f"functions, {args.formulation}) from {demo.n_samples} samples -> {args.output}")
    return 0


def _roll(args: argparse.Namespace) -> int:
    import sys

    import numpy as np

    from wbqp.cli import emit
    from wbqp.config import sample_count
    from wbqp.dmp import DiscreteDMP, PoseDMP, load_primitive
    from wbqp.dmp.metrics import rollout_warnings
    from wbqp.errors import InputError
    from wbqp.io import write_text_atomic

    dmp = load_primitive(args.primitive)
    pos = dmp.position if isinstance(dmp, PoseDMP) else dmp
    if args.q_goal is not None and not isinstance(dmp, PoseDMP):
        raise InputError(f"--q-goal needs a pose primitive; {args.primitive} has positions only")
    for flag, values in (("--goal", args.goal), ("--start", args.start)):
        if values is not None and len(values) != pos.n_dofs:
            raise InputError(f"{flag}: expected {pos.n_dofs} values (one per dof of {args.primitive}), "
                             f"got {len(values)}")
    too_long = sample_count(args.duration / args.tau, args.dt or pos.dt, "--duration / --tau / --dt")
    if too_long:
        raise InputError(f"a rollout that fits in memory: {too_long}")
    if isinstance(dmp, PoseDMP):
        roll = dmp.rollout(y0=args.start, goal=args.goal, q_goal=args.q_goal, tau=args.tau, dt=args.dt,
                           duration=args.duration)
        table = np.column_stack((roll.t, roll.y, roll.q))
        extra = ["qx", "qy", "qz", "qw"]
    else:
        roll = dmp.rollout(y0=args.start, goal=args.goal, tau=args.tau, dt=args.dt, duration=args.duration)
        table = np.column_stack((roll.t, roll.y))
        extra = []
    names = pos.dof_names or [f"dof{i}" for i in range(pos.n_dofs)]
    lines = [",".join(["t", *names, *extra])]
    lines += [",".join(format(v, ".17g") for v in row) for row in table]
    write_text_atomic(args.output, "\n".join(lines) + "\n")
    warnings = []
    if isinstance(pos, DiscreteDMP):
        y0 = pos.y0 if args.start is None else np.asarray(args.start, float)
        goal = pos.goal if args.goal is None else np.asarray(args.goal, float)
        warnings = rollout_warnings(pos, roll.y, y0, goal, args.duration)
    for w in warnings:
        print(f"wbqp: warning: {args.primitive}: {w}", file=sys.stderr)
    data = {"output": args.output, "rows": int(table.shape[0]), "columns": lines[0].split(","),
            "final": roll.y[-1].tolist(), "warnings": warnings}
    emit(args, data, f"{table.shape[0]} steps -> {args.output} (final position {np.round(roll.y[-1], 6).tolist()})")
    return 0


def _study(args: argparse.Namespace) -> int:
    from wbqp.cli import emit
    from wbqp.dmp.study import run_study, study_csv, write_study

    rows = run_study(repeats=args.repeats)
    written = write_study(args.output, rows)
    data = {"files": [str(p) for p in written], "rows": [
        {k: getattr(r, k) for k in ("parameter", "value", "err_fwd", "err_rev", "err_max", "learn_ms", "roll_ms")}
        for r in rows]}
    emit(args, data, study_csv(rows) + "\n".join(f"wrote {p}" for p in written))
    return 0
