"""The comparison's figures show what they claim: obstacles, goals, the frame, s_min's unit and the split
thresholds, legends off the data, "no obstacles" instead of an empty clearance panel."""

from __future__ import annotations

import numpy as np
import pytest

from wbqp.experiment.analysis import figures
from wbqp.experiment.analysis.figures import FigureContext, obstacle_outline
from wbqp.world.scene import Box, Cylinder


@pytest.fixture
def captured(monkeypatch):
    """The figures the writers would save (rendered, not written)."""
    figs = []

    def keep(fig, path):
        fig.canvas.draw()
        figs.append(fig)

    monkeypatch.setattr(figures, "_save", keep)
    monkeypatch.setattr(figures._plt(), "close", lambda fig: None)
    return figs


def runs(clearance: bool) -> dict:
    t = np.linspace(0.0, 5.0, 51)
    out = {}
    for g in (1, 2):
        planned = np.column_stack([0.4 + 0.02 * g * t, 0.1 * t, np.full_like(t, 0.1)])
        r = {"t": t, "ee_true": planned + 0.002, "planned_path": planned, "goal": planned[-1],
             "s_min_arm": 0.1 - 0.01 * t}
        r["clearance_base"] = 0.5 - 0.05 * t if clearance else np.full_like(t, np.nan)
        for c in ("baseline", "qp"):
            out[(c, g, 0)] = r
    return out


def test_outline_of_a_box_and_a_cylinder():
    box = Box((1.0, 0.0, 0.5), (0.2, 0.4, 1.0), yaw=np.pi / 2)
    top = obstacle_outline(box, 0, 1)
    np.testing.assert_allclose(np.ptp(top, axis=0), [0.4, 0.2], atol=1e-9)  # rotated by 90 degrees
    side = obstacle_outline(Cylinder((0.0, 0.0, 0.4), 0.1, 0.8), 0, 2)
    np.testing.assert_allclose(side.min(axis=0), [-0.1, 0.0], atol=1e-9)
    np.testing.assert_allclose(side.max(axis=0), [0.1, 0.8], atol=1e-9)


def _overlaps(a, b) -> bool:
    return not (a.x1 <= b.x0 or b.x1 <= a.x0 or a.y1 <= b.y0 or b.y1 <= a.y0)


def test_paths_figure_draws_obstacles_goals_frame_and_keeps_the_legend_off_the_data(captured, tmp_path):
    near = Box((0.6, 0.3, 0.3), (0.1, 0.1, 0.6), name="crate")
    far = Box((5.0, 0.0, 0.5), (0.1, 3.0, 1.0), name="far_wall")
    figures.paths_figure(tmp_path / "p.png", "prim", ["baseline", "qp"], runs(True),
                         FigureContext((near, far), {}, 0.05))
    fig = captured[-1]
    axes = fig.axes
    assert len(axes) == 2
    for ax in axes:
        assert len(ax.patches) == 2  # both obstacles drawn (the far one clipped by the view)
        stars = [line for line in ax.get_lines() if line.get_marker() == "*"]
        assert len(stars) == 2  # one per goal
        w, h = np.ptp(ax.get_xlim()), np.ptp(ax.get_ylim())
        assert min(w, h) >= figures.MIN_PANEL_RATIO * max(w, h) - 1e-9  # no squashed strip
    legend = fig.legends[0]
    title = legend.get_title().get_text()
    assert "world frame" in title and "far_wall" in title and "crate" not in title
    box = legend.get_window_extent()
    assert not any(_overlaps(box, ax.get_window_extent()) for ax in axes)


def test_timeseries_figure_has_units_thresholds_and_says_no_obstacles(captured, tmp_path):
    ctx = FigureContext((), {"baseline": (0.01, 0.085)}, 0.05)
    figures.timeseries_figure(tmp_path / "t.png", "prim", ["baseline", "qp"], runs(False), ctx)
    fig = captured[-1]
    s_ax, c_ax = fig.axes[:2]
    assert "[m/rad]" in s_ax.get_ylabel()
    levels = sorted({line.get_ydata()[0] for line in s_ax.get_lines() if len(set(line.get_ydata())) == 1})
    assert levels == pytest.approx([0.01, 0.085])
    assert any("no obstacles" in t.get_text() for t in c_ax.texts) and not c_ax.get_lines()
    labels = [t.get_text() for t in fig.legends[0].get_texts()]
    assert "s_l = 0.01 (baseline)" in labels and "s_h = 0.085 (baseline)" in labels
    assert not any(_overlaps(fig.legends[0].get_window_extent(), ax.get_window_extent()) for ax in fig.axes)
    with_scene = FigureContext((Box((1.0, 0.0, 0.5), (0.1, 1.0, 1.0)),), {}, 0.05)
    figures.timeseries_figure(tmp_path / "t2.png", "prim", ["baseline"], runs(True), with_scene)
    c_ax = captured[-1].axes[1]
    assert not c_ax.texts and any(np.allclose(line.get_ydata(), 0.05) for line in c_ax.get_lines())


def test_errors_figure_wraps_many_primitives(captured, tmp_path):
    from wbqp.experiment.analysis.summary import RunRecord

    prims = [f"p{i}" for i in range(8)]
    recs = []
    for p in prims:
        r = RunRecord("e", "youbot", "qp", p, 1, 0, 0)
        r.metrics = {"path_err_mean_mm": 1.0}
        recs.append(r)
    figures.errors_figure(tmp_path / "e.png", prims, ["qp"], recs)
    visible = [ax for ax in captured[-1].axes if ax.get_visible()]
    assert len(visible) == 8 and len({round(ax.get_position().y0, 3) for ax in visible}) == 2  # two rows of 4


def _note(path, text: str) -> None:
    """A stand-in figure: its text and the process that wrote it (or an error for the text "fail")."""
    import os

    if text == "fail":
        raise ValueError(f"cannot draw {path.name}")
    if text == "die":
        os._exit(3)
    path.write_text(f"{text} {os.getpid()}")


def test_the_figures_are_drawn_by_the_workers_and_a_figure_s_error_reaches_the_caller(tmp_path):
    import multiprocessing as mp
    import os

    from wbqp.experiment.batch.runner import call_in_processes as draw_figures

    tasks = [(_note, (tmp_path / f"f{k}.txt", str(k))) for k in range(5)]
    draw_figures(tasks, workers=2)
    written = [(tmp_path / f"f{k}.txt").read_text().split() for k in range(5)]
    assert [w[0] for w in written] == ["0", "1", "2", "3", "4"]
    forks = "fork" in mp.get_all_start_methods()
    assert all((int(w[1]) != os.getpid()) == forks for w in written)
    draw_figures(tasks[:2], workers=1)  # one worker: here
    assert all(int((tmp_path / f"f{k}.txt").read_text().split()[1]) == os.getpid() for k in range(2))
    bad = [(_note, (tmp_path / "a.txt", "a")), (_note, (tmp_path / "b.txt", "fail"))]
    for workers in (1, 2):
        with pytest.raises(ValueError, match="cannot draw b.txt"):
            draw_figures(bad, workers)


def test_a_figure_process_that_dies_is_an_error_not_a_wait(tmp_path):
    import multiprocessing as mp
    from concurrent.futures.process import BrokenProcessPool

    from wbqp.experiment.batch.runner import call_in_processes as draw_figures

    if "fork" not in mp.get_all_start_methods():
        pytest.skip("the figures are drawn in turn here: nothing forks")
    with pytest.raises(BrokenProcessPool):
        draw_figures([(_note, (tmp_path / "a.txt", "a")), (_note, (tmp_path / "b.txt", "die"))], workers=2)
