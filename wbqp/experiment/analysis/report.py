"""``report.md``: the summary table, a verdict per experiment, why runs failed, classic vs robust DMP, timing.

Every sentence is generated from the computed rows; the only text taken from the experiment YAML is a goal's
``note`` (what the thesis observed there), printed as such next to the measured cause.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field

import numpy as np

from wbqp.experiment.analysis.summary import RunRecord


@dataclass
class ReportInfo:
    """What the report says about the experiment besides the numbers.

    Attributes:
        name, description, robot: of the experiment.
        controllers: controller names in the order of the tables (the first is the reference, e.g. the baseline).
        trials, seed: of the sweep.
        goal_tolerance, safety_distance: [m], the success and clearance thresholds.
        notes: (primitive, goal) -> the YAML's note for that goal.
        formulations: primitive -> DMP formulation ("classic" / "robust").
        variants: primitive -> the primitive it re-runs with another formulation (same demo, same goals).
        joints: the names of the command's entries (x, y, yaw, arm joints), for the reversal section.
    """

    name: str
    description: str
    robot: str
    controllers: Sequence[str]
    trials: int
    seed: int
    goal_tolerance: float
    safety_distance: float
    notes: Mapping[tuple[str, int], str] = field(default_factory=dict)
    formulations: Mapping[str, str] = field(default_factory=dict)
    variants: Mapping[str, str] = field(default_factory=dict)
    joints: Sequence[str] = ()


def _num(x: object, digits: int = 3) -> str:
    if not isinstance(x, (int, float, np.floating, np.integer)) or not math.isfinite(float(x)):
        return "–"
    return f"{float(x):.{digits}g}" if abs(float(x)) >= 1 else f"{float(x):.{digits}f}".rstrip("0").rstrip(".") or "0"


def _pm(row: Mapping[str, object], key: str) -> str:
    """'mean ± std' over the trials; the mean alone for one trial (a spread of one value is no information)."""
    mean, std = row.get(key, math.nan), row.get(f"{key}_std", math.nan)
    if not math.isfinite(float(mean)):
        return "–"
    if int(row.get("trials", 0)) <= 1 or not math.isfinite(float(std)):
        return f"{float(mean):.1f}"
    return f"{float(mean):.1f} ± {float(std):.1f}"


TABLE_HEADER = ("controller", "primitive", "goal", "success", "path err mm", "path max mm", "goal err mm",
                "shape err mm", "min clear. m", "coll.", "limit viol.", "rev/s", "s_min", "base share",
                "tick med/p95 us")


def table_rows(summary: Sequence[Mapping[str, object]], timing: Mapping[tuple, Mapping[str, object]]
               ) -> list[list[str]]:
    """The human table: one line per summary row, timing joined by key."""
    out = []
    for r in summary:
        key = (r["experiment"], r["robot"], r["controller"], r["primitive"], r["goal"])
        t = timing.get(key, {})
        out.append([
            str(r["controller"]), str(r["primitive"]), str(r["goal"]),
            f"{round(100 * float(r['success_rate']))} % ({r['trials']})",
            _pm(r, "path_err_mean_mm"), _pm(r, "path_err_max_mm"), _pm(r, "goal_err_mm"), _pm(r, "shape_err_mean_mm"),
            _num(r["worst_clearance_m"]), str(r["collisions"]), str(r["limit_violations"]),
            _num(r.get("max_reversals_per_s"), 2), _num(r["s_min_min"]),
            _num(r["base_share"], 2), f"{_num(t.get('tick_median_us'))}/{_num(t.get('tick_p95_us'))}",
        ])
    return out


def markdown_table(header: Sequence[str], rows: Sequence[Sequence[str]]) -> str:
    lines = ["| " + " | ".join(header) + " |", "|" + "|".join("---" for _ in header) + "|"]
    lines += ["| " + " | ".join(r) + " |" for r in rows]
    return "\n".join(lines)


def text_table(header: Sequence[str], rows: Sequence[Sequence[str]]) -> str:
    """Fixed-width table for the terminal."""
    widths = [max(len(h), *(len(r[i]) for r in rows)) if rows else len(h) for i, h in enumerate(header)]
    lines = ["  ".join(h.ljust(w) for h, w in zip(header, widths, strict=True))]
    lines.append("  ".join("-" * w for w in widths))
    lines += ["  ".join(c.ljust(w) for c, w in zip(r, widths, strict=True)) for r in rows]
    return "\n".join(lines)


@dataclass
class ControllerTotals:
    """A controller's figures over the whole experiment (all primitives, goals, trials)."""

    runs: int = 0
    successes: int = 0
    failures: int = 0
    collisions: int = 0
    limit_violations: int = 0
    path_err: list[float] = field(default_factory=list)
    goal_err: list[float] = field(default_factory=list)
    clearance: list[float] = field(default_factory=list)
    base_share: list[float] = field(default_factory=list)

    @property
    def success_rate(self) -> float:
        return self.successes / self.runs if self.runs else math.nan


def totals(records: Sequence[RunRecord]) -> dict[str, ControllerTotals]:
    out: dict[str, ControllerTotals] = {}
    for r in records:
        t = out.setdefault(r.controller, ControllerTotals())
        t.runs += 1
        t.successes += r.value("success") == 1.0
        t.failures += r.failed
        t.collisions += r.value("collision_ticks") > 0
        t.limit_violations += (r.value("joint_limit_ticks") > 0) or (r.value("velocity_limit_ticks") > 0)
        for lst, key in ((t.path_err, "path_err_mean_mm"), (t.goal_err, "goal_err_mm"),
                         (t.clearance, "min_clearance_m"), (t.base_share, "base_share")):
            v = r.value(key)
            if math.isfinite(v):
                lst.append(v)
    return out


def _mean(values: Sequence[float]) -> float:
    return float(np.mean(values)) if values else math.nan


def _compare(name: str, a: float, b: float, a_name: str, b_name: str, unit: str, lower_better: bool = True) -> str:
    """'path error: qp 2.1 mm vs baseline 5.3 mm (2.5x lower)'."""
    if not (math.isfinite(a) and math.isfinite(b)):
        return f"{name}: {a_name} {_num(a)} {unit} vs {b_name} {_num(b)} {unit}"
    if a == b:
        rel = "equal"
    elif b != 0 and a != 0:
        ratio = max(a, b) / min(a, b) if min(a, b) > 0 else math.inf
        word = "lower" if a < b else "higher"
        rel = f"{ratio:.1f}x {word}" if math.isfinite(ratio) else word
        better = (a < b) == lower_better
        rel += f", {a_name if better else b_name} better"
    else:
        rel = f"{a_name if (a < b) == lower_better else b_name} better"
    return f"{name}: {a_name} {_num(a)} {unit} vs {b_name} {_num(b)} {unit} ({rel})"


def verdict(info: ReportInfo, records: Sequence[RunRecord]) -> list[str]:
    """Which controller is better on what, by how much: the challenger (last) against the reference (first)."""
    tot = totals(records)
    names = [c for c in info.controllers if c in tot]
    lines = []
    for c in names:
        t = tot[c]
        lines.append(f"- **{c}**: {t.successes}/{t.runs} runs succeed ({100 * t.success_rate:.0f} %), "
                     f"{t.collisions} with a true collision, {t.limit_violations} with a limit violation, "
                     f"{t.failures} failed with an error; mean path error {_num(_mean(t.path_err))} mm, mean goal "
                     f"error {_num(_mean(t.goal_err))} mm, worst clearance "
                     f"{_num(min(t.clearance) if t.clearance else math.nan)} m.")
    if len(names) >= 2:
        ref = names[0]
        for ch in names[1:]:
            a, b = tot[ch], tot[ref]
            diff = 100 * (a.success_rate - b.success_rate)
            word = "more" if diff > 0 else ("fewer" if diff < 0 else "as many")
            lines.append(f"- {ch} vs {ref}: success {100 * a.success_rate:.0f} % vs {100 * b.success_rate:.0f} % "
                         f"({abs(diff):.0f} percentage points {word})" if diff else
                         f"- {ch} vs {ref}: the same success rate ({100 * a.success_rate:.0f} %)")
            lines.append("  - " + _compare("path error (executed vs planned)", _mean(a.path_err), _mean(b.path_err),
                                           ch, ref, "mm"))
            lines.append("  - " + _compare("goal error", _mean(a.goal_err), _mean(b.goal_err), ch, ref, "mm"))
            lines.append("  - " + _compare("base share of the motion", _mean(a.base_share), _mean(b.base_share), ch, ref,
                                           "", lower_better=False).replace(" better", " moves the base more"))
            ca = min(a.clearance) if a.clearance else math.nan
            cb = min(b.clearance) if b.clearance else math.nan
            line = "  - " + _compare("worst true clearance", ca, cb, ch, ref, "m", lower_better=False)
            if math.isfinite(ca) and math.isfinite(cb) and min(ca, cb) >= info.safety_distance:
                line += f"; both stay above the safety distance {info.safety_distance} m"
            lines.append(line)
    return lines


def _category(r: RunRecord, tolerance_mm: float) -> str:
    if r.failed:
        return f"error: {r.reason}"
    if r.value("finite") == 0.0:
        return "non-finite state (NaN)"
    if r.value("collision_ticks") > 0:
        return "true collision"
    if r.value("finished") == 0.0:
        return "did not reach the end of the path"
    plan_end = r.value("plan_end_err_mm")
    if plan_end > tolerance_mm:
        return (f"the plan ends {plan_end:.1f} mm from the goal (beyond the {tolerance_mm:.0f} mm tolerance: the "
                "reference misses the goal, not the controller)")
    return f"goal missed (true error > {tolerance_mm:.0f} mm)"


def _qualifiers(runs: Sequence[RunRecord]) -> list[str]:
    """Measured circumstances shared by unsuccessful runs: how they ended, joints at their limits, the arm near a
    singularity, odometry drift (believed vs true goal error)."""
    q = []
    ends: dict[str, int] = {}
    for r in runs:
        if r.reason and not r.failed:
            key = r.reason.split(":")[0]
            ends[key] = ends.get(key, 0) + 1
    if ends:
        q.append(", ".join(f"{n} {k}" for k, n in sorted(ends.items())))
    shares = [r.value("at_limit_share") for r in runs if math.isfinite(r.value("at_limit_share"))]
    if shares and float(np.mean(shares)) > 0.05:
        q.append(f"a joint at its position limit for {100 * float(np.mean(shares)):.0f} % of the run on average")
    smins = [r.value("s_min_min") for r in runs if math.isfinite(r.value("s_min_min"))]
    if smins and min(smins) < 0.02:
        q.append(f"arm s_min down to {min(smins):.3f}")
    drift = [(r.value("goal_err_believed_mm"), r.value("goal_err_mm")) for r in runs
             if math.isfinite(r.value("goal_err_mm")) and math.isfinite(r.value("goal_err_believed_mm"))
             and r.value("goal_err_mm") > r.value("goal_err_believed_mm") + 2.0]
    if drift:
        b, g = np.mean(drift, axis=0)
        q.append(f"odometry drift: believed goal error {b:.1f} mm, true {g:.1f} mm (mean of {len(drift)})")
    return q


def failure_causes(runs: Sequence[RunRecord], tolerance_mm: float) -> list[str]:
    """Measured causes of the unsuccessful runs of one (controller, primitive, goal), most frequent first."""
    groups: dict[str, list[RunRecord]] = {}
    for r in runs:
        if r.value("success") != 1.0:
            groups.setdefault(_category(r, tolerance_mm), []).append(r)
    out = []
    for cat, rs in sorted(groups.items(), key=lambda kv: (-len(kv[1]), kv[0])):
        quals = _qualifiers(rs) if not cat.startswith("error") else []
        out.append(f"{len(rs)}x {cat}" + (f" ({'; '.join(quals)})" if quals else ""))
    return out


def failures_section(info: ReportInfo, records: Sequence[RunRecord]) -> list[str]:
    groups: dict[tuple[str, str, int], list[RunRecord]] = {}
    for r in records:
        groups.setdefault((r.controller, r.primitive, r.goal), []).append(r)
    lines = []
    rank = {c: i for i, c in enumerate(info.controllers)}
    for (c, p, g), runs in sorted(groups.items(), key=lambda kv: (rank.get(kv[0][0], 99), kv[0][1], kv[0][2])):
        ok = sum(r.value("success") == 1.0 for r in runs)
        if ok == len(runs):
            continue
        causes = "; ".join(failure_causes(runs, 1e3 * info.goal_tolerance))
        err = _mean([r.value("goal_err_mm") for r in runs if math.isfinite(r.value("goal_err_mm"))])
        line = f"- {c}, {p} goal {g}: {ok}/{len(runs)} succeed, mean goal error {_num(err)} mm. Measured: {causes}."
        note = info.notes.get((p, g))
        if note:
            line += f" Experiment note: {note}."
        lines.append(line)
    return lines or ["- every run of every controller succeeded."]


def formulation_section(info: ReportInfo, records: Sequence[RunRecord]) -> list[str]:
    """Where re-running a primitive with the other DMP formulation changes the outcome (same demo, same goals): a
    different number of successes, or a shape error that differs by more than 25 % and :data:`SHAPE_CHANGE_MM`."""
    lines = []
    by: dict[tuple[str, str, int], list[RunRecord]] = {}
    for r in records:
        by.setdefault((r.controller, r.primitive, r.goal), []).append(r)
    for variant, base in sorted(info.variants.items()):
        for c in info.controllers:
            goals = sorted({g for (cc, p, g) in by if cc == c and p == base})
            for g in goals:
                a, b = by.get((c, base, g), []), by.get((c, variant, g), [])
                if not a or not b:
                    continue
                da = _mean([r.value("shape_err_mean_mm") for r in a if math.isfinite(r.value("shape_err_mean_mm"))])
                db = _mean([r.value("shape_err_mean_mm") for r in b if math.isfinite(r.value("shape_err_mean_mm"))])
                sa = sum(r.value("success") == 1.0 for r in a)
                sb = sum(r.value("success") == 1.0 for r in b)
                changed = sa != sb or (math.isfinite(da) and math.isfinite(db)
                                       and abs(da - db) > max(0.25 * max(da, db), SHAPE_CHANGE_MM))
                if not changed:
                    continue
                fa, fb = info.formulations.get(base, "?"), info.formulations.get(variant, "?")
                lines.append(f"- {c}, {base} goal {g}: {fa} DMP -> {fb} DMP: shape error (executed vs the demo "
                             "moved to this goal) "
                             f"{_num(da)} mm -> {_num(db)} mm, success {sa}/{len(a)} -> {sb}/{len(b)}"
                             + (f" (note: {info.notes[(base, g)]})" if (base, g) in info.notes else "") + ".")
    if info.variants and not lines:
        lines.append(f"- the other formulation changes no success and no shape error by more than 25 % and "
                     f"{SHAPE_CHANGE_MM:g} mm.")
    return lines


def reversals_section(info: ReportInfo, records: Sequence[RunRecord]) -> list[str]:
    """Per controller: the run whose command reverses most often (velocity reversals per second of its worst
    joint, :func:`~wbqp.experiment.analysis.metrics.velocity_reversals`) and the largest commanded acceleration of any run."""
    from wbqp.experiment.analysis.metrics import REVERSAL_FRACTION

    lines = []
    for c in info.controllers:
        runs = [r for r in records if r.controller == c and math.isfinite(r.value("reversals_per_s"))]
        if not runs:
            continue
        worst = max(runs, key=lambda r: (r.value("reversals_per_s"), -r.trial))
        j = int(worst.value("reversal_joint"))
        name = info.joints[j] if 0 <= j < len(info.joints) else f"entry {j}"
        acc = [r.value("peak_acc") for r in runs if math.isfinite(r.value("peak_acc"))]
        over = sum(r.value("reversals_per_s") > 2.0 for r in runs)
        lines.append(f"- {c}: at most {_num(worst.value('reversals_per_s'), 2)} reversals/s ({name}, "
                     f"{worst.primitive} goal {worst.goal} trial {worst.trial}); {over} of {len(runs)} runs above 2/s; "
                     f"largest commanded acceleration {_num(max(acc) if acc else math.nan)} (m/s^2 or rad/s^2).")
    if lines:
        lines.append(f"- a reversal: the command of a joint changing sign between beyond +{REVERSAL_FRACTION:g} and "
                     f"beyond -{REVERSAL_FRACTION:g} of its velocity limit (base in base axes).")
    return lines


def localisation_section(info: ReportInfo, records: Sequence[RunRecord]) -> list[str]:
    """Per controller, over the runs that localised: the localisation error (estimate vs truth, every tick) beside
    the odometry's drift at the end and the believed vs true goal error."""
    lines = []
    for c in info.controllers:
        runs = [r for r in records if r.controller == c and math.isfinite(r.value("loc_err_median_mm"))]
        if not runs:
            continue

        def span(key: str, digits: int = 2, runs: list[RunRecord] = runs) -> str:
            values = [r.value(key) for r in runs]
            return f"{_num(min(values), digits)}-{_num(max(values), digits)}"

        faults = int(sum(r.value("loc_fault_ticks") for r in runs))
        lines.append(f"- {c} ({len(runs)} runs): localisation error median {span('loc_err_median_mm')} mm, p99 "
                     f"{span('loc_err_p99_mm')} mm, max {span('loc_err_max_mm')} mm, yaw median "
                     f"{span('loc_yaw_err_median_deg', 3)} deg; odometry drift at the end {span('odom_drift_mm')} mm; "
                     f"goal error true {span('goal_err_mm')} mm, believed {span('goal_err_believed_mm')} mm; "
                     f"degraded {span('loc_degraded_share')} of the ticks, {faults} fault ticks in all.")
    return lines


#: a shape-error difference between formulations smaller than this [mm] (or than 25 %) is not reported
SHAPE_CHANGE_MM = 5.0


def report_markdown(info: ReportInfo, summary: Sequence[Mapping[str, object]],
                    timing: Sequence[Mapping[str, object]], records: Sequence[RunRecord],
                    figures: Sequence[str] = (), sweep_line: str = "") -> str:
    """The whole report.md text."""
    tmap = {(t["experiment"], t["robot"], t["controller"], t["primitive"], t["goal"]): t for t in timing}
    out = [f"# {info.name}", "", info.description.strip(), "",
           (f"Robot {info.robot}; controllers {', '.join(info.controllers)}; {info.trials} trial(s) per goal; seed "
           f"{info.seed}; success = goal within {1e3 * info.goal_tolerance:.0f} mm, no true collision, run not "
           f"stopped; safety distance {info.safety_distance} m. Errors are mean ± std over trials (the mean alone for "
           "one trial); path err = E(executed, planned) (thesis eq. 3.14), path max = Hausdorff distance, shape "
           "err = E(executed, the demonstration moved to the run's start and goal with its shape kept); min clear. = worst true clearance over trials; limit viol. = trials with a joint- or "
           "velocity-limit violation; rev/s = the most velocity reversals per second of any joint in any trial."), ""]
    if sweep_line:
        out += [sweep_line, ""]
    out += ["## Results", "", markdown_table(TABLE_HEADER, table_rows(summary, tmap)), "",
            "## Verdict", "", *verdict(info, records), "",
            "## Where runs fail and why", "", *failures_section(info, records), ""]
    loc = localisation_section(info, records)
    if loc:
        out += ["## Localisation", "", *loc, ""]
    rev = reversals_section(info, records)
    if rev:
        out += ["## Velocity reversals and accelerations", "", *rev, ""]
    form = formulation_section(info, records)
    if form:
        out += ["## Classic vs robust DMP", "", *form, ""]
    if figures:
        out += ["## Figures", "", *(f"![{f}]({f})" for f in figures), ""]
    out += [("Timing (tick med/p95: resolver wall time per tick, mean over runs) is measured, not reproducible bit "
            "for bit; it is in timing.csv, the rest in summary.csv."), ""]
    return "\n".join(out)
