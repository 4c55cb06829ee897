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

The full resolver tick of a configuration on the states of a seeded experiment run
(wbqp.bench.replay; docs/qp.md "The benchmark of the real work"): the run is recorded
(every resolver input, the scene, q0, the commands and statuses), then replayed in order
through fresh resolvers, interleaved tick by tick: the configuration (checked against
the recorded commands), the same with a per-phase breakdown, the experiment's baseline,
placo and wbqp on the configuration collapsed to one soft level, pink and wbqp on the
frame task + limits:

  wbqp bench --config qp_hsr --experiment experiments/hsr_pick_place.yaml
  wbqp bench --config qp_youbot --experiment experiments/youbot_whole_body.yaml --goal 2
  wbqp bench --config qp_hsr --experiment EXP --ticks 500 --save-states hsr.npz
  wbqp bench --config qp_hsr --experiment EXP --states hsr.npz    replay a saved recording

The base laser's scan matcher (wbqp.bench.localisation; docs/localisation.md "wbqp bench
--matcher"): --steps scans of the robot's laser (noise 1 cm, 40 Hz) along a seeded drive
round a mapped 6 x 5 m room with slip, each matched from the odometry prediction by
wbqp's ScanMatcher, its Localiser and small_gicp's ICP (when installed), interleaved:

  wbqp bench --matcher --robot hsr                    median, p90, p99 per scan, the share
                                                      searched, the ratio to small_gicp

A progress bar goes to stderr (--quiet: none). Timings depend on the machine's load."""


def register(sub: argparse._SubParsersAction) -> None:
    from wbqp.cli import add_output_arg, quantity_arg, seed_arg
    from wbqp.ranges import MAX_SAMPLES

    p = sub.add_parser("bench", help="time the QP resolver against pink and placo on the same problem",
                       description=DESCRIPTION, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--robot", default="youbot", help="built-in robot name or robot YAML (default youbot)")
    p.add_argument("--steps", type=quantity_arg(integer=True, min=10, max=MAX_SAMPLES), default=3000,
                   help="control ticks per method; with --matcher scans (default 3000)")
    p.add_argument("--seed", type=seed_arg, default=0, help="seed of the target's phase; with --matcher of the drive's slip and laser noise (default 0)")
    add_output_arg(p, "--json", nargs="?", const=True, default=False, metavar="OUT",
                   help="write the JSON result to OUT; without OUT print it instead of the table")
    p.add_argument("--quiet", action="store_true", help="no progress bar on stderr")
    p.add_argument("--breakdown", action="store_true",
                   help="also time each phase of wbqp's default path (kinematics, tasks, bounds, rows, solve)")
    p.add_argument("--matcher", action="store_true",
                   help="time the scan matcher and the localiser per scan against small_gicp's ICP (--steps scans)")
    g = p.add_argument_group("the real work (wbqp bench --config ... --experiment ...)")
    g.add_argument("--config", default=None, metavar="CONFIG",
                   help="QP config: qp_youbot | qp_hsr | qp (the robot's default) | a controller YAML path")
    g.add_argument("--experiment", default=None, metavar="EXP", help="experiment YAML whose run gives the states")
    g.add_argument("--states", default=None, metavar="FILE",
                   help="replay these recorded states (.npz from --save-states) instead of recording a run")
    add_output_arg(g, "--save-states", default=None, metavar="FILE", help="write the states used to FILE (.npz)")
    g.add_argument("--primitive", default="1", help="primitive name or number from 1 of the recorded run (default 1)")
    g.add_argument("--goal", type=int, default=1, help="goal number from 1 of the recorded run (default 1)")
    g.add_argument("--ticks", type=quantity_arg(integer=True, min=1, max=MAX_SAMPLES), default=None,
                   help="at most this many ticks (default: the whole run; with --states: every recorded tick)")
    p.set_defaults(func=_bench)


def _bench(args: argparse.Namespace) -> int:
    import sys

    from wbqp.bench.runner import format_breakdown, format_results, run_bench, run_breakdown
    from wbqp.cli import emit
    from wbqp.errors import InputError
    from wbqp.io import write_json_atomic

    if args.matcher:
        return _bench_matcher(args)
    if args.config is not None or args.experiment is not None:
        return _bench_config(args)
    for flag in ("states", "save_states", "ticks"):
        if getattr(args, flag) is not None:
            raise InputError(f"--{flag.replace('_', '-')}: needs --config CONFIG --experiment EXP")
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


def _bench_config(args: argparse.Namespace) -> int:
    import sys

    from wbqp.bench.replay import format_config_bench, run_config_bench
    from wbqp.errors import InputError

    if args.experiment is None:
        raise InputError("--config: needs --experiment EXP.yaml (the states are a run of that experiment)")
    data = run_config_bench(args.experiment, args.config or "qp", states_file=args.states, primitive=args.primitive,
                            goal=args.goal, seed=args.seed, ticks=args.ticks, save_states=args.save_states,
                            progress=None if args.quiet else sys.stderr)
    return _emit_bench(args, data, format_config_bench(data))


def _bench_matcher(args: argparse.Namespace) -> int:
    import sys

    from wbqp.bench.localisation import format_matcher_bench, run_matcher_bench
    from wbqp.errors import InputError

    for flag in ("config", "experiment", "states", "save_states", "ticks"):
        if getattr(args, flag) is not None:
            raise InputError(f"--matcher: does not take --{flag.replace('_', '-')} (the scans are its own drive's)")
    if args.breakdown:
        raise InputError("--matcher: does not take --breakdown")
    data = run_matcher_bench(args.robot, args.steps, seed=args.seed, progress=None if args.quiet else sys.stderr)
    return _emit_bench(args, data, format_matcher_bench(data))


def _emit_bench(args: argparse.Namespace, data: dict, text: str) -> int:
    """Print the bench's ``text`` (or its JSON with ``--json``; ``--json OUT`` writes the file atomically, then
    prints the text)."""
    from wbqp.cli import emit
    from wbqp.io import write_json_atomic

    if isinstance(args.json, str):
        write_json_atomic(args.json, data)
        args.json = False
    emit(args, data, text)
    return 0
