"""Ground-truth distances: exact 2D footprint clearance (checked against coal too) and 3D robot-scene distances."""

from __future__ import annotations

import math

import coal
import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from wbqp.robots import Footprint, load_robot
from wbqp.sim.distances import (
    BASE_BAND,
    CollisionDistances,
    FootprintClearance,
    ground_truth_clearance,
    rectangle_rectangle_sdf,
)
from wbqp.world.geometry import point_rectangle_sdf
from wbqp.world.scene import Scene


def test_point_rectangle_sdf():
    pts = np.array([[0.0, 0.0], [2.0, 0.0], [2.0, 2.0], [0.9, 0.0], [0.0, -0.4]])
    d = point_rectangle_sdf(pts[:, 0], pts[:, 1], 0.0, 0.0, 1.0, 0.5, 0.0)
    np.testing.assert_allclose(d, [-0.5, 1.0, math.hypot(1.0, 1.5), -0.1, -0.1], atol=1e-12)
    turned = point_rectangle_sdf(3.0, 0.0, 0.0, 0.0, 1.0, 1.0, math.pi / 4)
    assert turned == pytest.approx(3.0 - math.sqrt(2), abs=1e-12)


def test_rectangle_rectangle_sdf_cases():
    half = np.array([0.5, 0.5])
    centres = np.array([[2.0, 0.0], [3.0, 0.0], [0.8, 0.1]])
    yaws = np.array([0.0, math.pi / 4, 0.0])
    d = rectangle_rectangle_sdf(np.zeros(2), half, 0.0, centres, np.tile(half, (3, 1)), yaws)
    np.testing.assert_allclose(d, [1.0, 2.5 - math.sqrt(0.5), -0.2], atol=1e-12)


def _coal_distance(a, b):
    """coal's distance between two 1 m tall extruded rectangles (a, b = (cx, cy, hx, hy, yaw))."""
    shapes = []
    for cx, cy, hx, hy, yaw in (a, b):
        R = np.array([[math.cos(yaw), -math.sin(yaw), 0], [math.sin(yaw), math.cos(yaw), 0], [0, 0, 1]])
        shapes += [coal.Box(2 * hx, 2 * hy, 1.0), coal.Transform3s(R, np.array([cx, cy, 0.0]))]
    res = coal.DistanceResult()
    return coal.distance(shapes[0], shapes[1], shapes[2], shapes[3], coal.DistanceRequest(), res)


rect = st.tuples(st.floats(-2, 2), st.floats(-2, 2), st.floats(0.05, 0.8), st.floats(0.05, 0.8),
                 st.floats(-math.pi, math.pi))


@settings(max_examples=60, deadline=None, derandomize=True)  # seeded: the same examples every run
@given(a=rect, b=rect)
def test_rectangle_distance_matches_coal_when_apart(a, b):
    d = rectangle_rectangle_sdf(np.array(a[:2]), np.array(a[2:4]), a[4], np.array([b[:2]]), np.array([b[2:4]]),
                                np.array([b[4]]))[0]
    if d > 1e-6:  # separated: coal's GJK distance (penetration depth of tall prisms can be vertical, not 2D)
        assert d == pytest.approx(_coal_distance(a, b), abs=1e-7)
    else:
        assert _coal_distance(a, b) <= 1e-6


def test_footprint_clearance_rectangle_and_circle():
    scene = Scene.from_dict({"obstacles": [
        {"type": "box", "center": [1.0, 0.0, 0.5], "size": [0.2, 2.0, 1.0], "name": "wall"},
        {"type": "cylinder", "center": [0.0, 1.0, 0.5], "radius": 0.1, "height": 1.0, "name": "post"},
        {"type": "table", "center": [-2.0, 0.0], "size": [1.0, 1.0], "height": 0.7, "leg_radius": 0.05},
        {"type": "box", "center": [0.0, -1.0, 1.5], "size": [0.2, 0.2, 0.2], "name": "shelf"},
    ]})
    rect = FootprintClearance(Footprint("rectangle", size=(0.6, 0.4)), scene)
    assert "table2/top" not in rect.section.names and "shelf" not in rect.section.names
    assert "table2/leg0" in rect.section.names and BASE_BAND[1] < 0.67
    c = rect(0.0, 0.0, 0.0)
    by_name = dict(zip(c.names, c.distances))
    assert by_name["wall"] == pytest.approx(0.6, abs=1e-12)
    assert by_name["post"] == pytest.approx(0.7, abs=1e-12)
    assert by_name["table2/leg0"] == pytest.approx(math.hypot(2.0 - 0.45 - 0.3, 0.45 - 0.2) - 0.05, abs=1e-12)
    assert c.min_distance == pytest.approx(0.6) and c.nearest == "wall"
    turned = rect(0.0, 0.0, math.pi / 2)  # now 0.4 deep along x, 0.6 along y
    assert dict(zip(turned.names, turned.distances))["wall"] == pytest.approx(0.7, abs=1e-12)
    assert rect(0.75, 0.0, 0.0).min_distance == pytest.approx(-0.15, abs=1e-12)  # penetration depth
    circle = FootprintClearance(Footprint("circle", radius=0.23), scene)
    by_name = dict(zip(circle(0.5, 0.0, 1.0).names, circle(0.5, 0.0, 1.0).distances))
    assert by_name["wall"] == pytest.approx(0.4 - 0.23, abs=1e-12)
    assert by_name["post"] == pytest.approx(math.hypot(0.5, 1.0) - 0.1 - 0.23, abs=1e-12)
    assert FootprintClearance(Footprint("circle", radius=0.2), Scene())(0, 0, 0).min_distance == math.inf


def test_collision_distances_youbot_against_a_wall():
    robot = load_robot("youbot")
    scene = Scene.from_dict({"obstacles": [{"type": "box", "center": [1.0, 0.0, 0.5], "size": [0.2, 2.0, 1.0],
                                            "name": "wall"}]})
    cd = CollisionDistances(robot, scene)
    assert cd.groups.count("base") == 2 and "arm_link_0" in [ln for ln, g in zip(cd.links, cd.groups) if g == "base"]
    q = robot.named_configuration("candle")
    res = cd(q)
    # the base collision box spans x in [-0.2864, 0.2836] in base_link; the wall face is at x = 0.9
    assert res["base"].link == "base_link" and res["base"].obstacle == "wall"
    assert res["base"].distance == pytest.approx(0.9 - 0.2836, abs=1e-6)
    assert res["base"].point_obstacle[0] == pytest.approx(0.9, abs=1e-6)
    assert res["arm"].distance > res["base"].distance
    moved = cd(robot.named_configuration("candle", base=(0.7, 0.0, 0.0)))
    # penetrates: minus the depth (0.0836 along x; the arm_link_0 mount cylinder only 0.013)
    assert moved["base"].distance == pytest.approx(-(0.2836 - 0.2), abs=1e-6) and moved["base"].link == "base_link"
    assert robot.pin_data is not cd._data
    assert CollisionDistances(robot, Scene())(q) == {}


def test_collision_distances_hsr_arm_reaches_a_shelf():
    robot = load_robot("hsr")
    scene = Scene.from_dict({"obstacles": [{"type": "box", "center": [0.8, 0.0, 0.5], "size": [0.2, 1.0, 0.1],
                                            "name": "shelf"}]})
    cd = CollisionDistances(robot, scene)
    q_far, q_reach = robot.named_configuration("neutral"), robot.named_configuration("reach")
    assert cd(q_reach)["arm"].distance < cd(q_far)["arm"].distance
    # round base: cylinder r 0.23 up to z 0.219; the shelf's nearest edge is at x 0.7, z 0.45
    assert cd(q_reach)["base"].distance == pytest.approx(math.hypot(0.7 - 0.23, 0.45 - 0.219), abs=1e-6)


def test_ground_truth_counts_a_slab_through_the_hsr_body_at_any_height():
    """Issue 19 item 4: a slab at 0.4 m, above the old [0, 0.25] m footprint band, through the HSR's torso column.
    The old metric measured inf; the ground truth is coal's penetration of the base group."""
    robot = load_robot("hsr")
    scene = Scene.from_dict({"obstacles": [{"type": "box", "center": [0.0, 0.0, 0.4], "size": [0.4, 2.0, 0.05],
                                            "name": "slab"}]})
    q = robot.named_configuration("neutral")
    assert FootprintClearance(robot.footprint, scene)(0.0, 0.0, 0.0).min_distance == math.inf
    base, arm = ground_truth_clearance(robot, scene)(q)
    full = CollisionDistances(robot, scene).pair_distances(q)
    rows = [g == "base" for g in CollisionDistances(robot, scene).groups]
    assert base < -0.05
    assert base == pytest.approx(float(full[rows].min()), abs=1e-6)
    assert arm == pytest.approx(float(full[~np.array(rows)].min()), abs=1e-6)


PANDA_ON_A_BASE = """\
name: panda_base
urdf: {package: example-robot-data, path: robots/panda_description/urdf/panda.urdf}
base: {type: planar, height: 0.40}
tool_frame: panda_hand_tcp
arm_joints: [panda_joint1, panda_joint2, panda_joint3, panda_joint4, panda_joint5, panda_joint6, panda_joint7]
footprint: {type: rectangle, size: [0.60, 0.50]}
"""


def test_ground_truth_measures_the_declared_footprint_when_the_urdf_root_has_a_shape(tmp_path):
    """Issue 27 item 4: a Panda (example-robot-data) on a 0.60 x 0.50 m planar base. The URDF's root link
    ``panda_link0`` has a collision mesh (a base group for coal), but it is the arm's 0.2 m mount, not the base:
    with the footprint's corner 7 mm from a wall the base clearance is those 7 mm, not the mount's distance."""
    path = tmp_path / "panda_base.yaml"
    path.write_text(PANDA_ON_A_BASE)
    robot = load_robot(str(path))
    coll = CollisionDistances(robot, Scene())
    assert coll.has_group("base")  # the root link's mesh
    wall = {"type": "box", "name": "wall", "center": [0.0, 1.0, 0.5], "size": [4.0, 0.1, 1.0]}
    scene = Scene.from_dict({"obstacles": [wall]})
    q = robot.neutral()
    yaw = 0.3  # turned: a corner of the footprint is nearest to the wall face at y = 0.95
    corner_y = 0.30 * math.sin(yaw) + 0.25 * math.cos(yaw)
    q[:3] = [0.0, 0.95 - 0.007 - corner_y, yaw]
    base, arm = ground_truth_clearance(robot, scene)(q)
    mount = CollisionDistances(robot, scene)(q)["base"].distance
    assert mount > 0.15  # what the ground truth reported before (0.167 m in the corridor run)
    assert base == pytest.approx(0.007, abs=1e-9)
    assert arm > base
    q[1] += 0.01  # the corner 3 mm inside the wall: a collision of the base
    assert ground_truth_clearance(robot, scene)(q)[0] == pytest.approx(-0.003, abs=1e-9)


@pytest.mark.parametrize("name", ["youbot", "hsr", "tiago"])
def test_culled_minimum_equals_every_pair(name):
    """The bounding-box culling returns coal's minimum over every pair (1e-6 m: GJK's tolerance between the two
    query paths), inside obstacles too, with fewer coal queries than pairs."""
    robot = load_robot(name)
    rng = np.random.default_rng(3)
    obstacles = [{"type": "box", "center": [float(rng.uniform(-1, 1)), float(rng.uniform(-1, 1)),
                                            float(rng.uniform(0.1, 1.2))],
                  "size": [0.3, 0.3, 0.4], "yaw": float(rng.uniform(-1, 1)), "name": f"b{k}"} for k in range(8)]
    obstacles.append({"type": "cylinder", "center": [0.3, 0.3, 0.5], "radius": 0.1, "height": 1.0, "name": "c"})
    cd = CollisionDistances(robot, Scene.from_dict({"obstacles": obstacles}))
    rows = np.array([g == "base" for g in cd.groups])
    queries, negative = [], 0
    for _ in range(12 if name == "tiago" else 40):
        q = robot.random_configuration(rng, base_box=1.0)
        full = cd.pair_distances(q)
        base, arm = cd.group_minima(q)
        queries.append(cd.queries)
        assert base == pytest.approx(float(full[rows].min()), abs=1e-6)
        assert arm == pytest.approx(float(full[~rows].min()), abs=1e-6)
        negative += min(base, arm) < 0
    assert negative > 0
    assert max(queries) < full.size


_ORDER_SCRIPT = """
import sys
import numpy as np
import wbqp.world.geometry as D
from wbqp.experiment.run import run_experiment
from wbqp.experiment.spec import load_experiment
if sys.argv[2] == "unsettled":
    D._COAL_SETTLED[0] = True  # as before the fix: no settling query
exp = load_experiment(sys.argv[1])
if sys.argv[3] == "baseline_first":
    run_experiment(exp.with_run(max_time=0.05), "baseline", goal=0, seed=7)
_, a, _ = run_experiment(exp.with_run(max_time=0.3), "qp", goal=0, seed=7)
sys.stdout.write(np.ascontiguousarray(a["clearance_arm"]).tobytes().hex())
"""


def _clearance_in_a_fresh_process(settled: str, order: str) -> str:
    import subprocess
    import sys
    from pathlib import Path

    exp = Path(__file__).resolve().parents[2] / "experiments" / "hsr_table_abort.yaml"
    out = subprocess.run([sys.executable, "-c", _ORDER_SCRIPT, str(exp), settled, order], capture_output=True,
                         text=True, timeout=600, check=False)
    assert out.returncode == 0, out.stderr
    return out.stdout


def test_a_run_does_not_depend_on_what_ran_before_it_in_the_process():
    """The same QP run (hsr_table_abort, seed 7, its first 0.3 s) gives the same ground-truth arm clearance in a fresh
    interpreter and after a baseline run in the same interpreter: coal is settled by one fixed query
    (``settle_coal``). Without it the first coal query of the process (the baseline's ground truth, or the QP's arm
    rows) decided the results at coal's tolerance, and this test failed (coal 3.0; ``unsettled`` runs the script
    that way). Equal bytes are the claim: the same code on the same machine."""
    alone = _clearance_in_a_fresh_process("settled", "alone")
    assert alone and alone == _clearance_in_a_fresh_process("settled", "baseline_first")
