"""wbqp: whole-body motion of mobile manipulators.

Pipeline of one control tick::

    reference (DMP) -> executor -> resolver (baseline split+WDLS | QP) -> simulator -> scanner -> metrics

The public API (imported on first use, so that ``import wbqp`` stays fast; README.md has an example)::

    robot = wbqp.load_robot("youbot")                                  # a RobotModel (pinocchio)
    qp = wbqp.load_controller("qp", robot)                             # or a YAML path, or build_controller(config)
    exp = wbqp.load_experiment("experiments/youbot_arm_only.yaml")     # every section checked, typed
    run = wbqp.run_experiment(exp, qp, goal=0)                         # a name, a YAML or a resolver object
    run.metrics()["goal_err_mm"]; run.save("run.npz"); run.write_html("run.html")
    wbqp.compare_resolvers(exp, {"qp": qp, "baseline": "baseline"})    # in process; wbqp.compare: files, workers
"""

from __future__ import annotations

from wbqp._lazy import lazy_exports

__version__ = "0.1.0"

_EXPORTS = {
    # robots
    "load_robot": "robots.loader", "RobotModel": "robots.model",
    # controllers: YAML or Python, and the one resolver interface
    "load_controller": "api", "controller_config": "api", "build_controller": "api", "configure": "api",
    "QPResolver": "control.qp.resolver", "BaselineResolver": "control.baseline",
    "Resolver": "control.interface", "ResolverInput": "control.interface", "ResolverOutput": "control.interface",
    "Status": "control.interface",
    # tasks and constraints of the QP
    "FrameTask": "tasks", "PostureTask": "tasks", "BaseRegularizationTask": "tasks", "ManipulabilityTask": "tasks",
    "BaseOrientationTask": "tasks", "JointVelocityLimit": "tasks", "JointPositionLimit": "tasks",
    "BaseVelocityLimit": "tasks", "AccelerationLimit": "tasks", "BaseObstacleDamper": "tasks",
    "ArmObstacleDamper": "tasks", "variable_columns": "tasks.base",
    # executors and the loop
    "Executor": "control.executors", "Command": "control.executors", "PathFollower": "control.executors",
    "PathProgress": "control.executors", "TimeTracker": "control.executors", "OnlineDMP": "control.executors",
    "run_loop": "control.loop",
    # experiments, runs, comparisons, metrics, playback
    "load_experiment": "experiment.spec", "Experiment": "experiment.spec", "ExecutorSpec": "control.executors",
    "plan": "experiment.plan", "run_experiment": "experiment.run", "ExperimentRun": "experiment.run",
    "compare": "experiment.compare", "CompareOptions": "experiment.compare",
    "compare_resolvers": "experiment.compare", "run_metrics": "experiment.analysis.metrics",
    "load_run": "control.runfile", "save_run": "control.runfile",
    "write_html": "viz.html", "load_playback": "viz.playback", "play_live": "viz.live",
}

__all__ = ["__version__", *_EXPORTS]  # noqa: PLE0604 - the keys of a str -> str mapping

__getattr__, __dir__ = lazy_exports(globals(), _EXPORTS)
