"""Per-run records -> per-run table, per (controller, primitive, goal) summary, timing table; deterministic CSV.

``summary.csv`` and ``runs.csv`` hold only quantities computed from the simulation, formatted with a fixed number of
significant digits and sorted by a fixed key, so the same seed gives the same bytes. Wall-clock quantities (the
resolver's time per tick) cannot be reproduced bit for bit; they go to ``timing.csv`` (same row keys), and the
report and the printed table join the two.
"""

from __future__ import annotations

import csv
import io
import math
from collections.abc import Iterable, Sequence
from dataclasses import dataclass, field

import numpy as np

from wbqp.experiment.analysis.metrics import LOCALISATION_METRICS, TIMING_METRICS

KEY_COLUMNS = ("experiment", "robot", "controller", "primitive", "goal")

#: metrics averaged over the trials of a goal (mean, and ``<name>_std``), in the column order of summary.csv
MEAN_METRICS = (
    "path_err_mean_mm", "path_err_rev_mm", "path_err_max_mm",
    "demo_err_mean_mm", "demo_err_rev_mm", "demo_err_max_mm", "shape_err_mean_mm", "shape_err_max_mm",
    "goal_err_mm", "goal_err_believed_mm", "path_err_believed_mm", "odom_drift_mm",
    "min_clearance_m", "min_clearance_base_m", "min_clearance_arm_m",
    "time_below_safety_s", "joint_limit_ticks", "velocity_limit_ticks", "at_limit_share",
    "peak_acc", "peak_jerk", "reversals_per_s", "s_min_min", "s_min_mean", "base_share", "stopped_ticks",
    "duration_s",
)

SUMMARY_COLUMNS = (
    *KEY_COLUMNS, "trials", "failures", "success_rate", "collisions", "limit_violations", "worst_clearance_m",
    "max_reversals_per_s", *(c for m in MEAN_METRICS for c in (m, f"{m}_std")),
)

#: the columns a comparison with localisation adds at the end of summary.csv (mean and std) and runs.csv: the
#: localisation error beside odom_drift_mm (:data:`~wbqp.experiment.analysis.metrics.LOCALISATION_METRICS`);
#: a comparison without localisation has neither
LOCALISATION_SUMMARY_COLUMNS = tuple(c for m in LOCALISATION_METRICS for c in (m, f"{m}_std"))

TIMING_COLUMNS = (*KEY_COLUMNS, "runs", *TIMING_METRICS, "tick_max_p95_us")

RUN_COLUMNS = (*KEY_COLUMNS, "trial", "seed", "failed", "reason", "success",
               *(m for m in MEAN_METRICS), "reversal_joint", "collision_ticks")


@dataclass
class RunRecord:
    """One run: its keys, whether it failed (exception or unreadable result) and its metrics (NaN when failed)."""

    experiment: str
    robot: str
    controller: str
    primitive: str
    goal: int
    trial: int
    seed: int
    failed: bool = False
    reason: str = ""
    metrics: dict[str, float] = field(default_factory=dict)

    def key(self) -> tuple:
        return (self.experiment, self.robot, self.controller, self.primitive, self.goal)

    def value(self, name: str) -> float:
        return float(self.metrics.get(name, math.nan))


def fmt(value: object) -> str:
    """Fixed CSV formatting: integers as is, floats with 6 significant digits, NaN as ``nan``."""
    if isinstance(value, bool):
        return str(int(value))
    if isinstance(value, (int, np.integer)):
        return str(int(value))
    if isinstance(value, (float, np.floating)):
        x = float(value)
        if math.isnan(x):
            return "nan"
        if math.isinf(x):
            return "inf" if x > 0 else "-inf"
        text = f"{x:.6g}"
        return "0" if text == "-0" else text
    return str(value)


def localised(records: Iterable[RunRecord]) -> bool:
    """Whether any of the runs localised (its metrics hold the localisation error)."""
    return any(LOCALISATION_METRICS[0] in r.metrics for r in records)


def summary_columns(records: Sequence[RunRecord]) -> tuple[str, ...]:
    """summary.csv's columns: :data:`SUMMARY_COLUMNS`, and the localisation columns when a run localised."""
    return SUMMARY_COLUMNS + (LOCALISATION_SUMMARY_COLUMNS if localised(records) else ())


def run_columns(records: Sequence[RunRecord]) -> tuple[str, ...]:
    """runs.csv's columns: :data:`RUN_COLUMNS`, and the localisation metrics when a run localised."""
    return RUN_COLUMNS + (LOCALISATION_METRICS if localised(records) else ())


def _stats(values: Sequence[float]) -> tuple[float, float]:
    arr = np.asarray([v for v in values if np.isfinite(v)], dtype=float)
    if arr.size == 0:
        return math.nan, math.nan
    return float(arr.mean()), float(arr.std())


def group_runs(records: Iterable[RunRecord]) -> dict[tuple, list[RunRecord]]:
    """Records grouped by (experiment, robot, controller, primitive, goal), each group sorted by trial."""
    groups: dict[tuple, list[RunRecord]] = {}
    for r in records:
        groups.setdefault(r.key(), []).append(r)
    return {k: sorted(v, key=lambda r: r.trial) for k, v in sorted(groups.items(), key=lambda kv: _sort_key(kv[0]))}


def _sort_key(key: tuple) -> tuple:
    return tuple(str(k) if not isinstance(k, int) else f"{k:06d}" for k in key)


def summarize(records: Iterable[RunRecord], order: Sequence[str] | None = None) -> list[dict[str, object]]:
    """One row per (controller, primitive, goal): counts, success rate and mean/std of :data:`MEAN_METRICS`.

    success_rate = successful trials / trials (a failed run counts as a trial without success);
    collisions = trials with a true collision; limit_violations = trials with a joint- or velocity-limit
    violation; worst_clearance_m = the smallest true clearance over all trials; max_reversals_per_s = the largest
    velocity-reversal rate of any joint over all trials (:func:`~wbqp.experiment.analysis.metrics.velocity_reversals`).
    ``order``: controller names in the order the rows should list them (default: alphabetical).
    """
    records = list(records)
    means = MEAN_METRICS + (LOCALISATION_METRICS if localised(records) else ())
    rows = []
    for key, runs in group_runs(records).items():
        row: dict[str, object] = dict(zip(KEY_COLUMNS, key, strict=True))
        row["trials"] = len(runs)
        row["failures"] = sum(r.failed for r in runs)
        row["success_rate"] = sum(r.value("success") == 1.0 for r in runs) / len(runs)
        row["collisions"] = sum(r.value("collision_ticks") > 0 for r in runs)
        row["limit_violations"] = sum((r.value("joint_limit_ticks") > 0) or (r.value("velocity_limit_ticks") > 0)
                                      for r in runs)
        clear = [r.value("min_clearance_m") for r in runs if np.isfinite(r.value("min_clearance_m"))]
        row["worst_clearance_m"] = min(clear) if clear else math.nan
        rev = [r.value("reversals_per_s") for r in runs if np.isfinite(r.value("reversals_per_s"))]
        row["max_reversals_per_s"] = max(rev) if rev else math.nan
        for m in means:
            row[m], row[f"{m}_std"] = _stats([r.value(m) for r in runs])
        rows.append(row)
    if order is not None:
        rank = {c: i for i, c in enumerate(order)}
        rows.sort(key=lambda r: (rank.get(str(r["controller"]), len(rank)), str(r["primitive"]), int(r["goal"])))
    return rows


def timing_rows(records: Iterable[RunRecord]) -> list[dict[str, object]]:
    """One row per (controller, primitive, goal): mean over runs of the per-run tick median and p95 [us]."""
    rows = []
    for key, runs in group_runs(records).items():
        row: dict[str, object] = dict(zip(KEY_COLUMNS, key, strict=True))
        ok = [r for r in runs if not r.failed]
        row["runs"] = len(ok)
        for m in TIMING_METRICS:
            row[m] = _stats([r.value(m) for r in ok])[0]
        p95 = [r.value("tick_p95_us") for r in ok if np.isfinite(r.value("tick_p95_us"))]
        row["tick_max_p95_us"] = max(p95) if p95 else math.nan
        rows.append(row)
    return rows


def run_rows(records: Iterable[RunRecord]) -> list[dict[str, object]]:
    """One row per run (deterministic metrics only)."""
    records = list(records)
    extra = LOCALISATION_METRICS if localised(records) else ()
    rows = []
    for runs in group_runs(records).values():
        for r in runs:
            row: dict[str, object] = dict(zip(KEY_COLUMNS, r.key(), strict=True))
            row.update(trial=r.trial, seed=r.seed, failed=r.failed, reason=r.reason, success=r.value("success"))
            for m in (*MEAN_METRICS, "reversal_joint", "collision_ticks", *extra):
                row[m] = r.value(m)
            rows.append(row)
    return rows


def csv_text(rows: Sequence[dict[str, object]], columns: Sequence[str]) -> str:
    """CSV with a header, ``\\n`` line ends and :func:`fmt` formatting (byte-stable)."""
    buf = io.StringIO()
    writer = csv.writer(buf, lineterminator="\n")
    writer.writerow(columns)
    for row in rows:
        writer.writerow([fmt(row.get(c, "")) for c in columns])
    return buf.getvalue()
