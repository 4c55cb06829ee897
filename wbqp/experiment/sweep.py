"""``wbqp sweep``: a grid over YAML values of an experiment or its controllers, each grid point a full comparison.

``--set KEY=V1,V2,...`` (repeatable) names one axis of the grid; the grid is their product, in the order given.

- **Keys** are dotted paths into the experiment YAML (``simulation.slip.multiplicative``, ``run.goal_tolerance``,
  ``primitives[parabola].dmp.n_bfs``) or, after ``controllers.<label>.``, into that controller's YAML
  (``controllers.qp.tasks[frame].weight``, ``controllers.qp.constraints.base_obstacles.d_i``); ``[N]`` picks a
  list entry by index, ``[NAME]`` the one entry whose ``type`` or ``name`` is NAME. A swept key must be written in
  the YAML (defaults that the file leaves out are not addressable: a typo would otherwise create a key no reader
  looks at); an unknown one is an error naming the file, the key and the closest existing names.
- **Values** are YAML scalars or flow lists (``0.1,0.3,1`` or ``[1,1,1,0,0,0],[2,2,2,0,0,0]``: commas inside
  brackets belong to the value).
- **Before anything runs** every grid point is built and loaded (experiment and controllers, by their own
  parsers), so a bad key or value fails with nothing written.
- **Outputs** (DIR): ``points/<id>/config/`` (the point's experiment, scene and controller YAMLs, as
  :class:`~wbqp.experiment.batch.sources.Sources` writes them: ``wbqp compare points/<id>/config/<exp>.yaml`` re-runs
  it) and the point's comparison in ``points/<id>/`` (summary.csv, runs.csv, report.md, runs/; resumable);
  ``sweep.csv``: one row per grid point and controller, the summary metrics over all its runs (byte-identical
  for a seed); ``sweep_<key>.png``: each metric against each swept value (one line per controller and value of
  the other keys); ``sweep.md``: the table and the figures.
"""

from __future__ import annotations

import copy
import difflib
import itertools
import json
import re
import sys
import tempfile
from collections.abc import Sequence
from dataclasses import dataclass, replace
from pathlib import Path
from typing import Any

import yaml

from wbqp.errors import ConfigError, InputError, WbqpError
from wbqp.experiment.analysis.summary import MEAN_METRICS, RunRecord, csv_text, fmt, summarize
from wbqp.experiment.batch.sources import Sources
from wbqp.experiment.compare import (
    CompareOptions,
    check_engine,
    compare,
    controller_files,
)
from wbqp.io import write_text_atomic

#: metrics of sweep.csv per (point, controller), over all its runs (as in summary.csv: mean, then _std)
TOTAL_COLUMNS = ("runs", "failures", "success_rate", "collisions", "limit_violations", "worst_clearance_m",
                 *(c for m in MEAN_METRICS for c in (m, f"{m}_std")))
#: metrics drawn against each swept value
FIGURE_METRICS = ("success_rate", *MEAN_METRICS)
#: columns of the printed table
PRINTED = ("success_rate", "path_err_mean_mm", "goal_err_mm", "min_clearance_m", "base_share", "peak_jerk")

_PART = re.compile(r"([^\[\]]*)((?:\[[^\[\]]+\])*)")


@dataclass(frozen=True)
class Axis:
    """One ``--set``: the key as written and its values (parsed YAML)."""

    key: str
    values: tuple[Any, ...]


@dataclass
class SweepResult:
    """What a sweep produced: rows of sweep.csv, the files written (relative to ``out``), the printed table."""

    out: Path
    rows: list[dict[str, object]]
    files: list[str]
    header: tuple[str, ...]
    table: list[list[str]]
    ran: int
    skipped: int
    seconds: float


def parse_set(text: str) -> Axis:
    """``KEY=V1,V2,...`` -> :class:`Axis` (values split at commas outside brackets, each read as YAML)."""
    key, sep, rest = text.partition("=")
    key = key.strip()
    if not sep or not key or not rest.strip():
        raise InputError(f"--set: expected KEY=V1,V2,..., got {text!r}")
    values = []
    for item in _split_top(rest):
        try:
            values.append(yaml.safe_load(item))
        except yaml.YAMLError:
            raise InputError(f"--set {key}: cannot read the value {item!r} as YAML") from None
    if any(v is None for v in values):
        raise InputError(f"--set {key}: an empty value in {rest!r}")
    return Axis(key, tuple(values))


def _split_top(text: str) -> list[str]:
    parts, depth, cur = [], 0, ""
    for ch in text:
        depth += {"[": 1, "{": 1, "]": -1, "}": -1}.get(ch, 0)
        if ch == "," and depth == 0:
            parts.append(cur.strip())
            cur = ""
        else:
            cur += ch
    parts.append(cur.strip())
    return parts


def split_key(key: str) -> list[str | int]:
    """``tasks[frame].Wx`` -> ["tasks", "[frame]", "Wx"]; ``goals[0]`` -> ["goals", 0]."""
    out: list[str | int] = []
    for part in key.split("."):
        m = _PART.fullmatch(part)
        if m is None or not m.group(1):
            raise InputError(f"--set: cannot read the key {key!r} (expected names joined by '.', each optionally "
                             "followed by [N] or [NAME])")
        out.append(m.group(1))
        for inner in re.findall(r"\[([^\[\]]+)\]", m.group(2)):
            inner = inner.strip()
            out.append(int(inner) if inner.lstrip("-").isdigit() else f"[{inner}]")
    return out


def set_value(data: dict[str, Any], segments: Sequence[str | int], value: Any, file: str, key: str) -> None:
    """Replace the value at ``segments`` of ``data``; every segment must exist (module doc)."""
    node: Any = data
    walked = ""
    for i, seg in enumerate(segments):
        last = i == len(segments) - 1
        if isinstance(node, dict):
            if not isinstance(seg, str) or seg.startswith("["):
                raise ConfigError(file, key, f"'{walked or '(top)'}' is a mapping: select its keys by name")
            if seg not in node:
                close = difflib.get_close_matches(seg, [str(k) for k in node], n=3)
                hint = f"closest: {', '.join(close)}" if close else f"it has: {', '.join(map(str, node))}"
                raise ConfigError(file, key, f"'{walked or '(top)'}' has no key '{seg}' ({hint}); a swept "
                                             "key must be written in the YAML")
            if last:
                node[seg] = copy.deepcopy(value)
                return
            node, walked = node[seg], f"{walked}.{seg}" if walked else seg
        elif isinstance(node, list):
            index = _list_index(node, seg, file, key, walked)
            if last:
                node[index] = copy.deepcopy(value)
                return
            node, walked = node[index], f"{walked}[{index}]"
        else:
            raise ConfigError(file, key, f"'{walked}' is a value ({node!r}), not a mapping or a list")


def _list_index(node: list, seg: str | int, file: str, key: str, walked: str) -> int:
    if isinstance(seg, int):
        if not -len(node) <= seg < len(node):
            raise ConfigError(file, key, f"'{walked}' has {len(node)} entries, no [{seg}]")
        return seg % len(node)
    if not seg.startswith("["):
        raise ConfigError(file, key, f"'{walked}' is a list: select an entry with [N] or [NAME], not '.{seg}'")
    name = seg[1:-1]
    hits = [i for i, e in enumerate(node) if isinstance(e, dict) and name in (e.get("type"), e.get("name"))]
    if len(hits) != 1:
        names = [str(e.get("name", e.get("type"))) for e in node if isinstance(e, dict)]
        what = f"{len(hits)} entries" if hits else "no entry"
        close = difflib.get_close_matches(name, names, n=3) if not hits else []
        hint = f"closest: {', '.join(close)}; " if close else ""
        raise ConfigError(file, key, f"'{walked}' has {what} of type or name '{name}' ({hint}entries: "
                                     f"{', '.join(names) or 'none'}; use [N] for an index)")
    return hits[0]


def apply(sources: Sources, axis: Axis, value: Any) -> None:
    """Set ``axis.key`` to ``value`` in the experiment or (``controllers.<label>.``) a controller of ``sources``."""
    segments = split_key(axis.key)
    if segments[0] == "controllers":
        label = segments[1] if len(segments) > 2 else None
        if not isinstance(label, str) or label not in sources.controllers:
            raise ConfigError(sources.experiment_file, axis.key,
                              f"controllers.<label>.<key> with a label of {sorted(sources.controllers)}")
        set_value(sources.controllers[label], segments[2:], value, sources.controller_files[label],
                  ".".join(axis.key.split(".")[2:]))
    else:
        set_value(sources.experiment, segments, value, sources.experiment_file, axis.key)


def value_text(value: Any) -> str:
    """A swept value as a table cell: strings as they are, numbers with :func:`fmt`, lists as JSON."""
    if isinstance(value, str):
        return value
    if isinstance(value, (int, float)):
        return fmt(value)
    return json.dumps(value)


def grid(axes: Sequence[Axis]) -> list[tuple[Any, ...]]:
    """Every combination of the axes' values, the first axis slowest."""
    return list(itertools.product(*(a.values for a in axes)))


def _point_id(i: int, n: int) -> str:
    return f"p{i + 1:0{max(2, len(str(n)))}d}"


def _check_point(sources: Sources, label: str) -> None:
    """Load a point's experiment and controllers with their own parsers (in a scratch folder)."""
    from wbqp.control.registry import load_controller
    from wbqp.experiment.spec import load_experiment

    with tempfile.TemporaryDirectory(prefix="wbqp-sweep-") as tmp:
        m = sources.materialize(tmp)
        try:
            exp = load_experiment(m.experiment)
            for path in m.controllers.values():
                load_controller(path, exp.robot)
        except WbqpError as exc:
            raise InputError(f"sweep point {label}: {exc}".replace(tmp, "<point>")) from None


def sweep(experiment_path: str | Path, axes: Sequence[Axis], out: str | Path,
          options: CompareOptions | None = None) -> SweepResult:
    """Run the grid (module doc) and write its outputs into ``out``. ``options`` are those of each point's
    comparison (its ``controllers`` select labels or YAMLs, as for ``wbqp compare``)."""
    import time

    from wbqp.experiment.spec import load_experiment

    opt = options if options is not None else CompareOptions()
    check_engine(opt)
    if not axes:
        raise InputError("sweep: give at least one --set KEY=V1,V2,...")
    keys = [a.key for a in axes]
    if len(set(keys)) != len(keys):
        raise InputError(f"sweep: a key is set twice: {keys}")
    for a in axes:
        texts = [value_text(v) for v in a.values]
        if len(set(texts)) != len(texts):
            raise InputError(f"--set {a.key}: a value is listed twice: {', '.join(texts)}")
    path = Path(experiment_path).resolve()
    exp = load_experiment(path)
    names = list(opt.controllers) if opt.controllers else list(exp.controllers)
    files = controller_files(exp, names)
    base = Sources.read(path, files)
    points = []
    for i, values in enumerate(combos := grid(axes)):
        src = copy.deepcopy(base)
        for axis, v in zip(axes, values, strict=True):
            apply(src, axis, v)
        label = _point_id(i, len(combos))
        setting = ", ".join(f"{a.key}={value_text(v)}" for a, v in zip(axes, values, strict=True))
        _check_point(src, f"{label} ({setting})")
        points.append((label, values, setting, src))
    out_dir = Path(out)
    t0 = time.perf_counter()
    results = []
    with _engine(opt):
        for label, values, setting, src in points:
            if opt.progress:
                print(f"sweep point {label} of {len(points)}: {setting}", file=sys.stderr, flush=True)
            results.append((label, values, _run_point(src, out_dir / "points" / label, opt)))
    rows = []
    for label, values, res in results:
        for total in controller_totals(res.records, list(files)):
            rows.append({"point": label, **{a.key: value_text(v) for a, v in zip(axes, values, strict=True)},
                         **total})
    columns = ("point", *keys, "controller", *TOTAL_COLUMNS)
    write_text_atomic(out_dir / "sweep.csv", csv_text(rows, columns))
    written = ["sweep.csv"]
    if opt.figures:
        from wbqp.experiment.analysis.figures import sweep_figure

        for axis in axes:
            name = f"sweep_{_slug(axis.key)}.png"
            sweep_figure(out_dir / name, axis.key, [value_text(v) for v in axis.values],
                         [k for k in keys if k != axis.key], rows, FIGURE_METRICS)
            written.append(name)
    header = ("point", *keys, "controller", *PRINTED)
    text_cells = ("point", "controller", *keys)
    table = [[str(r[c]) if c in text_cells else fmt(r[c]) for c in header] for r in rows]
    write_text_atomic(out_dir / "sweep.md", _markdown(path, axes, header, table, written[1:]))
    written.append("sweep.md")
    return SweepResult(out_dir, rows, written, header, table, sum(r.stats.ran for _, _, r in results),
                       sum(r.stats.skipped for _, _, r in results), time.perf_counter() - t0)


def _engine(opt: CompareOptions) -> Any:
    """One Ray connection for every grid point (``--engine ray``), else nothing to hold."""
    import contextlib

    if opt.engine != "ray":
        return contextlib.nullcontext()
    from wbqp.experiment.batch.ray_engine import ray_session

    return ray_session(opt.address, opt.workers)


def _run_point(src: Sources, out: Path, opt: CompareOptions) -> Any:
    m = src.materialize(out / "config")
    return compare(m.experiment, out, replace(opt, controllers=tuple(str(p) for p in m.controllers.values()),
                                              figures=False))


def controller_totals(records: Sequence[RunRecord], order: Sequence[str]) -> list[dict[str, object]]:
    """One row per controller: summary.csv's statistics over all its runs (every primitive, goal and trial)."""
    pooled = [replace(r, primitive="all", goal=0) for r in records]
    out = []
    for row in summarize(pooled, order=order):
        out.append({"controller": row["controller"], "runs": row["trials"],
                    **{c: row[c] for c in TOTAL_COLUMNS if c != "runs"}})
    return out


def _slug(key: str) -> str:
    return re.sub(r"[^A-Za-z0-9_]+", "_", key).strip("_")


def _markdown(path: Path, axes: Sequence[Axis], header: Sequence[str], table: Sequence[Sequence[str]],
              figures: Sequence[str]) -> str:
    lines = [f"# Sweep of {path.name}", "",
             *(f"- `{a.key}`: {', '.join(value_text(v) for v in a.values)}" for a in axes), "",
             "Every metric over all runs of a controller at a grid point (sweep.csv has them all, with _std).", "",
             "| " + " | ".join(header) + " |", "|" + "---|" * len(header),
             *("| " + " | ".join(r) + " |" for r in table), ""]
    lines += [f"![{f}]({f})" for f in figures]
    return "\n".join(lines) + "\n"


def sweep_json(result: SweepResult) -> dict[str, Any]:
    """The JSON form of a sweep (``--json``); NaN becomes null."""
    from wbqp.experiment.compare import _clean

    return _clean({"out": str(result.out), "files": result.files, "rows": result.rows, "ran": result.ran,
                   "skipped": result.skipped, "seconds": result.seconds})
