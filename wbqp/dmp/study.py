"""The DMP parameter study of SPEC section 7 (the thesis's path error vs n_bfs, dt and tau).

Demo: a step-like 2D path of 100 samples at 0.01 s, x and y in [0, 1]: ``x = s``, ``y`` a smooth step
``(1 + tanh((s - 0.5) / 0.05)) / 2`` rescaled to exactly [0, 1] (s evenly spaced in [0, 1]). The demonstrations
of the thesis are not public; this synthesised shape stands in for its step-like demo. Each setting learns the
classic (thesis) DMP, rolls it out towards the demo's own goal, and measures the path error against the demo
points (:func:`~wbqp.dmp.metrics.path_errors`) and the median learn and rollout times of a few repeats.
"""

from __future__ import annotations

import time
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from wbqp.dmp.discrete import DiscreteDMP
from wbqp.dmp.metrics import path_errors
from wbqp.io import StagedOutputs

#: (parameter, values, fixed settings) of SPEC section 7.
SETTINGS = (
    ("n_bfs", (10, 30, 50, 100, 500, 2000, 10000), {"tau": 1.0, "dt": 0.001}),
    ("dt", (0.05, 0.01, 0.005, 0.001), {"n_bfs": 2000, "tau": 1.0}),
    ("tau", (0.1, 1.0, 10.0, 12.0, 15.0), {"n_bfs": 2000, "dt": 0.001}),
)
CSV_HEADER = "parameter,value,err_fwd,err_rev,err_max,learn_ms,roll_ms"
#: axis-label units of the study's parameters
PARAMETER_UNITS = {"dt": " [s]", "tau": " (speed factor)", "n_bfs": " (basis functions)"}


def step_demo(n: int = 100) -> np.ndarray:
    """The study's step-like demo: (n, 2) with x = s, y = a smooth step, both spanning exactly [0, 1]."""
    s = np.linspace(0.0, 1.0, n)
    y = np.tanh((s - 0.5) / 0.05)
    y = (y - y[0]) / (y[-1] - y[0])
    return np.stack((s, y), axis=1)


@dataclass
class StudyRow:
    """One setting of the study: errors in the demo's units (here [0, 1]), times in ms."""

    parameter: str
    value: float
    err_fwd: float
    err_rev: float
    err_max: float
    learn_ms: float
    roll_ms: float
    path: np.ndarray


def _median_ms(fn, repeats: int) -> tuple[float, object]:
    times, out = [], None
    for _ in range(repeats):
        t0 = time.perf_counter()
        out = fn()
        times.append((time.perf_counter() - t0) * 1e3)
    return float(np.median(times)), out


def run_study(repeats: int = 3, formulation: str = "classic") -> list[StudyRow]:
    """Run every setting of :data:`SETTINGS`; returns one :class:`StudyRow` per setting."""
    demo = step_demo()
    rows = []
    for parameter, values, fixed in SETTINGS:
        for value in values:
            cfg = dict(fixed, **{parameter: value})
            learn_ms, dmp = _median_ms(
                lambda cfg=cfg: DiscreteDMP(n_bfs=int(cfg["n_bfs"]), dt=cfg["dt"], formulation=formulation)
                .fit(demo, dt=0.01), repeats)
            roll_ms, roll = _median_ms(lambda dmp=dmp, cfg=cfg: dmp.rollout(tau=cfg["tau"]), repeats)
            err = path_errors(roll.y, demo)
            rows.append(StudyRow(parameter, float(value), err.forward, err.reverse, err.hausdorff, learn_ms,
                                 roll_ms, roll.y))
    return rows


def study_csv(rows: list[StudyRow]) -> str:
    """The study table as CSV text (header :data:`CSV_HEADER`)."""
    lines = [CSV_HEADER]
    for r in rows:
        lines.append(f"{r.parameter},{r.value:g},{r.err_fwd:.6g},{r.err_rev:.6g},{r.err_max:.6g},"
                     f"{r.learn_ms:.3f},{r.roll_ms:.3f}")
    return "\n".join(lines) + "\n"


def write_study(out_dir: str | Path, rows: list[StudyRow]) -> list[Path]:
    """Write ``study.csv``, one figure of the rolled paths per parameter and ``errors.png`` (error vs each
    parameter, both directions and the max). The files are staged (:class:`~wbqp.io.StagedOutputs`): they replace
    an earlier study's only when every one is complete. Returns the paths."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    out = Path(out_dir)
    with StagedOutputs(out) as staged:
        written = _write_study(staged, out, rows, plt)
        staged.commit()
    return written


def _write_study(staged: StagedOutputs, out: Path, rows: list[StudyRow], plt) -> list[Path]:
    demo = step_demo()
    written = [out / "study.csv"]
    staged.write_text("study.csv", study_csv(rows))
    parameters = [p for p, _, _ in SETTINGS]
    for parameter in parameters:
        fig, ax = plt.subplots(figsize=(5, 4))
        ax.plot(demo[:, 0], demo[:, 1], "k.", ms=3, label="demo")
        for r in (r for r in rows if r.parameter == parameter):
            ax.plot(r.path[:, 0], r.path[:, 1], lw=1.2, label=f"{parameter} = {r.value:g}")
        ax.set_xlabel("x [demo units, 0..1]")
        ax.set_ylabel("y [demo units, 0..1]")
        ax.set_title(f"DMP paths vs {parameter}")
        ax.legend(fontsize=7, loc="lower right")  # the step leaves the lower right empty
        fig.tight_layout()
        fig.savefig(staged.path(f"paths_{parameter}.png"), format="png", dpi=110)
        plt.close(fig)
        written.append(out / f"paths_{parameter}.png")
    fig, axes = plt.subplots(1, len(parameters), figsize=(4 * len(parameters), 3.8), layout="constrained",
                             squeeze=False)
    axes = axes[0]  # one row (also for a single parameter)
    for ax, parameter in zip(axes, parameters, strict=True):
        sel = [r for r in rows if r.parameter == parameter]
        v = [r.value for r in sel]
        ax.plot(v, [r.err_fwd for r in sel], "o-", label="E(P, demo)")
        ax.plot(v, [r.err_rev for r in sel], "s-", label="E(demo, P)")
        ax.plot(v, [r.err_max for r in sel], "^-", label="Hausdorff")
        ax.set_xscale("log")
        ax.set_yscale("log")
        ax.set_xlabel(f"{parameter}{PARAMETER_UNITS.get(parameter, '')}")
        ax.set_ylabel("path error [demo units]")
    fig.legend(*axes[0].get_legend_handles_labels(), loc="outside lower center", ncol=3, fontsize=7, frameon=False)
    fig.savefig(staged.path("errors.png"), format="png", dpi=110)
    plt.close(fig)
    written.append(out / "errors.png")
    return written
