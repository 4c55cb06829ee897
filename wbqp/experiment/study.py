"""The DMP parameter study as an experiment (``experiments/dmp_parameter_study.yaml``, SPEC 7): path error vs
n_bfs, dt and tau for each DMP formulation, through :func:`wbqp.dmp.study.run_study` (the SPEC 7 grid,
:data:`wbqp.dmp.study.SETTINGS`). No robot and no controller: ``wbqp compare`` writes

- ``summary.csv``: formulation, parameter, value, err_fwd, err_rev, err_max (the demo's units, [0, 1]); byte-stable;
- ``timing.csv``: learn and rollout times [ms] (wall clock, not reproducible);
- ``report.md``: the table per parameter and a verdict (best setting, where the error grows, classic vs robust);
- ``<formulation>/``: the study's own CSV and figures (:func:`wbqp.dmp.study.write_study`).

YAML::

    name: dmp_parameter_study
    study:
      formulations: [classic, robust]
"""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path
from typing import Any

from wbqp.config import Node
from wbqp.experiment.analysis.report import markdown_table
from wbqp.experiment.analysis.summary import csv_text
from wbqp.io import write_text_atomic

STUDY_COLUMNS = ("experiment", "formulation", "parameter", "value", "err_fwd", "err_rev", "err_max")
STUDY_TIMING_COLUMNS = ("experiment", "formulation", "parameter", "value", "learn_ms", "roll_ms")
STUDY_HEADER = ("formulation", "parameter", "value", "E(P, demo)", "E(demo, P)", "Hausdorff")


#: the keys of a DMP-study YAML, top level and ``study:``
TOP_KEYS = ("name", "description", "study")
STUDY_KEYS = ("formulations",)


def study_formulations(node: Node) -> list[str]:
    """The formulations a DMP-study YAML asks for; every key checked (unknown ones are errors)."""
    node.check_keys(TOP_KEYS)
    study = node.child("study")
    study.check_keys(STUDY_KEYS)
    forms = study.strings("formulations", ["classic", "robust"])
    for f in forms:
        if f not in ("classic", "robust"):
            raise study.error("formulations", f"a list of 'classic' / 'robust', got {f!r}")
    return forms


def run_dmp_study(node: Node, out: Path) -> tuple[list[dict[str, Any]], list[dict[str, Any]], list[str]]:
    """Run the study for every formulation of the YAML; write the files; return (rows, timing rows, files)."""
    from wbqp.dmp.study import run_study, write_study

    name = node.string("name", "dmp_parameter_study")
    rows, timing, files = [], [], []
    for form in study_formulations(node):
        result = run_study(repeats=1, formulation=form)
        for r in result:
            key = {"experiment": name, "formulation": form, "parameter": r.parameter, "value": r.value}
            rows.append({**key, "err_fwd": r.err_fwd, "err_rev": r.err_rev, "err_max": r.err_max})
            timing.append({**key, "learn_ms": r.learn_ms, "roll_ms": r.roll_ms})
        files += [str(Path(p).relative_to(out)) for p in write_study(out / form, result)]
    write_text_atomic(out / "summary.csv", csv_text(rows, STUDY_COLUMNS))
    write_text_atomic(out / "timing.csv", csv_text(timing, STUDY_TIMING_COLUMNS))
    write_text_atomic(out / "report.md", study_report(name, str(node.raw("description", "")), rows, files))
    return rows, timing, ["summary.csv", "timing.csv", "report.md", *files]


def study_table(rows: Sequence[dict[str, Any]]) -> list[list[str]]:
    return [[str(r["formulation"]), str(r["parameter"]), f"{r['value']:g}", f"{r['err_fwd']:.4g}",
             f"{r['err_rev']:.4g}", f"{r['err_max']:.4g}"] for r in rows]


def study_verdict(rows: Sequence[dict[str, Any]]) -> list[str]:
    """Per formulation and parameter: the best value and the error range; then classic vs robust."""
    lines = []
    forms = sorted({r["formulation"] for r in rows})
    params = list(dict.fromkeys(r["parameter"] for r in rows))
    for f in forms:
        for p in params:
            sel = [r for r in rows if r["formulation"] == f and r["parameter"] == p]
            if not sel:
                continue
            best = min(sel, key=lambda r: r["err_fwd"])
            worst = max(sel, key=lambda r: r["err_fwd"])
            lines.append(f"- {f}, {p}: smallest E(P, demo) {best['err_fwd']:.4g} at {p} = {best['value']:g}; "
                         f"largest {worst['err_fwd']:.4g} at {p} = {worst['value']:g} "
                         f"({worst['err_fwd'] / best['err_fwd']:.1f}x).")
    if len(forms) == 2:
        a = {(r["parameter"], r["value"]): r for r in rows if r["formulation"] == forms[0]}
        b = {(r["parameter"], r["value"]): r for r in rows if r["formulation"] == forms[1]}
        diffs = [(k, a[k]["err_fwd"], b[k]["err_fwd"]) for k in a if k in b]
        big = [(k, x, y) for k, x, y in diffs if max(x, y) > 0 and abs(x - y) > 0.25 * max(x, y)]
        if big:
            for (p, v), x, y in big:
                lines.append(f"- {p} = {v:g}: {forms[0]} {x:.4g} vs {forms[1]} {y:.4g} "
                             f"({max(x, y) / min(x, y):.1f}x, {forms[0] if x < y else forms[1]} better).")
        else:
            lines.append(f"- {forms[0]} and {forms[1]} agree within 25 % at every setting (the demo's own goal: the "
                         "formulations differ only for new goals).")
    return lines


def study_report(name: str, description: str, rows: Sequence[dict[str, Any]], files: Sequence[str]) -> str:
    out = [f"# {name}", "", description.strip(), "",
           ("Path error between the rollout P and the demonstration (thesis eq. 3.14), both directions and the "
           "Hausdorff distance, in the demo's units (x and y span [0, 1]). Grid: SPEC 7 "
           "(wbqp.dmp.study.SETTINGS)."), "", "## Results", "", markdown_table(STUDY_HEADER, study_table(rows)), "",
           "## Verdict", "", *study_verdict(rows), ""]
    pngs = [f for f in files if f.endswith(".png")]
    if pngs:
        out += ["## Figures", "", *(f"![{f}]({f})" for f in pngs), ""]
    return "\n".join(out)
