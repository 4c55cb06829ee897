"""``wbqp play``: replay run files in meshcat, live (a loopback server this command starts and stops) or as an
offline HTML file."""

from __future__ import annotations

import argparse
import sys

from wbqp.cli import add_json_flag, add_output_arg, emit, quantity_arg


def register(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser("play", help="replay a run in meshcat: live viewer or self-contained offline HTML",
                       description="Replay a run file: robot, obstacles, planned path, executed path as a trail, "
                                   "scan hits and goal markers. Live by default (prints the viewer URL and serves "
                                   "until Ctrl-C); --html writes one offline file instead.")
    p.add_argument("run", help="run file (.npz) written by wbqp run / wbqp compare")
    p.add_argument("--compare", metavar="OTHER", help="a second run of the same experiment, drawn translucent "
                                                      "with its paths in a second colour")
    add_output_arg(p, "--html", metavar="OUT", help="write an offline HTML replay to OUT (no server)")
    p.add_argument("--speed", type=quantity_arg(min=1e-3, max=1e3), default=1.0,
                   help="playback speed factor (default 1)")
    src = p.add_mutually_exclusive_group()
    src.add_argument("--ground-truth", dest="source", action="store_const", const="ground-truth",
                     help="draw the true configuration q_true and ee_true (default)")
    src.add_argument("--odometry", dest="source", action="store_const", const="odometry",
                     help="draw what the controller believed: q_odom and ee_believed")
    p.add_argument("--hold", type=quantity_arg("duration"), default=None, metavar="S",
                   help="live mode: stop after S seconds instead of waiting for Ctrl-C")
    p.set_defaults(source="ground-truth", func=_play)
    add_json_flag(p)


def _play(args: argparse.Namespace) -> int:
    from wbqp.viz.playback import load_playback

    runs = [load_playback(args.run, args.source)]
    if args.compare:
        runs.append(load_playback(args.compare, args.source))
    warnings = [w for r in runs for w in r.warnings]
    if args.compare:
        warnings += compare_warnings(runs[0], runs[1])
    for w in warnings:
        print(f"wbqp: warning: {w}", file=sys.stderr)
    if args.html:
        from wbqp.viz.html import write_html

        info = write_html(runs, args.html, speed=args.speed, source=args.source)
        info["warnings"] = warnings
        text = (f"wrote {info['html']} ({info['bytes'] / 1e6:.2f} MB, {info['duration']:.1f} s run, "
                f"{info['frames']} frames, {len(runs)} run(s))")
        emit(args, info, text)
        return 0
    from wbqp.viz.live import play_live

    def ready(url: str, pid: int, summary: object) -> None:
        emit(args, {"url": url, "server_pid": pid, "runs": [r.name for r in runs], "warnings": warnings},
             f"meshcat viewer: {url}  (server pid {pid}; Ctrl-C to stop)")
        sys.stdout.flush()

    result = play_live(runs, speed=args.speed, hold=args.hold, on_ready=ready)
    if not args.json:
        print(f"stopped the meshcat server ({result['stopped_by']})", file=sys.stderr)
    return 0


def compare_warnings(a, b) -> list[str]:
    """Why two runs drawn together (``--compare``) may not be comparable: another robot, another experiment, another
    primitive or goal (the experiment's keys from the run files' meta; a key missing in either file is skipped)."""
    pairs = [("robot", a.robot, b.robot)]
    pairs += [(key, a.meta.get(key), b.meta.get(key)) for key in ("experiment", "primitive")]
    goals = [r.meta.get("goal_index") for r in (a, b)]
    pairs.append(("goal (numbered from 1)", *(g + 1 if isinstance(g, int) else None for g in goals)))
    return [f"--compare: the two runs differ in {what}: {a.name} has {va!r}, {b.name} has {vb!r}"
            for what, va, vb in pairs if va is not None and vb is not None and va != vb]
