"""The ``wbqp`` command.

Each subpackage contributes its subcommands through a ``cli`` module with ``register(subparsers)``; that module
imports only argparse-level code so that ``wbqp --help`` stays fast, and its handlers import what they need.
A handler receives the parsed arguments and prints through :func:`emit`. Errors a user can cause are
:class:`~wbqp.errors.WbqpError`: printed on one line, exit status 2, no traceback.
"""

from __future__ import annotations

import argparse
import importlib
import json
import math
import os
import sys
from collections.abc import Callable
from typing import Any, NoReturn

from wbqp import __version__
from wbqp.errors import WbqpError
from wbqp.ranges import RANGES

#: Modules that register subcommands, in the order they appear in ``wbqp --help``.
COMMAND_MODULES = (
    "wbqp.robots.cli",  # robot info, robot fk
    "wbqp.sim.cli",  # scan
    "wbqp.sim.map_cli",  # map
    "wbqp.dmp.cli",  # dmp learn, dmp roll, dmp study
    "wbqp.record.cli",  # record, synth-demo
    "wbqp.experiment.cli",  # run, compare, sweep
    "wbqp.viz.cli",  # play
    "wbqp.bench.cli",  # bench
    "wbqp.ros.cli",  # ros controller, ros sim (the nodes need the extra wbqp[ros])
)


def emit(args: argparse.Namespace, data: Any, text: str | None = None) -> None:
    """Print a command's result: JSON with ``--json`` (or when no text form exists), else ``text``."""
    if getattr(args, "json", False) or text is None:
        print(json.dumps(data, indent=None if getattr(args, "json", False) else 2, default=_jsonable))
    else:
        print(text)


def _jsonable(obj: Any) -> Any:
    import numpy as np

    if isinstance(obj, np.ndarray):
        return obj.tolist()
    if isinstance(obj, np.generic):
        return obj.item()
    return str(obj)


def seed_arg(text: str) -> int:
    """argparse type of every ``--seed``: an integer >= 0 (what numpy's generators accept)."""
    try:
        value = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected an integer >= 0, got {text!r}") from None
    if value < 0:
        raise argparse.ArgumentTypeError(f"expected an integer >= 0, got {value}")
    return value


def quantity_arg(quantity: str | None = None, *, integer: bool = False, min: float | None = None,
                 max: float | None = None, strict_min: bool = False) -> Callable[[str], float | int]:
    """An argparse ``type=`` for a numeric flag: a finite number (an integer with ``integer``) within the flag's own
    bounds ``min`` / ``max`` and within the sane range of ``quantity`` (:data:`wbqp.ranges.RANGES`, the table the
    YAML readers use), so that ``wbqp dmp learn --n-bfs 0`` says ``argument --n-bfs: expected an integer >= 1,
    got 0``."""
    kind = "an integer" if integer else "a number"

    def parse(text: str) -> float | int:
        try:
            value: float | int = int(text) if integer else float(text)
        except ValueError:
            raise argparse.ArgumentTypeError(f"expected {kind}, got {text!r}") from None
        if not math.isfinite(value):
            raise argparse.ArgumentTypeError(f"expected a finite number, got {text}")
        if min is not None and (value < min or (strict_min and value <= min)):
            raise argparse.ArgumentTypeError(f"expected {kind} {'>' if strict_min else '>='} {min:g}, got {value:g}")
        if max is not None and value > max:
            raise argparse.ArgumentTypeError(f"expected {kind} <= {max:g} (the limit), got {value:g}")
        if quantity is not None and (why := RANGES[quantity].violation(value)):
            raise argparse.ArgumentTypeError(why)
        return value

    parse.__name__ = quantity or kind
    return parse


def add_output_arg(parser: argparse.ArgumentParser, *flags: str, kind: str = "file", **kwargs: Any) -> None:
    """Add an output option (``-o FILE``, ``--out DIR``, ``--save-states FILE``...) that :func:`main` checks with
    :func:`wbqp.io.check_output` before the command does any work (``kind``: one of :data:`wbqp.io.OUTPUT_KINDS`);
    a value that is not a path (``True`` of ``bench --json`` without OUT) is not checked."""
    action = parser.add_argument(*flags, **kwargs)
    parser.set_defaults(_outputs=(*(parser.get_default("_outputs") or ()), (action.dest, flags[0], kind)))


def check_outputs(args: argparse.Namespace) -> None:
    """Every output declared by :func:`add_output_arg` of the command can be written (InputError otherwise)."""
    outputs = [(flag, value, kind) for dest, flag, kind in getattr(args, "_outputs", ())
               if isinstance(value := getattr(args, dest), str)]
    if outputs:
        from wbqp.io import check_output

        for flag, value, kind in outputs:
            check_output(value, flag, kind)


def add_json_flag(parser: argparse.ArgumentParser) -> None:
    """Every command takes ``--json`` for machine-readable output."""
    parser.add_argument("--json", action="store_true", help="print machine-readable JSON")


class _Parser(argparse.ArgumentParser):
    """argparse with usage errors in the same one-line form as :class:`~wbqp.errors.WbqpError` (exit status 2).

    Subcommand parsers inherit the class, so ``wbqp robot fk youbot --frame`` prints
    ``wbqp: error: robot fk: argument --frame: expected one argument (see wbqp robot fk --help)``; with ``--json``
    the same message is also printed on stdout as a JSON object (:func:`main`).
    """

    def error(self, message: str) -> NoReturn:
        command = self.prog.removeprefix("wbqp").strip()
        where = f"{command}: " if command else ""
        raise _UsageError(f"{where}{message} (see {self.prog} --help)")


class _UsageError(Exception):
    """A usage error found by argparse; :func:`main` prints it like a WbqpError and exits with status 2."""


def _report_error(message: str, status: int, as_json: bool, kind: str = "error") -> None:
    """One line ``wbqp: error: ...`` on stderr; with ``--json`` also ``{"error": ..., "status": ...}`` on stdout."""
    print(f"wbqp: {kind}: {message}" if message else f"wbqp: {kind}", file=sys.stderr)
    if as_json:
        print(json.dumps({"error": message or kind, "kind": kind, "status": status}))


def build_parser() -> argparse.ArgumentParser:
    parser = _Parser(prog="wbqp", description="Whole-body motion of mobile manipulators.")
    parser.add_argument("--version", action="version", version=f"wbqp {__version__}")
    sub = parser.add_subparsers(dest="command", metavar="COMMAND")
    for name in COMMAND_MODULES:
        try:
            module = importlib.import_module(name)
        except ModuleNotFoundError as exc:
            if exc.name is not None and (name == exc.name or name.startswith(exc.name + ".")):
                continue  # that part of wbqp is not installed in this build
            raise
        module.register(sub)
    return parser


def main(argv: list[str] | None = None) -> int:
    """Run one command; returns its exit status (usage errors exit with status 2 through SystemExit)."""
    parser = build_parser()
    as_json = "--json" in (sys.argv[1:] if argv is None else argv)
    try:
        args = parser.parse_args(argv)
    except _UsageError as exc:
        _report_error(str(exc), 2, as_json)
        raise SystemExit(2) from None
    if not getattr(args, "func", None):
        parser.print_help()
        return 2
    as_json = bool(getattr(args, "json", False))
    try:
        check_outputs(args)
        rc = args.func(args)
    except WbqpError as exc:
        _report_error(str(exc), 2, as_json)
        return 2
    except KeyboardInterrupt:
        _report_error("", 130, as_json, "interrupted")
        return 130
    except BrokenPipeError:
        return 0
    except Exception as exc:
        if os.environ.get("WBQP_DEBUG"):
            raise
        _report_error(f"{type(exc).__name__}: {exc} (set WBQP_DEBUG=1 for a traceback)", 1, as_json,
                      "internal error")
        return 1
    return int(rc or 0)


if __name__ == "__main__":
    sys.exit(main())
