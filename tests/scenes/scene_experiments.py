"""Scene-test experiments (issues 19 and 27): one experiment per (scene, robot) over the shipped scenes
``experiments/scenes/{doorway,corridor,corner,clutter,low_wall,table}.yaml``, all of them in open space (issue 27:
no room around them, most beams return nothing within range), and no scene at all (``open``: travel with nothing
within the lasers' range), both controllers, the thesis's follower for the baseline and ``path_progress`` for the
QP (``executor.by_controller``), mild slip. The low wall's experiment has a map (:data:`MAPPED`)."""

from __future__ import annotations

import json
import math
from pathlib import Path

import numpy as np
import yaml

SCENES_DIR = Path(__file__).resolve().parents[2] / "experiments" / "scenes"
#: the scenes of issue 19 (reopened by issue 27), an isolated table and no scene at all ("open", issue 27)
SCENES = ("doorway", "corridor", "corner", "clutter", "low_wall", "table", "open")
ROBOTS = ("youbot", "hsr", "tiago")

#: the start of each robot: experiment ``start`` section (positions in base_link at the start [m])
START = {
    "youbot": {"base": [0.0, 0.0, 0.0], "tool_position": [0.42, 0.0, 0.15], "arm_seed": [2.95, 2.2, -1.5, 2.2, 2.923]},
    "hsr": {"base": [0.0, 0.0, 0.0], "tool_position": [0.45, 0.078, 0.60], "arm_seed": "reach"},
    "tiago": {"base": [0.0, 0.0, 0.0], "arm_seed": "home"},
}
#: the goal of each (scene, robot), base_link at the start [m]: beyond the door, down the corridor, in the corner,
#: through the boxes, behind and above the low wall (its top is 0.25 m above the floor)
GOAL = {
    "doorway": {"youbot": [1.8, 0.0, 0.15], "hsr": [1.8, 0.078, 0.60], "tiago": [1.8, 0.158, 0.62]},
    "corridor": {"youbot": [1.9, 0.0, 0.15], "hsr": [1.9, 0.0, 0.60], "tiago": [1.9, 0.0, 0.62]},
    "corner": {"youbot": [1.05, -0.40, 0.15], "hsr": [1.05, -0.35, 0.60], "tiago": [1.0, -0.30, 0.62]},
    "clutter": {"youbot": [1.45, 0.0, 0.15], "hsr": [1.45, 0.0, 0.60], "tiago": [1.45, 0.0, 0.62]},
    "low_wall": {"youbot": [1.0, 0.0, 0.30], "hsr": [1.05, 0.0, 0.50], "tiago": [1.05, 0.0, 0.60]},
    # above the isolated table's top (0.40 m), just past its near edge (x = 0.9)
    "table": {"youbot": [0.95, 0.0, 0.50], "hsr": [0.95, 0.078, 0.55], "tiago": [0.95, 0.158, 0.60]},
}
GOAL["open"] = GOAL["doorway"]  # 1.8 m straight ahead


def scene_experiment(scene: str, robot: str, trials: int = 3) -> dict:
    """The experiment mapping of one (scene, robot)."""
    goal = GOAL[scene][robot]
    exp = {
        "name": f"{scene}_{robot}",
        "robot": robot,
        "scene": str(SCENES_DIR / f"{scene}.yaml") if scene != "open" else None,
        "simulation": {"dt": 0.01, "slip": {"multiplicative": 0.02, "additive": [0.002, 0.002, 0.005]},
                       "odometry": "measured"},
        "start": START[robot],
        "primitives": [{"name": scene, "learn": False,
                        "demo": {"shape": "straight", "end": goal, "duration": 6.0, "dt": 0.01},
                        "goals": [goal]}],
        "executor": {"type": "path_follower", "k_ff": 60, "k_fb": 10, "speed_cap": 0.1, "waypoint_tolerance": 0.005,
                     "goal_tolerance": 0.002,
                     "by_controller": {"qp": {"type": "path_progress", "k_fb": 10, "speed_cap": 0.1,
                                              "lookahead": 0.01, "goal_tolerance": 0.002}}},
        "run": {"max_time": 40.0, "goal_tolerance": 0.02, "safety_distance": 0.05, "stall_time": 3.0},
        "controllers": ["baseline", "qp"],
        "compare": {"trials": trials, "seed": 0},
    }
    if robot == "youbot":
        exp["tool_frame"] = "gripper_tcp"
    if scene in MAPPED:
        exp["localisation"] = {"enabled": True}
    return exp


#: the scenes whose experiment has a map (issue 23): the robot localises in the scene, which is then its map with
#: the true heights (a planar laser alone takes the low wall for a 1 m prism, and the youBot's arm cannot reach
#: over it)
MAPPED = ("low_wall",)


#: the most velocity reversals per second a scene test allows a QP run on any joint (issue 27)
MAX_REVERSALS_PER_S = 2.0


def acceleration_excess(run_file: Path) -> float:
    """max over ticks and joints of |qd_k - qd_(k-1)| / (a_max dt) - 1 of a run file (qd_(-1) = 0: the run starts at
    rest), a_max from the run's controller config (``constraints.acceleration.max``); -inf without one. <= 0: every
    commanded acceleration within its bound."""
    with np.load(run_file, allow_pickle=False) as a:
        config = json.loads(str(a["meta"]))["config"] or {}
        acc = (config.get("constraints") or {}).get("acceleration")
        if not acc:
            return -math.inf
        qd, t = a["qd_cmd"], a["t"]
    dt = float(np.median(np.diff(t)))
    steps = np.abs(np.diff(np.vstack([np.zeros(qd.shape[1]), qd]), axis=0))
    return float((steps / (np.asarray(acc["max"], float) * dt)).max() - 1.0)


def command_problems(out: Path, controller: str, tol: float = 1e-9) -> list[str]:
    """What a scene test does not allow in the QP runs of a comparison folder: a joint reversing more than
    :data:`MAX_REVERSALS_PER_S` times a second (runs.csv), a commanded acceleration beyond its bound (the run files)."""
    import csv

    problems = []
    with open(out / "runs.csv", newline="") as f:
        for r in csv.DictReader(f):
            if r["controller"] == controller and float(r["reversals_per_s"]) > MAX_REVERSALS_PER_S:
                problems.append(f"trial {r['trial']}: {r['reversals_per_s']} reversals/s (entry {r['reversal_joint']})")
    for run in sorted((out / "runs").glob(f"{controller}__*.npz")):
        excess = acceleration_excess(run)
        if excess > tol:
            problems.append(f"{run.name}: a commanded acceleration {1.0 + excess:.3f} times its bound")
    return problems


def write_scene_experiment(scene: str, robot: str, folder: Path, trials: int = 3) -> Path:
    path = folder / f"{scene}_{robot}.yaml"
    path.write_text(yaml.safe_dump(scene_experiment(scene, robot, trials), sort_keys=False))
    return path


def main() -> None:
    """``python tests/scenes/scene_experiments.py OUT [SCENE,...]``: the scene comparisons (3 trials, 2 workers) into
    OUT/<scene>_<robot>/ and their table (scene, robot, controller, success, collisions, limit violations, STOPPED
    runs, worst true clearance), the table of issue 19's note."""
    import sys

    from wbqp.experiment.compare import CompareOptions, compare

    out = Path(sys.argv[1])
    scenes = sys.argv[2].split(",") if len(sys.argv) > 2 else SCENES
    out.mkdir(parents=True, exist_ok=True)
    print("| scene | robot | controller | success | collisions | limit violations | stopped runs | worst clearance [m] "
          "| max reversals/s | max acceleration / bound |")
    print("|---|---|---|---|---|---|---|---|---|---|")
    for scene in scenes:
        for robot in ROBOTS:
            exp = scene_experiment(scene, robot)
            path = out / f"{scene}_{robot}.yaml"
            path.write_text(yaml.safe_dump(exp, sort_keys=False))
            result = compare(path, out / f"{scene}_{robot}",
                             CompareOptions(trials=3, workers=2, figures=False, progress=False))
            for row in result.summary:
                c = row["controller"]
                stopped = sum(1 for r in result.records if r.controller == c and str(r.reason).startswith("stopped"))
                runs = sorted((out / f"{scene}_{robot}" / "runs").glob(f"{c}__*.npz"))
                excess = max((acceleration_excess(r) for r in runs), default=-math.inf)
                ratio = f"{1.0 + excess:.3f}" if math.isfinite(excess) else "no bound"
                print(f"| {scene} | {robot} | {c} | {round(float(row['success_rate']) * int(row['trials']))}/"
                      f"{row['trials']} | {row['collisions']} | {row['limit_violations']} | {stopped} "
                      f"| {float(row['worst_clearance_m']):.3f} | {float(row['max_reversals_per_s']):.2f} | {ratio} |",
                      flush=True)


if __name__ == "__main__":
    main()
