"""``wbqp bench``: per-tick time and tracking error of wbqp's QP paths against pink and placo."""

from __future__ import annotations

import argparse

#: ``wbqp bench --help`` (plain text: printed as written)
DESCRIPTION = """\
Per-tick time and tracking error of wbqp's default QP path, every installed qpsolvers
backend through wbqp, pink and placo, all on the same problem (a tool target moving
around the robot in a walled room, the base laser's obstacle rows), interleaved tick
by tick in one process. docs/qp.md describes the problem and the figures.

  wbqp bench --robot youbot --steps 3000              print the table
  wbqp bench --json                                   print the result as JSON
  wbqp bench --json bench.json                        write the JSON, print the table
  wbqp bench --breakdown                              add the time of each phase of
                                                      wbqp's default path

A progress bar goes to stderr (--quiet: none). Timings depend on the machine's load."""


def register(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser("bench", help="time the QP resolver against pink and placo on the same problem",
                       description=DESCRIPTION, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--robot", default="youbot", help="built-in robot name or robot YAML (default youbot)")
    p.add_argument("--steps", type=int, default=3000, help="control ticks per method (default 3000)")
    p.add_argument("--seed", type=int, default=0, help="seed of the target's phase (default 0)")
    p.add_argument("--json", nargs="?", const=True, default=False, metavar="OUT",
                   help="write the JSON result to OUT; without OUT print it instead of the table")
    p.add_argument("--quiet", action="store_true", help="no progress bar on stderr")
    p.add_argument("--breakdown", action="store_true",
                   help="also time each phase of wbqp's default path (kinematics, tasks, bounds, rows, solve)")
    p.set_defaults(func=_bench)


def _bench(args: argparse.Namespace) -> int:
    import sys

    from wbqp.bench.runner import format_breakdown, format_results, run_bench, run_breakdown
    from wbqp.cli import emit
    from wbqp.errors import InputError
    from wbqp.io import write_json_atomic

    if args.steps < 10:
        raise InputError(f"--steps: expected an integer >= 10, got {args.steps}")
    progress = None if args.quiet else sys.stderr
    data = run_bench(args.robot, args.steps, seed=args.seed, progress=progress)
    text = format_results(data)
    if args.breakdown:
        data["breakdown"] = run_breakdown(args.robot, args.steps, seed=args.seed, progress=progress)
        text += "\n" + format_breakdown(data["breakdown"])
    if isinstance(args.json, str):
        write_json_atomic(args.json, data)
        args.json = False
    emit(args, data, text)
    return 0
