"""MuJoCo backend (wbqp/sim/physics.py, ``simulation.backend: mujoco``): the model built from the URDF matches
pinocchio's, stiff actuators follow the kinematic simulator, the ``mj_multiRay`` scanner agrees with wbqp's, the
engine reports a hand driven into a table (and none with the QP's arm rows), run files name the backend.

Skipped without the ``mujoco`` extra, unless WBQP_REQUIRE_MUJOCO=1 (CI), which turns the skip into a failure."""

from __future__ import annotations

import dataclasses
import json
import math
import os
from pathlib import Path

import numpy as np
import pytest
import yaml

try:
    import mujoco  # noqa: F401
except ImportError:
    if os.environ.get("WBQP_REQUIRE_MUJOCO") == "1":
        pytest.fail("WBQP_REQUIRE_MUJOCO=1 but the mujoco package is not installed (pip install '.[mujoco]')",
                    pytrace=False)
    pytest.skip("the mujoco extra is not installed", allow_module_level=True)

from wbqp.cli import main
from wbqp.control.interface import ResolverInput, Status
from wbqp.control.qp import default_config_path, qp_from_mapping
from wbqp.control.runfile import OPTIONAL_KEYS, REQUIRED_KEYS, load_run
from wbqp.errors import ConfigError
from wbqp.experiment.analysis.metrics import run_metrics
from wbqp.experiment.run import run_experiment
from wbqp.experiment.spec import load_experiment
from wbqp.robots import load_robot
from wbqp.sim.distances import CollisionDistances, FootprintClearance
from wbqp.sim.physics import Engine, PhysicsScanner, PhysicsSimulator, PhysicsTruth
from wbqp.sim.scanner import RobotScanner
from wbqp.sim.simulator import SimConfig
from wbqp.world.scene import Scene

EXP = Path(__file__).resolve().parents[2] / "experiments"
#: stiff actuators for the comparison with the kinematic simulator: gains far above the links' inertia over the
#: engine step, force limits that never bind
STIFF = {"base_kv": (1e6, 1e6, 1e5), "base_force": (1e7, 1e7, 1e7), "arm_kv": 2000.0}


def stiff(robot):
    robot.physics = dataclasses.replace(robot.physics, arm_force=(1e6,) * robot.n_arm, **STIFF)
    return robot


@pytest.mark.parametrize("name", ["youbot", "hsr"])
def test_model_from_the_urdf_has_the_collision_shapes_and_groups_of_pinocchio(name):
    """Every robot geom of the MuJoCo model sits where pinocchio places a collision shape (random configurations,
    round-off), in the same base/arm group; the joints are the public layout's."""
    robot = load_robot(name)
    scene = Scene.from_yaml(EXP / "scenes" / f"{'youbot_whole_body' if name == 'youbot' else 'hsr_pick_place'}.yaml")
    eng = Engine(robot, scene, 0.01)
    coll = CollisionDistances(robot, scene)
    assert len(eng.robot_geoms) == len(coll.groups) and len(eng.scene_geoms) == len(scene.primitives())
    assert eng.model.nq == robot.nq and eng.model.nu == robot.nq
    rng = np.random.default_rng(1)
    import pinocchio as pin

    for _ in range(5):
        q = robot.random_configuration(rng, base_box=0.5)
        eng.set_q(q)
        gd = robot.collision_model.createData()
        pin.updateGeometryPlacements(robot.pin_model, robot.pin_data, robot.collision_model, gd, robot.to_pin(q))
        ours = np.array([M.translation for M in gd.oMg])
        for k, g in enumerate(eng.robot_geoms):
            gap = np.linalg.norm(ours - eng.data.geom_xpos[g], axis=1)
            match = int(np.argmin(gap))
            assert gap[match] < 1e-9
            assert (coll.groups[match] == "arm") == bool(eng.arm_geom[k])


def _slip_off(exp, max_time):
    return exp.without_slip().with_run(max_time=max_time)


@pytest.mark.parametrize("experiment,primitive,max_time", [("youbot_whole_body", 0, 6.0), ("hsr_pick_place", 0, 6.0)])
def test_stiff_actuators_follow_the_kinematic_run_within_2_mm(experiment, primitive, max_time):
    """Slip off, no contact: the QP's tool path on MuJoCo stays within 2 mm of the kinematic run of the same seed
    at every tick (the first ``max_time`` seconds; docs/sim.md gives the whole runs), odometry = truth."""
    exp = load_experiment(EXP / f"{experiment}.yaml")
    stiff(exp.robot)
    exp = _slip_off(exp, max_time)
    _, kin, meta_k = run_experiment(exp, "qp", goal=0, seed=0, primitive=primitive)
    _, phy, meta_p = run_experiment(exp, "qp", goal=0, seed=0, primitive=primitive, backend="mujoco")
    assert meta_k["sim_backend"] == "kinematic" and meta_p["sim_backend"] == "mujoco"
    assert not np.any(phy["contact_count"])
    n = min(kin["t"].shape[0], phy["t"].shape[0])
    assert n > 100 and abs(kin["t"].shape[0] - phy["t"].shape[0]) <= 5
    gap = np.linalg.norm(kin["ee_true"][:n, :3] - phy["ee_true"][:n, :3], axis=1)
    assert gap.max() < 2e-3
    assert np.abs(phy["q_true"] - phy["q_odom"]).max() < 1e-9


def _scenes():
    return sorted((EXP / "scenes").glob("*.yaml"))


@pytest.mark.parametrize("scene_file", _scenes(), ids=lambda p: p.stem)
def test_scanner_agrees_with_wbqp_scanner_within_1_mm(scene_file):
    """Both robots' base lasers at random free base poses in each shipped scene: the same beams return, each range within
    1 mm (mj_multiRay against the scene geoms vs wbqp's slab/quadratic ray caster)."""
    scene = Scene.from_yaml(scene_file)
    rng = np.random.default_rng(2)
    for name in ("youbot", "hsr"):
        robot = load_robot(name)
        eng = Engine(robot, scene, 0.01)
        ours = RobotScanner(robot, scene)
        theirs = RobotScanner(robot, scene)
        theirs.scanner = PhysicsScanner(eng, ours.scanner.spec, ours.scanner.height)
        free = FootprintClearance(robot.footprint, scene)
        compared = poses = 0
        while poses < 12 or (compared <= 100 and poses < 400):  # an open scene (the table) returns few beams a pose
            q = robot.neutral()
            q[:3] = rng.uniform(-1.2, 1.2), rng.uniform(-1.2, 1.2), rng.uniform(-math.pi, math.pi)
            if free(*q[:3]).min_distance <= 0.0:  # the robot cannot stand inside an obstacle
                continue
            poses += 1
            a, b = ours.scan(q).ranges, theirs.scan(q).ranges
            valid = np.isfinite(a)
            np.testing.assert_array_equal(a[~valid], b[~valid])  # the same +inf (no return) and -inf beams
            assert np.abs(a[valid] - b[valid]).max(initial=0.0) < 1e-3
            compared += int(valid.sum())
        assert compared > 100


def test_scanner_noise_and_dropout_are_the_spec_s_and_seeded():
    """Same spec, same seed: the MuJoCo scanner's noise and dropout are those of wbqp's scanner (same draws)."""
    robot = load_robot("hsr")
    scene = Scene.from_yaml(EXP / "scenes" / "hsr_grasping.yaml")
    spec = dataclasses.replace(robot.scanner, noise=0.01, dropout=0.2)
    ours = RobotScanner(robot, scene, seed=5, spec=spec)
    theirs = RobotScanner(robot, scene, seed=5, spec=spec)
    theirs.scanner = PhysicsScanner(Engine(robot, scene, 0.01), spec, ours.scanner.height, seed=5)
    q = robot.neutral()
    a, b = ours.scan(q), theirs.scan(q)
    np.testing.assert_array_equal(np.isnan(a.ranges), np.isnan(b.ranges))  # the same dropouts
    assert 0.1 < np.isnan(a.ranges).mean() < 0.9
    valid = a.valid
    np.testing.assert_array_equal(a.ranges[~valid], b.ranges[~valid])
    np.testing.assert_allclose(a.ranges[valid], b.ranges[valid], atol=1e-9)
    np.testing.assert_allclose(a.points_world[valid], b.points_world[valid], atol=1e-9)


def _pushed_down(robot, resolver, scene, ticks=300, speed=0.1):
    """The HSR's hand, 0.12 m above a table top, commanded straight down at ``speed`` through the MuJoCo simulator;
    the engine's ground truth (contacts per tick) over the run."""
    q0 = robot.named_configuration("reach")
    x, _ = robot.frame_pose(q0)
    sim = PhysicsSimulator(robot, scene, SimConfig(backend="mujoco"), q0)
    truth = PhysicsTruth(sim.engine, ticks + 1)
    resolver.reset(q0)
    inp = ResolverInput(0.0, 0.01, q0.copy(), np.zeros(robot.nv), np.array([0.0, 0.0, -speed, 0.0, 0.0, 0.0]), x,
                        np.eye(3))
    truth(sim.q_true)
    for _ in range(ticks):
        inp.q[:] = sim.q_odom
        out = resolver.solve(inp)
        assert out.status != Status.STOPPED
        sim.step(out.qd)
        truth(sim.q_true)
    return truth


def test_hand_driven_into_a_table_is_a_contact_and_none_with_the_arm_rows():
    robot = load_robot("hsr")
    q = robot.named_configuration("reach")
    x, _ = robot.frame_pose(q)
    scene = Scene.from_dict({"obstacles": [{"type": "box", "name": "table", "center": [x[0], x[1], x[2] - 0.17],
                                            "size": [0.3, 0.3, 0.1]}]})
    cfg = yaml.safe_load(default_config_path("hsr").read_text())
    cfg["constraints"].pop("base_obstacles")
    with_rows = qp_from_mapping(cfg, robot)
    with_rows.set_scene(scene)
    safe = _pushed_down(robot, with_rows, scene)
    assert not np.any(safe.contact_count) and safe.contact_force.max() == 0.0
    cfg["constraints"].pop("arm_obstacles")
    hit = _pushed_down(robot, qp_from_mapping(cfg, robot), scene)
    assert np.count_nonzero(hit.contact_count) > 10
    assert hit.contact_depth.max() > 0.0 and hit.contact_force.max() > 1.0


def _tiny_experiment(tmp_path, backend=None):
    data = yaml.safe_load((EXP / "hsr_grasping.yaml").read_text())
    data["scene"] = str(EXP / "scenes" / "hsr_grasping.yaml")
    data["run"]["max_time"] = 1.0
    if backend is not None:
        data["simulation"]["backend"] = backend
    path = tmp_path / "exp.yaml"
    path.write_text(yaml.safe_dump(data))
    return path


def test_wbqp_run_sim_mujoco_writes_a_run_file_of_the_same_format(tmp_path, capsys):
    out = tmp_path / "run.npz"
    assert main(["run", str(_tiny_experiment(tmp_path)), "--controller", "qp", "--sim", "mujoco", "-o", str(out),
                 "--json"]) == 0
    json.loads(capsys.readouterr().out)
    run = load_run(out)
    assert set(run) <= set(REQUIRED_KEYS) | set(OPTIONAL_KEYS)
    assert run["meta"]["sim_backend"] == "mujoco"
    assert run["contact_count"].shape == run["t"].shape == run["clearance_arm"].shape
    assert np.all(np.isfinite(run["clearance_base"])) and np.all(np.isfinite(run["clearance_arm"]))
    m = run_metrics(run)
    assert m["collision_ticks"] == 0.0 and m["min_clearance_m"] > 0.0
    yaml_run = tmp_path / "yaml.npz"
    assert main(["run", str(_tiny_experiment(tmp_path, "mujoco")), "--controller", "qp", "-o", str(yaml_run)]) == 0
    again = load_run(yaml_run)
    assert again["meta"]["sim_backend"] == "mujoco"
    np.testing.assert_allclose(again["q_true"], run["q_true"], atol=1e-12)  # same seed, same run


def test_collisions_are_contacts_when_the_engine_reports_them():
    """A MuJoCo run's collision ticks are its contact ticks (not clearance <= 0)."""
    T = 5
    run = {"t": np.arange(T) * 0.01, "q_true": np.zeros((T, 4)), "q_odom": np.zeros((T, 4)),
           "qd_cmd": np.zeros((T, 4)), "ee_true": np.zeros((T, 7)), "ee_believed": np.zeros((T, 7)),
           "status": np.zeros(T, np.int8), "clearance_base": np.full(T, 0.1), "clearance_arm": np.full(T, 0.1)}
    assert run_metrics(run)["collision_ticks"] == 0.0
    run["contact_count"] = np.array([0, 2, 1, 0, 0], dtype=np.int32)
    assert run_metrics(run)["collision_ticks"] == 2.0 and run_metrics(run)["success"] == 0.0


def test_bad_backend_and_robot_mujoco_section_name_the_key(tmp_path, capsys):
    with pytest.raises(ConfigError, match=r"simulation.backend"):
        SimConfig.from_dict({"backend": "bullet"}, file="exp.yaml")
    assert main(["run", str(_tiny_experiment(tmp_path, "bullet")), "-o", str(tmp_path / "r.npz")]) == 2
    err = capsys.readouterr().err
    assert "simulation.backend" in err and "Traceback" not in err and not (tmp_path / "r.npz").exists()
    from wbqp.robots.loader import robot_yaml_path

    src = robot_yaml_path("hsr")
    data = yaml.safe_load(src.read_text())
    data["urdf"] = str(src.parent / data["urdf"])
    data["mujoco"] = {"arm": {"force": [1.0, 2.0]}}
    bad = tmp_path / "robot.yaml"
    bad.write_text(yaml.safe_dump(data))
    with pytest.raises(ConfigError, match=r"mujoco.arm.force"):
        load_robot(bad)
    data["mujoco"] = {"arm": {"kv": [1.0, 2.0, 3.0]}}
    bad.write_text(yaml.safe_dump(data))
    with pytest.raises(ConfigError, match=r"mujoco.arm.kv"):
        load_robot(bad)
    data["mujoco"] = {"base": {"kv": [1.0, -1.0, 1.0]}}
    bad.write_text(yaml.safe_dump(data))
    with pytest.raises(ConfigError, match=r"mujoco.base.kv"):
        load_robot(bad)


def test_wbqp_compare_sim_mujoco_runs_and_its_runs_are_not_reused_for_kinematic(tmp_path, capsys):
    """``compare --sim mujoco`` runs every job on the engine (meta and sweep.json say so); the same folder with the
    kinematic backend is another configuration, so nothing is reused across backends."""
    exp = _tiny_experiment(tmp_path)
    out = tmp_path / "cmp"
    args = ["compare", str(exp), "--out", str(out), "--trials", "1", "--goals", "1", "--controllers", "qp",
            "--no-figures", "--quiet"]
    assert main([*args, "--sim", "mujoco"]) == 0
    sweep = json.loads((out / "sweep.json").read_text())
    assert sweep["sim"] == "mujoco" and sweep["ran"] == 1
    (run_file,) = sorted((out / "runs").glob("*.npz"))
    assert load_run(run_file)["meta"]["sim_backend"] == "mujoco"
    assert "collisions" in (out / "summary.csv").read_text().splitlines()[0]
    assert main(args) == 0
    again = json.loads((out / "sweep.json").read_text())
    assert again["ran"] == 1 and again["skipped"] == 0 and "sim" not in again
    capsys.readouterr()
