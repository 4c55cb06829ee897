"""Scene-test experiments (issues 19 and 27): one experiment per (scene, robot) over the shipped scenes
``experiments/scenes/{doorway,corridor,corner,clutter,low_wall}.yaml`` (closed into a room, issue 19), their open
twins ``*_open.yaml``, an isolated table (``table.yaml``) and no scene at all (``open``: travel with nothing within
the lasers' range), both controllers, the thesis's follower for the baseline and ``path_progress`` for the QP
(``executor.by_controller``), mild slip."""

from __future__ import annotations

from pathlib import Path

import yaml

SCENES_DIR = Path(__file__).resolve().parents[2] / "experiments" / "scenes"
SCENES = ("doorway", "corridor", "corner", "clutter", "low_wall")
#: open space (issue 27): the same scenes without their room, an isolated table, and no scene ("open")
OPEN_SCENES = ("doorway_open", "corridor_open", "corner_open", "clutter_open", "low_wall_open", "table", "open")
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
GOAL.update({f"{s}_open": GOAL[s] for s in SCENES})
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
    return exp


def write_scene_experiment(scene: str, robot: str, folder: Path, trials: int = 3) -> Path:
    path = folder / f"{scene}_{robot}.yaml"
    path.write_text(yaml.safe_dump(scene_experiment(scene, robot, trials), sort_keys=False))
    return path


def main() -> None:
    """``python tests/scenes/scene_experiments.py OUT [SCENE,...]``: the scene comparisons (3 trials, 2 workers) into
    OUT/<scene>_<robot>/ and their table (scene, robot, controller, success, collisions, limit violations, STOPPED
    runs, worst true clearance), the table of issue 19's note. The youBot behind the low wall runs
    qp_youbot_map.yaml, as its test does."""
    import sys

    from wbqp.control.registry import controller_path
    from wbqp.experiment.compare import CompareOptions, compare

    out = Path(sys.argv[1])
    scenes = sys.argv[2].split(",") if len(sys.argv) > 2 else (*SCENES, *OPEN_SCENES)
    out.mkdir(parents=True, exist_ok=True)
    print("| scene | robot | controller | success | collisions | limit violations | stopped runs | worst clearance [m] |")
    print("|---|---|---|---|---|---|---|---|")
    for scene in scenes:
        for robot in ROBOTS:
            exp = scene_experiment(scene, robot)
            if (scene, robot) in (("low_wall", "youbot"), ("low_wall_open", "youbot")):
                exp["controllers"] = ["baseline", str(controller_path("qp_youbot_map", "youbot"))]
            path = out / f"{scene}_{robot}.yaml"
            path.write_text(yaml.safe_dump(exp, sort_keys=False))
            result = compare(path, out / f"{scene}_{robot}",
                             CompareOptions(trials=3, workers=2, figures=False, progress=False))
            for row in result.summary:
                c = row["controller"]
                stopped = sum(1 for r in result.records if r.controller == c and str(r.reason).startswith("stopped"))
                print(f"| {scene} | {robot} | {c} | {round(float(row['success_rate']) * int(row['trials']))}/"
                      f"{row['trials']} | {row['collisions']} | {row['limit_violations']} | {stopped} "
                      f"| {float(row['worst_clearance_m']):.3f} |", flush=True)


if __name__ == "__main__":
    main()
