"""``wbqp bench --robot youbot --steps 3000 [--json [OUT]]``: per-tick time and tracking error of wbqp's default QP
path, every wbqp qpsolvers backend, pink and placo on the same problem (see :mod:`wbqp.bench.runner`).

``--breakdown`` adds the per-phase time of wbqp's default path (:func:`wbqp.bench.runner.run_breakdown`).
``--json OUT`` writes the result to OUT (atomically) and prints the table; a bare ``--json`` prints the JSON
instead of the table (the ``--json`` of every wbqp command, with the issue's optional file argument).
"""

from __future__ import annotations

import argparse


def register(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser("bench", help="time the QP resolver against pink and placo on the same problem",
                       description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--robot", default="youbot", help="built-in robot name or robot YAML (default youbot)")
    p.add_argument("--steps", type=int, default=3000, help="control ticks per method (default 3000)")
    p.add_argument("--seed", type=int, default=0, help="seed of the target's phase (default 0)")
    p.add_argument("--json", nargs="?", const=True, default=False, metavar="OUT",
                   help="write the JSON result to OUT; without OUT print it instead of the table")
    p.add_argument("--breakdown", action="store_true",
                   help="also time each phase of wbqp's default path (kinematics, tasks, bounds, rows, solve)")
    p.set_defaults(func=_bench)


def _bench(args: argparse.Namespace) -> int:
    from wbqp.bench.runner import format_breakdown, format_results, run_bench, run_breakdown
    from wbqp.cli import emit
    from wbqp.errors import InputError
    from wbqp.io import write_json_atomic

    if args.steps < 10:
        raise InputError(f"--steps: expected an integer >= 10, got {args.steps}")
    data = run_bench(args.robot, args.steps, seed=args.seed)
    text = format_results(data)
    if args.breakdown:
        data["breakdown"] = run_breakdown(args.robot, args.steps, seed=args.seed)
        text += "\n" + format_breakdown(data["breakdown"])
    if isinstance(args.json, str):
        write_json_atomic(args.json, data)
        args.json = False
    emit(args, data, text)
    return 0
