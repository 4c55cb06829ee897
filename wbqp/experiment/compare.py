"""``wbqp compare``: every controller of an experiment on the same references and noise seeds, then the tables,
the report, the figures and (optionally) the HTML playbacks. docs/experiment.md describes the outputs.

The experiment YAML is read by :func:`wbqp.experiment.spec.load_experiment`, its comparison section too (checked
at load, :class:`~wbqp.experiment.spec.CompareSpec`)::

    compare:
      trials: 10                    # trials per goal (default 1; --trials overrides)
      seed: 0                       # default sweep seed (--seed overrides)
      notes:                        # what the thesis observed at a goal (goals numbered from 1), quoted in the report
        square_wave_1: {4: "zero goal separation in x: the classic DMP cannot take off"}
      variants:                     # primitive -> the primitive it re-runs with the other DMP formulation
        square_wave_1_robust: square_wave_1
"""

from __future__ import annotations

import hashlib
import json
import math
import sys
from collections.abc import Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from wbqp.errors import InputError
from wbqp.experiment.analysis.summary import (
    TIMING_COLUMNS,
    RunRecord,
    csv_text,
    run_columns,
    run_rows,
    summarize,
    summary_columns,
    timing_rows,
)
from wbqp.experiment.batch.jobs import Job, JobOutcome, failure_path, plan_jobs, read_failure, run_path
from wbqp.experiment.batch.runner import SweepStats, call_in_processes, run_sweep
from wbqp.experiment.batch.sources import Sources
from wbqp.io import StagedOutputs, output_folder, remove_stale_temps

#: run-file keys kept in memory for the figures (the executed path is decimated by FIGURE_DECIMATION)
FIGURE_KEYS = ("t", "ee_true", "planned_path", "path_planned", "path_demo", "goal", "s_min_arm", "clearance_base",
               "clearance_arm")
FIGURE_DECIMATION = 5
#: where the runs execute: a local process pool, or Ray tasks (wbqp.experiment.batch.ray_engine)
ENGINES = ("local", "ray")


@dataclass(frozen=True)
class CompareOptions:
    """Options of one comparison (the CLI flags). ``primitives``: names or numbers from 1; ``goals``: numbers from
    1 (the convention of ``wbqp run`` too); None = all."""

    trials: int | None = None
    seed: int | None = None
    controllers: tuple[str, ...] | None = None
    primitives: tuple[str, ...] | None = None
    goals: tuple[int, ...] | None = None
    workers: int = 1
    no_slip: bool = False
    #: ``--no-localisation``: the controller believes odometry even where the experiment localises
    no_localisation: bool = False
    #: ``--sim``: the simulator backend (kinematic | mujoco) instead of the YAML's ``simulation.backend``
    sim: str | None = None
    html: bool = False
    figures: bool = True
    progress: bool = True
    #: ``local`` (a process pool of ``workers``) or ``ray`` (wbqp.experiment.batch.ray_engine)
    engine: str = "local"
    #: Ray cluster to join (``auto``, ``HOST:PORT``); None starts a local instance of ``workers`` CPUs
    address: str | None = None


@dataclass
class CompareResult:
    """What a comparison produced: rows of summary.csv and timing.csv, the per-run records, the sweep statistics."""

    out: Path
    summary: list[dict[str, object]]
    timing: list[dict[str, object]]
    records: list[RunRecord]
    stats: SweepStats
    files: list[str] = field(default_factory=list)
    #: the printed table: header and rows (the summary table, or the DMP study's table)
    table_header: tuple[str, ...] = ()
    table: list[list[str]] = field(default_factory=list)


def config_token(experiment_path: Path, no_slip: bool, controller_files: Sequence[Path],
                 scene_file: Path | None = None, sim: str | None = None, no_localisation: bool = False,
                 map_files: Sequence[Path] = ()) -> str:
    """sha256 over the experiment YAML, its scene YAML, the controller YAMLs, the localisation map's files and the
    options that change runs: a run file or a failure record made under another token is not reused on resume."""
    h = hashlib.sha256()
    h.update(Path(experiment_path).read_bytes())
    if scene_file is not None:
        h.update(Path(scene_file).read_bytes())
    for p in map_files:
        h.update(Path(p).read_bytes())
    for p in controller_files:
        h.update(Path(p).read_bytes())
    h.update(b"no_slip" if no_slip else b"slip")
    if no_localisation:
        h.update(b"no_localisation")
    if sim is not None:
        h.update(f"sim={sim}".encode())
    return h.hexdigest()[:16]


class SweepExperiment:
    """What a worker process holds: the loaded experiment; :meth:`run_job` runs one job and writes its run file."""

    def __init__(self, path: str, no_slip: bool, token: str, controller_files: dict[str, str],
                 sim: str | None = None, origin: dict[str, str] | None = None, no_localisation: bool = False):
        from wbqp.experiment.run import ControllerSource
        from wbqp.experiment.spec import load_experiment

        self.exp = load_experiment(path)
        self.sim = sim
        if no_slip:
            self.exp = self.exp.without_slip()
        if no_localisation:
            self.exp = self.exp.without_localisation()
        self.token = token
        #: every controller YAML read once per process (each run builds a fresh resolver from it)
        self.controllers = {label: ControllerSource.read(self.exp, file) for label, file in controller_files.items()}
        #: this process's copies of the files -> the driver's paths (a Ray worker's materialized Sources)
        self.origin = origin or {}

    def run_job(self, job: Job, path: Path) -> RunSummary:
        """Run ``job``, write its run file at ``path`` and return what :func:`collect` reads of that file (read back
        here, in the worker: the driver's records come from the file's bytes either way)."""
        from wbqp.control.runfile import save_run
        from wbqp.experiment.run import run_experiment

        _, arrays, meta = run_experiment(self.exp, self.controllers[job.controller], goal=job.goal,
                                         seed=job.seed, primitive=job.primitive_index, backend=self.sim)
        arrays["s_min_arm"] = arm_s_min(self.exp.robot, arrays["q_true"])
        meta.update(controller=job.controller, trial=job.trial, job=job.name, token=self.token, seed=job.seed)
        for key in ("experiment_file", "controller_file", "scene"):  # the driver's files, for `wbqp play`
            if isinstance(meta.get(key), str):
                meta[key] = self.origin.get(meta[key], meta[key])
        save_run(path, arrays, meta)
        return read_summary(path, self.exp.run.goal_tolerance, self.exp.run.safety_distance)


def arm_s_min(robot: Any, q: np.ndarray) -> np.ndarray:
    """Smallest singular value of the arm's position Jacobian (tool frame) at every configuration (T,): the same
    measure for every controller (the baseline's own s_min is of the weighted Jacobian it uses): the Jacobians of
    :meth:`~wbqp.robots.RobotModel.singular_values` (position rows of ``arm_jacobian``), decomposed in one stacked
    ``numpy.linalg.svd`` call (LAPACK's same routine on each matrix, without numpy's call overhead per tick)."""
    q = np.asarray(q, dtype=float)
    if q.shape[0] == 0:
        return np.zeros(0)
    J = np.stack([robot.arm_jacobian(qk)[:3] for qk in q])
    return np.linalg.svd(J, compute_uv=False)[:, -1]


def _build(path: str, no_slip: bool, token: str, controller_files: dict[str, str],
           sim: str | None = None, no_localisation: bool = False) -> SweepExperiment:
    return SweepExperiment(path, no_slip, token, controller_files, sim, no_localisation=no_localisation)


def check_controllers(exp: Any, files: dict[str, str]) -> None:
    """Build every controller of the comparison for the experiment's robot before the first run: a broken or
    unfitting config (e.g. base tasks with the base locked) stops the comparison with its one-line error."""
    from wbqp.control.registry import load_controller

    for file in files.values():
        resolver, _ = load_controller(file, exp.robot)
        if exp.scene is not None:
            resolver.set_scene(exp.scene, exp.localised_in_scene)


def _build_shipped(folder: Path, sources: Sources, no_slip: bool, token: str,
                   sim: str | None = None, no_localisation: bool = False) -> SweepExperiment:
    """A Ray worker's experiment: the shipped files written into ``folder`` (wbqp.experiment.batch.sources)."""
    m = sources.materialize(folder)
    origin = {str(m.experiment): sources.experiment_file,
              **{str(m.controllers[c]): sources.controller_files[c] for c in m.controllers}}
    if sources.scene_file is not None:
        origin[str(m.experiment.parent / "scene" / Path(sources.scene_file).name)] = sources.scene_file
    return SweepExperiment(str(m.experiment), no_slip, token, {c: str(p) for c, p in m.controllers.items()}, sim,
                           origin, no_localisation)


def controller_label(name: str) -> str:
    """Column label of a controller: its name, or a YAML file's stem."""
    return Path(name).stem if name.endswith((".yaml", ".yml")) else name


def controller_files(exp: Any, names: Sequence[str]) -> dict[str, str]:
    """Label -> YAML file of each controller name of a comparison of ``exp``, by the rule of ``wbqp run``
    (:func:`wbqp.control.registry.controller_path`)."""
    from wbqp.control.registry import controller_path

    return {controller_label(n): str(controller_path(n, exp.robot.name, exp.controllers, exp.path.parent))
            for n in names}


def _valid_run(token: str):
    from wbqp.control.runfile import load_run

    def check(path: Path) -> bool:
        try:
            meta = load_run(path)["meta"]
        except Exception:  # noqa: BLE001 - any unreadable file is simply not finished
            return False
        return isinstance(meta, dict) and meta.get("token") == token

    return check


def _slim(run: dict[str, Any]) -> dict[str, np.ndarray]:
    out = {k: np.asarray(run[k]) for k in FIGURE_KEYS if k in run}
    if "planned_path" not in out and "path_planned" in out:
        out["planned_path"] = out.pop("path_planned")
    for k in ("t", "ee_true", "s_min_arm", "clearance_base", "clearance_arm"):
        if k in out:
            out[k] = out[k][::FIGURE_DECIMATION]
    return out


@dataclass(frozen=True)
class RunSummary:
    """What the comparison keeps of one run file: its metrics (at the experiment's goal tolerance and safety
    distance), how it ended (:func:`_stop_reason`) and its slim arrays for the figures (:func:`_slim`)."""

    metrics: dict[str, float]
    reason: str
    slim: dict[str, np.ndarray]


def read_summary(path: Path, goal_tolerance: float, safety_distance: float) -> RunSummary:
    """The :class:`RunSummary` of the run file at ``path``."""
    from wbqp.control.runfile import load_run
    from wbqp.experiment.analysis.metrics import run_metrics

    run = load_run(path)
    return RunSummary(run_metrics(run, goal_tolerance, safety_distance), _stop_reason(run), _slim(run))


def collect(jobs: Sequence[Job], runs_dir: Path, experiment: str, robot: str, token: str,
            goal_tolerance: float, safety_distance: float, done: dict[str, RunSummary] | None = None
            ) -> tuple[list[RunRecord], dict[tuple[str, str, int, int], dict[str, np.ndarray]]]:
    """Per-run records (metrics from the run files, failures from their records) and slim arrays for the figures.
    ``done``: job name -> the summary its worker read of the run file it wrote (jobs run now; the others' files are
    read here)."""
    records, slim = [], {}
    done = done or {}
    for job in jobs:
        rec = RunRecord(experiment, robot, job.controller, job.primitive, job.goal + 1, job.trial, job.seed)
        reason = read_failure(failure_path(runs_dir, job), token)
        if reason is not None:
            rec.failed, rec.reason = True, reason
            rec.metrics = {"success": 0.0}
        else:
            summary = done.get(job.name) or read_summary(run_path(runs_dir, job), goal_tolerance, safety_distance)
            rec.metrics, rec.reason = summary.metrics, summary.reason
            slim[(rec.controller, job.primitive, job.goal + 1, job.trial)] = summary.slim
        records.append(rec)
    return records, slim


def _stop_reason(run: dict[str, Any]) -> str:
    """How a run that did not reach its goal ended (the loop's outcome: "stopped: <reason>", "stalled: ...",
    "timeout"); empty for a reached goal."""
    meta = run.get("meta", {})
    outcome = str(meta.get("outcome", "")) if isinstance(meta, dict) else ""
    return "" if outcome == "reached" else outcome


def compare(experiment_path: str | Path, out: str | Path, options: CompareOptions | None = None) -> CompareResult:
    """Run the comparison (module doc) and write every output file into ``out``."""
    from wbqp.config import load_yaml
    from wbqp.experiment.analysis.report import TABLE_HEADER, ReportInfo, report_markdown, table_rows
    from wbqp.experiment.run import run_warnings
    from wbqp.experiment.spec import load_experiment

    opt = options if options is not None else CompareOptions()
    path = Path(experiment_path).resolve()
    head = load_yaml(path)
    if "study" in head or not {"robot", "primitives"} & set(head.keys()):  # a DMP study (its keys checked there)
        return _study(head, Path(out))
    exp = load_experiment(path)
    for warning in run_warnings(exp, opt.sim):
        print(f"wbqp: warning: {warning}", file=sys.stderr)
    trials = opt.trials if opt.trials is not None else exp.compare.trials
    seed = opt.seed if opt.seed is not None else exp.compare.seed
    if trials < 1:
        raise InputError(f"--trials must be >= 1, got {trials}")
    if opt.workers < 1:
        raise InputError(f"--workers must be >= 1, got {opt.workers}")
    if seed < 0:
        raise InputError(f"--seed: expected an integer >= 0, got {seed}")
    check_engine(opt)
    names = list(opt.controllers) if opt.controllers else list(exp.controllers)
    if len(set(names)) != len(names):
        raise InputError(f"controllers listed twice: {names}")
    labels = [controller_label(n) for n in names]
    if len(set(labels)) != len(labels):
        raise InputError(f"controllers must have distinct names (file stems), got {labels}")
    files = controller_files(exp, names)
    check_controllers(exp, files)
    prims = [(p.name, p.goals.shape[0]) for p in exp.primitives]
    chosen = ({prims[exp.select_primitive(str(c), "--primitives")][0] for c in opt.primitives}
              if opt.primitives else None)
    goals = None
    if opt.goals:
        bad = [g for g in opt.goals if g < 1 or all(g > n for _, n in prims)]
        if bad:
            raise InputError(f"goals are numbered from 1 to at most {max(n for _, n in prims)}, got {bad}")
        goals = [g - 1 for g in opt.goals]
    jobs = [j for j in plan_jobs(labels, prims, trials, seed, goals) if chosen is None or j.primitive in chosen]
    notes, variants = dict(exp.compare.notes), dict(exp.compare.variants)
    scene_file = getattr(exp.scene, "file", None) if exp.scene is not None else None
    token = config_token(path, opt.no_slip, [Path(f) for f in files.values()],
                         Path(scene_file) if scene_file is not None else None, opt.sim, opt.no_localisation,
                         exp.localisation.files() if exp.localisation.enabled else ())
    out_dir = output_folder(out)
    runs_dir = out_dir / "runs"
    for folder in (out_dir, runs_dir):
        remove_stale_temps(folder)
    build, args = ((_build_shipped, (Sources.read(path, files), opt.no_slip, token, opt.sim, opt.no_localisation))
                   if opt.engine == "ray" else
                   (_build, (str(path), opt.no_slip, token, files, opt.sim, opt.no_localisation)))
    done: dict[str, RunSummary] = {}

    def keep(out: JobOutcome) -> None:
        if isinstance(out.result, RunSummary):
            done[out.job.name] = out.result

    stats = run_sweep(jobs, runs_dir, build, args, workers=opt.workers, validate=_valid_run(token), token=token,
                      progress=opt.progress, engine=opt.engine, address=opt.address, on_outcome=keep)
    tol, d_safe = exp.run.goal_tolerance, exp.run.safety_distance
    records, slim = collect(jobs, runs_dir, exp.name, exp.robot.name, token, tol, d_safe, done)
    summary = summarize(records, order=labels)
    timing = timing_rows(records)
    written = ["summary.csv", "runs.csv", "timing.csv"]
    with StagedOutputs(out_dir) as staged:  # every output replaces the old one only when all are complete
        staged.write_text("summary.csv", csv_text(summary, summary_columns(records)))
        staged.write_text("runs.csv", csv_text(run_rows(records), run_columns(records)))
        staged.write_text("timing.csv", csv_text(timing, TIMING_COLUMNS))
        used = [p for p, _ in prims if chosen is None or p in chosen]
        figures = (write_figures(staged, used, labels, records, slim, _figure_context(exp, files),
                                 opt.workers if opt.engine == "local" else 1)
                   if opt.figures else [])
        info = ReportInfo(exp.name, exp.description, exp.robot.name, labels, trials, seed, tol, d_safe, notes,
                          {p.name: p.dmp.formulation for p in exp.primitives}, variants, exp.robot.joint_names)
        sweep = (f"Sweep: {stats.planned} runs planned, {stats.skipped} reused from an earlier sweep, {stats.ran} run "
                 f"now{'' if opt.no_slip is False else ', base slip switched off (--no-slip)'}"
                 f"{'' if opt.sim is None else f', simulator backend {opt.sim} (--sim)'}"
                 f"{'' if not opt.no_localisation else ', localisation switched off (--no-localisation)'}.")
        staged.write_text("report.md", report_markdown(info, summary, timing, records, figures, sweep))
        written += ["report.md", *figures]
        if opt.html:
            written += write_htmls(staged, jobs, runs_dir, used, labels)
        staged.write_text("sweep.json", json.dumps({
            "experiment": str(path), "trials": trials, "seed": seed, "controllers": labels, "token": token,
            "planned": stats.planned, "skipped": stats.skipped, "ran": stats.ran, "failed_now": stats.failed,
            "seconds": round(stats.seconds, 3), "runs_per_second": _finite_or_none(stats.runs_per_second),
            "workers": opt.workers, "no_slip": opt.no_slip, "engine": opt.engine,
            **({"no_localisation": True} if opt.no_localisation else {}),
            **({"sim": opt.sim} if opt.sim is not None else {})},
            indent=2) + "\n")
        staged.commit()
    tmap = {(t["experiment"], t["robot"], t["controller"], t["primitive"], t["goal"]): t for t in timing}
    return CompareResult(out_dir, summary, timing, records, stats, written, TABLE_HEADER,
                         table_rows(summary, tmap))


def check_engine(opt: CompareOptions) -> None:
    """``--engine``/``--address``: a known engine, an address only for Ray, Ray installed and the address
    answering when asked for."""
    if opt.engine not in ENGINES:
        raise InputError(f"--engine: expected one of {list(ENGINES)}, got {opt.engine!r}")
    if opt.address is not None and opt.engine != "ray":
        raise InputError("--address joins a Ray cluster: it needs --engine ray")
    if opt.engine == "ray":
        from wbqp.experiment.batch.ray_engine import require_ray

        require_ray(opt.address)


def _study(node: Any, out: Path) -> CompareResult:
    """The DMP parameter study branch (``study:`` section; wbqp.experiment.study)."""
    import time

    from wbqp.experiment.study import STUDY_HEADER, run_dmp_study, study_formulations, study_table

    study_formulations(node)
    output_folder(out)
    t0 = time.perf_counter()
    rows, timing, files = run_dmp_study(node, out)
    stats = SweepStats(len(rows), 0, len(rows), 0, time.perf_counter() - t0)
    return CompareResult(out, rows, timing, [], stats, files, STUDY_HEADER, study_table(rows))


def _finite_or_none(x: float) -> float | None:
    return round(x, 3) if math.isfinite(x) else None


def _figure_context(exp: Any, files: dict[str, str]) -> Any:
    """The scene's obstacles, the baselines' split thresholds (s_l, s_h) and the safety distance for the figures."""
    from wbqp.config import load_yaml
    from wbqp.experiment.analysis.figures import FigureContext

    thresholds = {}
    for label, file in files.items():
        node = load_yaml(file)
        split = node.raw("split", None)
        if node.raw("type", None) == "baseline" and isinstance(split, dict) and {"s_low", "s_high"} <= set(split):
            thresholds[label] = (float(split["s_low"]), float(split["s_high"]))
    obstacles = exp.scene.primitives() if exp.scene is not None else ()
    return FigureContext(obstacles, thresholds, float(exp.run.safety_distance))


def write_figures(out: StagedOutputs, primitives: Sequence[str], controllers: Sequence[str],
                  records: Sequence[RunRecord], slim: dict[tuple[str, str, int, int], dict[str, np.ndarray]],
                  context: Any = None, workers: int = 1) -> list[str]:
    """paths_<primitive>.png, timeseries_<primitive>.png, errors.png, staged in ``out``; returns the file names.
    Drawn by ``workers`` forked processes (:func:`~wbqp.experiment.batch.runner.call_in_processes`; each file by
    one, atomically), matplotlib imported before the fork so that they inherit it."""
    from wbqp.experiment.analysis.figures import _plt, errors_figure, paths_figure, timeseries_figure

    names, tasks = [], []
    for p in primitives:
        runs = {(c, g, t): v for (c, pp, g, t), v in slim.items() if pp == p}
        if not runs:
            continue
        first = {k: v for k, v in runs.items() if k[2] == min(t for (_, _, t) in runs)}
        tasks += [(paths_figure, (out.path(f"paths_{p}.png"), p, controllers, runs, context)),
                  (timeseries_figure, (out.path(f"timeseries_{p}.png"), p, controllers, first, context))]
        names += [f"paths_{p}.png", f"timeseries_{p}.png"]
    if records:
        tasks.append((errors_figure, (out.path("errors.png"), list(primitives), list(controllers), records)))
        names.append("errors.png")
    call_in_processes(tasks, workers, before_fork=_plt)
    return names


def write_htmls(out: StagedOutputs, jobs: Sequence[Job], runs_dir: Path, primitives: Sequence[str],
                controllers: Sequence[str]) -> list[str]:
    """One meshcat HTML per (primitive, goal): trial 0 of every controller replayed together, staged in ``out``."""
    from wbqp.viz.html import write_html

    first_trial = min(j.trial for j in jobs)
    names = []
    for p in primitives:
        for g in sorted({j.goal for j in jobs if j.primitive == p}):
            runs = [run_path(runs_dir, j) for c in controllers for j in jobs
                    if j.primitive == p and j.goal == g and j.trial == first_trial and j.controller == c]
            runs = [r for r in runs if r.is_file()]
            if runs:
                name = f"{p}_g{g + 1}.html"
                write_html(runs, out.path(name), title=f"{p} goal {g + 1}: " + " vs ".join(controllers))
                names.append(name)
    return names


def summary_json(result: CompareResult) -> dict[str, Any]:
    """The JSON form of a comparison (``--json``); NaN becomes null."""
    return _clean({
        "out": str(result.out), "files": result.files, "summary": result.summary, "timing": result.timing,
        "sweep": {"planned": result.stats.planned, "skipped": result.stats.skipped, "ran": result.stats.ran,
                  "failed_now": result.stats.failed, "seconds": result.stats.seconds,
                  "runs_per_second": result.stats.runs_per_second}})


def _clean(x: Any) -> Any:
    if isinstance(x, dict):
        return {str(k): _clean(v) for k, v in x.items()}
    if isinstance(x, (list, tuple)):
        return [_clean(v) for v in x]
    if isinstance(x, (np.integer, np.bool_)):
        return x.item()
    if isinstance(x, (float, np.floating)):
        return float(x) if math.isfinite(float(x)) else None
    return x


@dataclass(frozen=True)
class Comparison:
    """An in-process comparison (:func:`compare_resolvers`): one record per run and the summary rows (the columns of
    summary.csv)."""

    records: tuple[RunRecord, ...]
    summary: list[dict[str, object]]

    def table(self) -> str:
        """The summary as the text table ``wbqp compare`` prints."""
        from wbqp.experiment.analysis.report import TABLE_HEADER, table_rows, text_table

        timing = {(t["experiment"], t["robot"], t["controller"], t["primitive"], t["goal"]): t
                  for t in timing_rows(self.records)}
        return text_table(TABLE_HEADER, table_rows(self.summary, timing))


def compare_resolvers(exp: Any, controllers: dict[str, Any], *, trials: int | None = None, seed: int | None = None,
                      goals: Sequence[int] | None = None, primitives: Sequence[str] | None = None,
                      backend: str | None = None) -> Comparison:
    """Every controller of ``controllers`` (label -> resolver object, controller YAML path or name) on the same
    references and noise seeds as ``wbqp compare`` (:func:`~wbqp.experiment.batch.jobs.job_seed`), in this process,
    without files: for resolvers built or changed in Python. ``goals``: numbers from 1; ``primitives``: names or
    numbers from 1; ``trials``, ``seed``: default the experiment's ``compare:`` section."""
    from wbqp.experiment.analysis.metrics import run_metrics
    from wbqp.experiment.run import run_experiment

    trials = exp.compare.trials if trials is None else trials
    seed = exp.compare.seed if seed is None else seed
    if trials < 1 or seed < 0:
        raise InputError(f"compare_resolvers: trials >= 1 and seed >= 0, got {trials} and {seed}")
    prims = [(p.name, p.goals.shape[0]) for p in exp.primitives]
    chosen = {prims[exp.select_primitive(str(c), "primitives")][0] for c in primitives} if primitives else None
    goal_index = [exp.select_goal(0, g, "goals") for g in goals] if goals else None
    records = []
    for job in plan_jobs(list(controllers), prims, trials, seed, goal_index):
        if chosen is not None and job.primitive not in chosen:
            continue
        run = run_experiment(exp, controllers[job.controller], goal=job.goal, seed=job.seed,
                             primitive=job.primitive_index, backend=backend)
        arrays = {**run.arrays, "s_min_arm": arm_s_min(exp.robot, run.arrays["q_true"])}
        rec = RunRecord(exp.name, exp.robot.name, job.controller, job.primitive, job.goal + 1, job.trial, job.seed)
        rec.metrics = run_metrics(arrays, exp.run.goal_tolerance, exp.run.safety_distance)
        rec.reason = "" if run.outcome == "reached" else run.outcome
        records.append(rec)
    return Comparison(tuple(records), summarize(records, order=list(controllers)))
