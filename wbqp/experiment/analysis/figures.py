"""Figures of a comparison (matplotlib, Agg backend; PNG files written atomically).

- ``paths_<primitive>.png``: planned (dashed) vs executed true tool paths per goal, one panel per controller, in
  the plane of the two axes along which the planned paths extend most (like the thesis's figures), world frame
  (= odom at t = 0); the demonstration in grey, each goal as a star, the scene's obstacles projected on the plane
  (grey); trial 0 bold, the other trials thin; the legend below the panels.
- ``errors.png``: path error E(executed, planned) per goal and trial, one panel per primitive, one marker per
  controller.
- ``timeseries_<primitive>.png``: s_min (of the arm's position Jacobian, ``s_min_arm``, m/rad) with the baseline's
  split thresholds s_l and s_h, and the true clearance (base and arm, the smaller) with the safety distance, over
  time, trial 0 of every goal, one colour per goal, one line style per controller; an experiment without obstacles
  says so in the clearance panel.
- ``sweep_<key>.png`` (``wbqp sweep``): every metric against the values of one swept key.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from wbqp.experiment.analysis.summary import RunRecord
from wbqp.io import atomic_path

AXES = "xyz"
STYLES = ("-", "--", ":", "-.")
MARKERS = ("o", "s", "^", "D")
#: a path panel is never narrower than this share of its longer side (no squashed strip)
MIN_PANEL_RATIO = 0.6
#: panels per row of errors.png
ERRORS_COLUMNS = 4
#: obstacles closer than this to the paths [m] are brought into the path panels' view
NEAR_OBSTACLE_M = 0.5
#: the frame of every position in the figures
FRAME = "world frame (= odom at t = 0)"


@dataclass(frozen=True)
class FigureContext:
    """What the figures draw besides the runs.

    Attributes:
        obstacles: the scene's primitives (:meth:`wbqp.world.scene.Scene.primitives`: boxes and cylinders, world).
        thresholds: controller label -> (s_l, s_h) of a baseline's split (units of its weighted Jacobian, m/rad
            for the shipped position-only weights, the same measure as ``s_min_arm``).
        safety_distance: [m], drawn in the clearance panel.
    """

    obstacles: Sequence[Any] = ()
    thresholds: Mapping[str, tuple[float, float]] = field(default_factory=dict)
    safety_distance: float | None = None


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


def obstacle_outline(prim: Any, a: int, b: int) -> np.ndarray:
    """The outline (K, 2) of a box or a vertical cylinder projected on the plane of axes ``a``, ``b``: the convex
    hull of its corners (a box) or of its top and bottom circles (a cylinder)."""
    cx, cy = prim.center[0], prim.center[1]
    z0, z1 = prim.z_range
    if hasattr(prim, "radius"):
        ang = np.linspace(0.0, 2 * np.pi, 48, endpoint=False)
        ring = np.column_stack([cx + prim.radius * np.cos(ang), cy + prim.radius * np.sin(ang)])
        xy, zs = np.vstack([ring, ring]), np.repeat([z0, z1], ang.size)
    else:
        hx, hy = prim.size[0] / 2, prim.size[1] / 2
        c, s = np.cos(prim.yaw), np.sin(prim.yaw)
        local = np.array([[hx, hy], [-hx, hy], [-hx, -hy], [hx, -hy]])
        ring = np.array([cx, cy]) + local @ np.array([[c, s], [-s, c]])
        xy, zs = np.vstack([ring, ring]), np.repeat([z0, z1], 4)
    pts = np.column_stack([xy, zs])[:, [a, b]]
    return _convex_hull(pts)


def _convex_hull(pts: np.ndarray) -> np.ndarray:
    """Andrew's monotone chain: the hull's vertices, counter-clockwise."""
    p = sorted(map(tuple, np.round(pts, 12)))
    if len(p) < 3:
        return np.asarray(p)

    def half(points):
        out: list[tuple[float, float]] = []
        for q in points:
            while len(out) >= 2 and ((out[-1][0] - out[-2][0]) * (q[1] - out[-2][1])
                                     - (out[-1][1] - out[-2][1]) * (q[0] - out[-2][0])) <= 0:
                out.pop()
            out.append(q)
        return out[:-1]

    return np.asarray(half(p) + half(p[::-1]))


def _panel_limits(points: np.ndarray) -> tuple[tuple[float, float], tuple[float, float]]:
    """Limits that hold ``points`` (N, 2) with a margin, neither side below :data:`MIN_PANEL_RATIO` of the other."""
    lo, hi = points.min(axis=0), points.max(axis=0)
    span = np.maximum(hi - lo, 1e-3)
    span = np.maximum(span, MIN_PANEL_RATIO * span.max()) * 1.15
    mid = (lo + hi) / 2
    return (mid[0] - span[0] / 2, mid[0] + span[0] / 2), (mid[1] - span[1] / 2, mid[1] + span[1] / 2)


def paths_figure(path: Path, primitive: str, controllers: Sequence[str],
                 runs: Mapping[tuple[str, int, int], Mapping[str, np.ndarray]],
                 context: FigureContext | None = None) -> None:
    """``runs``: (controller, goal, trial) -> run arrays of this primitive (``planned_path``, ``ee_true``, optional
    ``path_demo`` and ``goal``)."""
    from matplotlib.lines import Line2D
    from matplotlib.patches import Patch, Polygon

    plt = _plt()
    ctx = context if context is not None else FigureContext()
    goals = sorted({g for (_, g, _) in runs})
    planned = [np.asarray(r["planned_path"]) for r in runs.values() if "planned_path" in r]
    a, b = plane_axes(planned)
    drawn = [np.asarray(r[k])[:, [a, b]] for r in runs.values() for k in ("planned_path", "ee_true", "path_demo")
             if k in r and np.asarray(r[k]).size]
    drawn += [np.asarray(r["goal"])[[a, b]][None] for r in runs.values() if "goal" in r]
    finite = np.vstack(drawn) if drawn else np.zeros((1, 2))
    finite = finite[np.all(np.isfinite(finite), axis=1)]
    finite = finite if finite.size else np.zeros((1, 2))
    outlines = [obstacle_outline(o, a, b) for o in ctx.obstacles]
    near_lo, near_hi = finite.min(axis=0) - NEAR_OBSTACLE_M, finite.max(axis=0) + NEAR_OBSTACLE_M
    near = [np.clip(o, near_lo, near_hi) for o in outlines
            if np.all(o.max(axis=0) >= near_lo) and np.all(o.min(axis=0) <= near_hi)]
    xlim, ylim = _panel_limits(np.vstack([finite, *near]))
    lo, hi = np.array([xlim[0], ylim[0]]), np.array([xlim[1], ylim[1]])
    hidden = [o.name for o, ol in zip(ctx.obstacles, outlines, strict=True)
              if np.any(ol.max(axis=0) < lo) or np.any(ol.min(axis=0) > hi)]
    panel_h = 3.2  # [in]; the figure adds room for the titles, the labels and the legend below
    panel_w = float(np.clip(panel_h * (xlim[1] - xlim[0]) / (ylim[1] - ylim[0]), 2.4, 5.6))
    fig, axes = plt.subplots(1, len(controllers), figsize=(max(len(controllers) * (panel_w + 0.7), 6.4),
                                                           panel_h + 1.9),
                             squeeze=False, sharex=True, sharey=True, layout="constrained")
    cmap = plt.get_cmap("tab10")
    for ax, c in zip(axes[0], controllers, strict=True):
        for outline in outlines:
            ax.add_patch(Polygon(outline, closed=True, fc="0.75", ec="0.45", lw=0.6, alpha=0.6, zorder=0))
        demo_drawn = False
        for gi, g in enumerate(goals):
            colour = cmap(gi % 10)
            trials = sorted(t for (cc, gg, t) in runs if cc == c and gg == g)
            for t in trials:
                ee = np.asarray(runs[(c, g, t)]["ee_true"])
                ax.plot(ee[:, a], ee[:, b], color=colour, lw=1.6 if t == trials[0] else 0.5,
                        alpha=1.0 if t == trials[0] else 0.5)
            if trials:
                r = runs[(c, g, trials[0])]
                if "planned_path" in r:
                    pp = np.asarray(r["planned_path"])
                    ax.plot(pp[:, a], pp[:, b], "--", color=colour, lw=1.0)
                if "goal" in r:
                    gp = np.asarray(r["goal"])
                    ax.plot(gp[a], gp[b], "*", ms=11, mfc=colour, mec="k", mew=0.6, zorder=5)
                if "path_demo" in r and not demo_drawn:
                    demo = np.asarray(r["path_demo"])
                    ax.plot(demo[:, a], demo[:, b], color="0.6", lw=2.5, alpha=0.6, zorder=1)
                    demo_drawn = True
        ax.set_title(f"{c}: {primitive}", fontsize=10)
        ax.set_xlabel(f"{AXES[a]} [m]")
        ax.set_ylabel(f"{AXES[b]} [m]")
        ax.set_xlim(*xlim)
        ax.set_ylim(*ylim)
        ax.set_aspect("equal", adjustable="box")
        ax.grid(True, lw=0.3)
    handles = [Line2D([], [], color=cmap(gi % 10), lw=1.6, label=f"goal {g}") for gi, g in enumerate(goals)]
    handles += [Line2D([], [], color="k", lw=1.6, label="executed (trial 0 bold)"),
                Line2D([], [], color="k", lw=1.0, ls="--", label="planned"),
                Line2D([], [], color="0.6", lw=2.5, alpha=0.6, label="demo"),
                Line2D([], [], ls="none", marker="*", ms=10, mfc="w", mec="k", label="goal position")]
    if len(hidden) < len(outlines):
        handles.append(Patch(fc="0.75", ec="0.45", alpha=0.6, label="obstacle (projected)"))
    note = "" if outlines else "; no obstacles in this experiment"
    if hidden:
        note += f"; beyond the view: {', '.join(hidden)}"
    fig.legend(handles=handles, loc="outside lower center", ncol=min(len(handles), 5), fontsize=7, frameon=False,
               title=f"tool paths, {FRAME}{note}", title_fontsize=8)
    _save(fig, path)
    plt.close(fig)


def errors_figure(path: Path, primitives: Sequence[str], controllers: Sequence[str],
                  records: Sequence[RunRecord]) -> None:
    """Path error per goal and trial (one dot per run)."""
    plt = _plt()
    cols = min(len(primitives), ERRORS_COLUMNS)
    rows = -(-len(primitives) // cols)
    fig, axes = plt.subplots(rows, cols, figsize=(max(3.4 * cols, 5.0), 3.0 * rows + 0.6), squeeze=False,
                             layout="constrained")
    for ax in axes.flat[len(primitives):]:
        ax.set_visible(False)
    for ax, p in zip(axes.flat, primitives, strict=False):
        goals: set[int] = set()
        for ci, c in enumerate(controllers):
            rs = [r for r in records if r.primitive == p and r.controller == c]
            goals |= {r.goal for r in rs}
            x = np.array([r.goal for r in rs], dtype=float) + 0.15 * (ci - (len(controllers) - 1) / 2)
            y = np.array([r.value("path_err_mean_mm") for r in rs])
            ax.plot(x, y, MARKERS[ci % len(MARKERS)], ms=4, alpha=0.7, label=c if p == primitives[0] else None,
                    ls="none")
        ax.set_xticks(sorted(goals))
        ax.set_title(p, fontsize=9)
        ax.set_xlabel("goal")
        ax.set_ylabel("path error [mm]")
        ax.grid(True, lw=0.3)
    fig.legend(loc="outside lower center", ncol=max(len(controllers), 1), fontsize=7, frameon=False)
    fig.suptitle("path error E(executed, planned) per run", fontsize=9)
    _save(fig, path)
    plt.close(fig)


def timeseries_figure(path: Path, primitive: str, controllers: Sequence[str],
                      runs: Mapping[tuple[str, int, int], Mapping[str, np.ndarray]],
                      context: FigureContext | None = None) -> None:
    """s_min and the true clearance over time for trial 0 of every goal."""
    from matplotlib.lines import Line2D

    plt = _plt()
    ctx = context if context is not None else FigureContext()
    fig, axes = plt.subplots(2, 1, figsize=(8.0, 5.6), sharex=True, layout="constrained")
    cmap = plt.get_cmap("tab10")
    goals = sorted({g for (_, g, _) in runs})
    clearance_drawn = False
    for ci, c in enumerate(controllers):
        for gi, g in enumerate(goals):
            trials = sorted(t for (cc, gg, t) in runs if cc == c and gg == g)
            if not trials:
                continue
            r = runs[(c, g, trials[0])]
            t = np.asarray(r["t"])
            style = STYLES[ci % len(STYLES)]
            if "s_min_arm" in r:
                axes[0].plot(t, r["s_min_arm"], style, color=cmap(gi % 10), lw=1.0)
            clear = [np.asarray(r[k], dtype=float) for k in ("clearance_base", "clearance_arm") if k in r]
            if clear and np.any(np.isfinite(np.fmin.reduce(clear))):  # NaN: not measured (no scene)
                axes[1].plot(t, np.fmin.reduce(clear), style, color=cmap(gi % 10), lw=1.0)
                clearance_drawn = True
    thresholds = []
    for label, (s_l, s_h) in ctx.thresholds.items():  # thin grey lines named at their right end
        for value, name in ((s_l, "s_l"), (s_h, "s_h")):
            axes[0].axhline(value, color="0.45", lw=0.7)
            axes[0].annotate(f"{name} ({label})", (1.0, value), xycoords=("axes fraction", "data"),
                             xytext=(-2, 2), textcoords="offset points", ha="right", va="bottom", fontsize=6,
                             color="0.3")
            thresholds.append(Line2D([], [], color="0.45", lw=0.7, label=f"{name} = {value:g} ({label})"))
    axes[0].set_ylabel("s_min, arm position\nJacobian [m/rad]")
    axes[1].set_ylabel("true clearance [m]")
    axes[1].set_xlabel("t [s]")
    if clearance_drawn and ctx.safety_distance is not None:
        axes[1].axhline(ctx.safety_distance, color="r", lw=0.8, ls=":")
    elif not clearance_drawn:
        text = ("no obstacles in this experiment: no clearance to show" if not ctx.obstacles
                else "clearance not measured in these runs")
        axes[1].text(0.5, 0.5, text, transform=axes[1].transAxes, ha="center", va="center", fontsize=9,
                     color="0.3")
        axes[1].set_yticks([])
    for ax in axes:
        ax.grid(True, lw=0.3)
    handles = [Line2D([], [], color=cmap(gi % 10), lw=1.2, label=f"goal {g}") for gi, g in enumerate(goals)]
    handles += [Line2D([], [], color="k", lw=1.0, ls=STYLES[ci % len(STYLES)], label=c)
                for ci, c in enumerate(controllers)]
    handles += thresholds
    if clearance_drawn and ctx.safety_distance is not None:
        handles.append(Line2D([], [], color="r", lw=0.8, ls=":", label=f"safety distance {ctx.safety_distance:g} m"))
    fig.legend(handles=handles, loc="outside right upper", fontsize=7, frameon=False)
    axes[0].set_title(f"{primitive}: s_min and clearance over time (trial 0)", fontsize=9)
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
