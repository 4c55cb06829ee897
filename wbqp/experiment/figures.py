"""Figures of a comparison (matplotlib, Agg backend; PNG files written atomically).

- ``paths_<primitive>.png``: planned (dashed) vs executed true tool paths per goal, one panel per controller, in
  the plane of the two axes along which the planned paths extend most (like the thesis's figures); the
  demonstration in grey; trial 0 bold, the other trials thin.
- ``errors.png``: path error E(executed, planned) per goal and trial, one panel per primitive, one marker per
  controller.
- ``sweep_<key>.png`` (``wbqp sweep``): every metric against the values of one swept key.
- ``timeseries_<primitive>.png``: s_min (of the arm's position Jacobian, ``s_min_arm``) and the true clearance
  (base and arm, the smaller) over time, trial 0 of every goal, one colour per goal, one line style per controller.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from pathlib import Path

import numpy as np

from wbqp.experiment.summary import RunRecord
from wbqp.io import atomic_path

AXES = "xyz"
STYLES = ("-", "--", ":", "-.")
MARKERS = ("o", "s", "^", "D")


def _plt():
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return plt


def _save(fig, path: Path) -> None:
    with atomic_path(path, suffix=".png") as tmp:
        fig.savefig(tmp, dpi=90, format="png", metadata={"Software": None})
    fig.clf()


def plane_axes(paths: Sequence[np.ndarray]) -> tuple[int, int]:
    """The two coordinate axes (indices, ascending) along which the given paths extend most."""
    stacked = np.vstack([p[:, :3] for p in paths if p.size]) if paths else np.zeros((1, 3))
    extent = np.ptp(stacked, axis=0)
    a, b = sorted(np.argsort(-extent)[:2].tolist())
    return int(a), int(b)


def paths_figure(path: Path, primitive: str, controllers: Sequence[str],
                 runs: Mapping[tuple[str, int, int], Mapping[str, np.ndarray]]) -> None:
    """``runs``: (controller, goal, trial) -> run arrays of this primitive (``planned_path``, ``ee_true``, optional
    ``path_demo``)."""
    plt = _plt()
    goals = sorted({g for (_, g, _) in runs})
    planned = [np.asarray(r["planned_path"]) for r in runs.values() if "planned_path" in r]
    a, b = plane_axes(planned)
    fig, axes = plt.subplots(1, len(controllers), figsize=(4.2 * len(controllers), 4.0), squeeze=False,
                             sharex=True, sharey=True)
    cmap = plt.get_cmap("tab10")
    for ax, c in zip(axes[0], controllers, strict=True):
        demo_drawn = False
        for gi, g in enumerate(goals):
            colour = cmap(gi % 10)
            trials = sorted(t for (cc, gg, t) in runs if cc == c and gg == g)
            for t in trials:
                r = runs[(c, g, t)]
                ee = np.asarray(r["ee_true"])
                ax.plot(ee[:, a], ee[:, b], color=colour, lw=1.6 if t == trials[0] else 0.5,
                        alpha=1.0 if t == trials[0] else 0.5, label=f"goal {g}" if t == trials[0] else None)
            if trials:
                r = runs[(c, g, trials[0])]
                if "planned_path" in r:
                    pp = np.asarray(r["planned_path"])
                    ax.plot(pp[:, a], pp[:, b], "--", color=colour, lw=1.0)
                if "path_demo" in r and not demo_drawn:
                    demo = np.asarray(r["path_demo"])
                    ax.plot(demo[:, a], demo[:, b], color="0.6", lw=2.5, alpha=0.6, label="demo", zorder=0)
                    demo_drawn = True
        ax.set_title(f"{c}: {primitive}")
        ax.set_xlabel(f"{AXES[a]} [m]")
        ax.set_ylabel(f"{AXES[b]} [m]")
        ax.set_aspect("equal", adjustable="box")
        ax.grid(True, lw=0.3)
    axes[0][0].legend(fontsize=7, loc="best")
    fig.suptitle("planned (dashed) vs executed (solid) tool paths", fontsize=9)
    fig.tight_layout()
    _save(fig, path)
    plt.close(fig)


def errors_figure(path: Path, primitives: Sequence[str], controllers: Sequence[str],
                  records: Sequence[RunRecord]) -> None:
    """Path error per goal and trial (one dot per run)."""
    plt = _plt()
    fig, axes = plt.subplots(1, len(primitives), figsize=(3.6 * len(primitives), 3.4), squeeze=False)
    for ax, p in zip(axes[0], primitives, strict=True):
        for ci, c in enumerate(controllers):
            rs = [r for r in records if r.primitive == p and r.controller == c]
            x = np.array([r.goal for r in rs], dtype=float) + 0.15 * (ci - (len(controllers) - 1) / 2)
            y = np.array([r.value("path_err_mean_mm") for r in rs])
            ax.plot(x, y, MARKERS[ci % len(MARKERS)], ms=4, alpha=0.7, label=c, ls="none")
        ax.set_title(p, fontsize=9)
        ax.set_xlabel("goal")
        ax.set_ylabel("path error [mm]")
        ax.grid(True, lw=0.3)
    axes[0][0].legend(fontsize=7)
    fig.tight_layout()
    _save(fig, path)
    plt.close(fig)


def timeseries_figure(path: Path, primitive: str, controllers: Sequence[str],
                      runs: Mapping[tuple[str, int, int], Mapping[str, np.ndarray]]) -> None:
    """s_min and the true clearance over time for trial 0 of every goal."""
    plt = _plt()
    fig, axes = plt.subplots(2, 1, figsize=(7.0, 5.0), sharex=True)
    cmap = plt.get_cmap("tab10")
    goals = sorted({g for (_, g, _) in runs})
    for ci, c in enumerate(controllers):
        for gi, g in enumerate(goals):
            trials = sorted(t for (cc, gg, t) in runs if cc == c and gg == g)
            if not trials:
                continue
            r = runs[(c, g, trials[0])]
            t = np.asarray(r["t"])
            style = STYLES[ci % len(STYLES)]
            label = f"{c} goal {g}"
            if "s_min_arm" in r:
                axes[0].plot(t, r["s_min_arm"], style, color=cmap(gi % 10), lw=1.0, label=label)
            clear = [np.asarray(r[k]) for k in ("clearance_base", "clearance_arm") if k in r]
            if clear:
                axes[1].plot(t, np.fmin.reduce(clear), style, color=cmap(gi % 10), lw=1.0, label=label)
    axes[0].set_ylabel("s_min (arm, position)")
    axes[1].set_ylabel("true clearance [m]")
    axes[1].set_xlabel("t [s]")
    for ax in axes:
        ax.grid(True, lw=0.3)
    if axes[0].get_legend_handles_labels()[0]:
        axes[0].legend(fontsize=6, ncol=2)
    axes[0].set_title(f"{primitive}: s_min and clearance over time (trial 0)", fontsize=9)
    fig.tight_layout()
    _save(fig, path)
    plt.close(fig)


def sweep_figure(path: Path, key: str, values: Sequence[str], others: Sequence[str],
                 rows: Sequence[Mapping[str, object]], metrics: Sequence[str]) -> None:
    """``sweep_<key>.png``: one panel per metric (those finite somewhere), the metric against the swept ``key``'s
    ``values`` (in sweep order, evenly spaced: values may be lists), one line per controller and combination of
    the ``others`` keys' values; ``rows`` are sweep.csv's (cells of the swept keys as text)."""
    plt = _plt()
    shown = [m for m in metrics if any(np.isfinite(float(r[m])) for r in rows)]
    lines: dict[tuple[str, ...], dict[str, Mapping[str, object]]] = {}
    for r in rows:
        lines.setdefault((str(r["controller"]), *(f"{k}={r[k]}" for k in others)), {})[str(r[key])] = r
    ncols = min(4, max(len(shown), 1))
    nrows = max(1, -(-len(shown) // ncols))
    fig, axes = plt.subplots(nrows, ncols, figsize=(3.6 * ncols, 2.6 * nrows), squeeze=False)
    x = np.arange(len(values))
    cmap = plt.get_cmap("tab10")
    for ax, metric in zip(axes.flat, shown, strict=False):
        for i, (label, by_value) in enumerate(lines.items()):
            y = [float(by_value[v][metric]) if v in by_value else np.nan for v in values]
            ax.plot(x, y, marker=MARKERS[i % len(MARKERS)], color=cmap(i % 10), label=", ".join(label))
        ax.set_title(metric, fontsize=9)
        ax.set_xticks(x, values, fontsize=7)
        ax.tick_params(axis="y", labelsize=7)
        ax.grid(alpha=0.3)
    for ax in list(axes.flat)[len(shown):]:
        ax.set_visible(False)
    handles, labels = axes.flat[0].get_legend_handles_labels()
    fig.legend(handles, labels, loc="upper center", ncol=min(len(labels), 4), fontsize=8, frameon=False)
    fig.supxlabel(key, fontsize=10)
    fig.tight_layout(rect=(0, 0, 1, 1 - 0.5 / (2.6 * nrows)))
    _save(fig, path)
