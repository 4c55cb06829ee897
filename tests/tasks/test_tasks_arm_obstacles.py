"""Arm-obstacle dampers over a known scene (wbqp/tasks/arm_obstacle_damper.py): the rows' distance rates against
finite differences of coal's distances, the closed loop that keeps the hand above a table it is pushed into, the
slack fallback from inside d_s, and the YAML errors."""

from __future__ import annotations

import math

import numpy as np
import pytest
import yaml

from wbqp.control.interface import ResolverInput, Status
from wbqp.control.qp import default_config_path, qp_from_mapping
from wbqp.errors import ConfigError, InputError
from wbqp.robots import load_robot
from wbqp.sim.distances import CollisionDistances
from wbqp.tasks import ArmObstacleDamper, BaseObstacleDamper
from wbqp.tasks.arm_obstacle_damper import explained
from wbqp.tasks.base import TickContext, variable_columns
from wbqp.world import Scene

TABLE = {"obstacles": [{"type": "box", "name": "table", "center": [0.55, 0.0, 0.35], "size": [0.5, 0.8, 0.1]}]}


@pytest.fixture(scope="module")
def hsr():
    return load_robot("hsr")


def _ctx(robot, q):
    """The tick context of the configuration q (no twist, no scan)."""
    return TickContext(robot, ResolverInput(0.0, 0.01, q, np.zeros(robot.nv), np.zeros(6), np.zeros(3), np.eye(3)))


def hand_over_table(robot, gap):
    """The HSR's "reach" pose (arm forward, base at the origin) and a 0.3 x 0.3 x 0.1 m table whose top is ``gap``
    below the hand's tool frame."""
    q = robot.named_configuration("reach")
    x, _ = robot.frame_pose(q)
    scene = Scene.from_dict({"obstacles": [{"type": "box", "name": "table", "center": [x[0], x[1], x[2] - gap - 0.05],
                                            "size": [0.3, 0.3, 0.1]}]})
    return q, x, scene


def test_rows_are_the_plane_distance_rates_of_their_support_points(hsr):
    """Each row's rate -G qd is d/dt n^T (p_o - s) for its support point s moving with its link (central differences
    of the rigid motion, 1e-7), the witness rows sit at coal's distance (n^T (p_o - p_r) = d, also overlapping), and
    the support points of a pair are never closer to its plane than the witness."""
    robot = hsr
    cols = variable_columns(robot.nv, False)
    damper = ArmObstacleDamper(robot, cols, d_i=0.4, max_rows=200)
    damper.set_scene(Scene.from_dict(TABLE))
    rng = np.random.default_rng(0)
    rows = overlapping = 0
    for _ in range(40):
        q = robot.random_configuration(rng, base_box=0.3)
        robot.update(q)
        G, h = damper.inequality(_ctx(robot, q))
        for d, pair, p_r, p_o, n in damper.pair_distances():
            assert float(n @ (p_o - p_r)) == pytest.approx(d, abs=1e-9)
            overlapping += d < 0
            pts = damper.support_points(pair // len(damper._obstacles), n)
            if pts.shape[0]:
                assert float(((p_o - pts) @ n).min()) >= d - 1e-5  # coal's GJK tolerance
        oMi = [robot.pin_data.oMi[damper._joint[i]].copy() for _, i, _, _ in damper.support]
        qd = rng.standard_normal(robot.nv)
        eps = 1e-6
        moved = []
        for sign in (1.0, -1.0):
            robot.update(q + sign * eps * qd)
            moved.append([robot.pin_data.oMi[damper._joint[i]] * M.inverse() for (_, i, _, _), M in
                          zip(damper.support, oMi)])
        for r, (dk, i, s, n) in enumerate(damper.support):
            fd = -float(n @ (moved[0][r].act(s) - moved[1][r].act(s))) / (2 * eps)
            assert -float(G[r] @ qd) == pytest.approx(fd, abs=1e-7)
            assert h[r] == pytest.approx((dk - damper.d_s) * damper.xi / (damper.d_i - damper.d_s))
            rows += 1
    assert rows > 100 and overlapping > 0


def test_no_scene_no_rows_and_closest_pair_reported(hsr):
    cols = variable_columns(hsr.nv, False)
    damper = ArmObstacleDamper(hsr, cols)
    hsr.update(hsr.neutral())
    G, _h = damper.inequality(_ctx(hsr, hsr.neutral()))
    assert G.shape[0] == 0 and damper.d_min == math.inf
    damper.set_scene(Scene())
    assert damper.inequality(_ctx(hsr, hsr.neutral())).G.shape[0] == 0


def _pushed_down(robot, resolver, scene, q, x, ticks=400, speed=0.1):
    """The hand commanded straight down at ``speed`` for ``ticks``; the smallest true arm clearance (coal, every
    shape an arm joint moves) over the run."""
    truth = CollisionDistances(robot, scene)
    q = q.copy()
    worst = math.inf
    inp = ResolverInput(0.0, 0.01, q, np.zeros(robot.nv), np.array([0.0, 0.0, -speed, 0.0, 0.0, 0.0]), x, np.eye(3))
    for _ in range(ticks):
        out = resolver.solve(inp)
        assert out.status != Status.STOPPED
        q += out.qd * 0.01
        worst = min(worst, truth(q)["arm"].distance)
    return worst


def _config(**arm):
    cfg = yaml.safe_load(default_config_path("hsr").read_text())
    cfg["constraints"].pop("base_obstacles")
    cfg["constraints"]["arm_obstacles"].update(arm)
    return cfg


def test_closed_loop_keeps_the_arm_above_a_table_it_is_pushed_into(hsr):
    q, x, scene = hand_over_table(hsr, 0.12)
    cfg = _config()
    with_rows = qp_from_mapping(cfg, hsr)
    with_rows.set_scene(scene)
    d_s = cfg["constraints"]["arm_obstacles"]["d_s"]
    assert _pushed_down(hsr, with_rows, scene, q, x) >= d_s - 1e-3
    cfg["constraints"].pop("arm_obstacles")
    assert _pushed_down(hsr, qp_from_mapping(cfg, hsr), scene, q, x) < 0.0  # without them the hand goes through


def test_start_inside_the_safety_distance_moves_the_arm_out(hsr):
    """2 mm above the table with d_s 0.1: the rows ask for d' > 0 (h < 0); the arm moves away while the hand is
    commanded down."""
    q, x, scene = hand_over_table(hsr, 0.03)
    res = qp_from_mapping(_config(d_s=0.1, d_i=0.3), hsr)
    res.set_scene(scene)
    truth = CollisionDistances(hsr, scene)
    q = q.copy()
    d0 = truth(q)["arm"].distance
    inp = ResolverInput(0.0, 0.01, q, np.zeros(hsr.nv), np.array([0, 0, -0.1, 0, 0, 0.0]), x, np.eye(3))
    for _ in range(100):
        out = res.solve(inp)
        assert out.status == Status.DEGRADED and np.all(np.isfinite(out.qd))
        q += out.qd * 0.01
    assert d0 < 0.1 and truth(q)["arm"].distance > d0 + 0.02


def test_arm_rows_pushing_from_both_sides_are_relaxed_not_raised(hsr):
    """The hand between two boards, d_s far beyond both: the rows ask the hand to leave both at several m/s, which the
    velocity limits forbid; the slack fallback relaxes the arm rows (DEGRADED, info slack), the limits stay hard."""
    q, x, _ = hand_over_table(hsr, 0.0)
    boards = Scene.from_dict({"obstacles": [
        {"type": "box", "name": "below", "center": [x[0], x[1], x[2] - 0.09], "size": [0.3, 0.3, 0.1]},
        {"type": "box", "name": "above", "center": [x[0], x[1], x[2] + 0.12], "size": [0.3, 0.3, 0.1]}]})
    res = qp_from_mapping(_config(d_s=0.25, d_i=0.3, xi=1.0), hsr)
    res.set_scene(boards)
    out = res.solve(ResolverInput(0.0, 0.01, q.copy(), np.zeros(hsr.nv), np.zeros(6), x, np.eye(3)))
    assert out.status == Status.DEGRADED and np.all(np.isfinite(out.qd))
    assert out.info.get("slack", 0.0) > 0.0
    assert np.all(np.abs(out.qd[3:]) <= hsr.v_max[3:] + 1e-9)


def test_yaml_errors_name_the_key(hsr):
    cfg = yaml.safe_load(default_config_path("hsr").read_text())
    cfg["constraints"]["arm_obstacles"]["links"] = ["no_such_link"]
    with pytest.raises(ConfigError, match="links"):
        qp_from_mapping(cfg, hsr, file="qp.yaml")
    cfg["constraints"]["arm_obstacles"] = {"d_s": 0.2, "d_i": 0.1}
    with pytest.raises(ConfigError, match="d_i"):
        qp_from_mapping(cfg, hsr, file="qp.yaml")
    with pytest.raises(InputError, match="xi"):
        ArmObstacleDamper(hsr, variable_columns(hsr.nv, False), xi=0.0)


def test_placo_backend_takes_the_same_arm_rows(hsr):
    """placo's solver with the arm rows as half-space rows gives the QP's command (1e-5) while the rows are active."""
    pytest.importorskip("placo")
    q, x, scene = hand_over_table(hsr, 0.06)
    cfg = {"damping": 1e-3, "tasks": [{"type": "frame", "Wx": [1, 1, 1, 0, 0, 0]}],
           "constraints": {"joint_position": {"gain": 0.5}, "arm_obstacles": {"d_s": 0.02, "d_i": 0.15, "xi": 0.1}}}
    ref, pl = qp_from_mapping(cfg, hsr), qp_from_mapping(cfg, hsr, backend="placo")
    ref.set_scene(scene)
    pl.set_scene(scene)
    q = q.copy()
    inp = ResolverInput(0.0, 0.01, q, np.zeros(hsr.nv), np.array([0.05, 0.0, -0.1, 0.0, 0.0, 0.0]), x, np.eye(3))
    active = 0
    for _ in range(150):
        a = ref.solve(inp)
        b = pl.solve(inp)
        np.testing.assert_allclose(b.qd, a.qd, rtol=0, atol=1e-5)
        active += "row" in a.reason
        q += a.qd * 0.01
    assert active > 50


# ------------------------------------------------------------------ scan points a map explains (issue 19)
def _youbot_over_low_wall(robot):
    """The youBot's arm leaning forward (palm 0.61 m high at x = 0.40 m), a 0.1 m high wall at x = 0.5 m that the
    laser (z = 0.05 m) sees, and the wall's scan points on its near face (x = 0.49 m). True arm clearance 0.28 m
    (beyond d_i), but 0.044 m to a 1 m prism on the scan points."""
    q = robot.neutral()
    q[4] += 0.5
    wall = {"type": "box", "name": "low_wall", "center": [0.5, 0.0, 0.05], "size": [0.02, 1.0, 0.1]}
    points = np.column_stack([np.full(41, 0.49), np.linspace(-0.4, 0.4, 41)])
    return q, wall, points


def _scan_rows(robot, source, scene, q, points, localised=False):
    damper = ArmObstacleDamper(robot, variable_columns(robot.nv, False), source=source)
    if scene is not None:
        damper.set_scene(scene, localised)
    robot.update(q)
    x, R = robot.frame_pose(q)
    inp = ResolverInput(0.0, 0.01, q, np.zeros(robot.nv), np.zeros(6), x, R, obstacle_points=points)
    _, h = damper.inequality(TickContext(robot, inp))
    return h.shape[0], damper.d_min


def test_scan_points_the_map_explains_need_no_prism():
    robot = load_robot("youbot")
    q, wall, points = _youbot_over_low_wall(robot)
    assert CollisionDistances(robot, Scene.from_dict({"obstacles": [wall]}))(q)["arm"].distance > 0.15
    rows, d = _scan_rows(robot, "scan", None, q, points)  # the laser alone: a 1 m prism per point
    assert rows > 0 and d < 0.06
    rows, d = _scan_rows(robot, "both", Scene.from_dict({"obstacles": [wall]}), q, points)
    assert rows == 0 and d == math.inf  # the map gives the wall's height: nothing within d_i
    other = {"type": "box", "name": "elsewhere", "center": [-1.0, 0.0, 0.5], "size": [0.1, 1.0, 1.0]}
    rows, d = _scan_rows(robot, "both", Scene.from_dict({"obstacles": [other]}), q, points)
    assert rows > 0 and d < 0.06  # points no primitive explains keep their prism
    table = {"type": "table", "name": "table", "center": [0.5, 0.0], "size": [0.02, 1.0], "height": 0.1,
             "leg_radius": 0.005, "thickness": 0.02}  # its top is above the laser: only the legs are seen
    rows, _ = _scan_rows(robot, "both", Scene.from_dict({"obstacles": [table]}), q, points)
    assert rows > 0


def test_a_scan_source_takes_the_heights_of_the_map_the_robot_localises_in():
    """``source: scan`` ignores a scene it is only told of, and works as ``both`` when the robot localises in it (issue
    23: the scene is then its map)."""
    robot = load_robot("youbot")
    q, wall, points = _youbot_over_low_wall(robot)
    scene = Scene.from_dict({"obstacles": [wall]})
    rows, d = _scan_rows(robot, "scan", scene, q, points)
    assert rows > 0 and d < 0.06  # told of the scene, not localised in it: prisms
    assert _scan_rows(robot, "scan", scene, q, points, localised=True) == (0, math.inf)
    assert _scan_rows(robot, "scan", scene, q, points, localised=True) == _scan_rows(robot, "both", scene, q, points)
    other = Scene.from_dict({"obstacles": [{"type": "box", "name": "elsewhere", "center": [-1.0, 0.0, 0.5],
                                            "size": [0.1, 1.0, 1.0]}]})
    rows, d = _scan_rows(robot, "scan", other, q, points, localised=True)
    assert rows > 0 and d < 0.06  # an obstacle missing from the map keeps its prism


def test_explained_is_the_distance_to_the_section_at_the_laser_height():
    scene = Scene.from_dict({"obstacles": [
        {"type": "box", "name": "b", "center": [1.0, 0.0, 0.5], "size": [0.2, 0.4, 1.0], "yaw": math.pi / 4},
        {"type": "cylinder", "name": "c", "center": [-1.0, 0.0, 0.5], "radius": 0.1, "height": 1.0},
        {"type": "box", "name": "high", "center": [0.0, 2.0, 0.8], "size": [0.4, 0.4, 0.1]}]})
    section = scene.cross_section(0.05)
    u = np.array([math.cos(math.pi / 4), math.sin(math.pi / 4)])  # the box's x axis
    pts = np.array([[1.0, 0.0], [*(np.array([1.0, 0.0]) + (0.1 + 0.02) * u)], [*(np.array([1.0, 0.0]) + 0.15 * u)],
                    [-1.0, 0.125], [-1.0, 0.135], [0.0, 2.0], [np.nan, 0.0]])
    assert explained(pts, section, 0.03).tolist() == [True, True, False, True, False, False, False]
    assert explained(pts, section, 0.0).tolist() == [True, False, False, False, False, False, False]


def test_map_tolerance_is_checked(hsr):
    cfg = _config(source="both", map_tolerance=-0.1)
    with pytest.raises(ConfigError, match="map_tolerance"):
        qp_from_mapping(cfg, hsr)


def test_the_arm_scan_rows_read_the_base_dampers_points_through_the_context():
    """The base damper gives its points of the tick as the context's ``scan_points``; the arm's scan rows after it
    read those (not the input's hits), and each tick's context starts without them."""
    robot = load_robot("youbot")
    q, _, points = _youbot_over_low_wall(robot)
    cols = variable_columns(robot.nv, False)
    base = BaseObstacleDamper(robot, cols)
    arm = ArmObstacleDamper(robot, cols, source="scan")
    robot.update(q)
    x, R = robot.frame_pose(q)
    ctx = TickContext(robot, ResolverInput(0.0, 0.01, q, np.zeros(robot.nv), np.zeros(6), x, R), [base, arm])
    assert ctx.scan_points is None and arm.inequality(ctx).h.shape[0] == 0  # no hits in the input
    with_hits = ResolverInput(0.0, 0.01, q, np.zeros(robot.nv), np.zeros(6), x, R, obstacle_points=points)
    base.inequality(ctx.read(with_hits))
    assert ctx.scan_points is base.points and base.points.shape[0] == points.shape[0]
    ctx.inp = ResolverInput(0.0, 0.01, q, np.zeros(robot.nv), np.zeros(6), x, R)  # the arm sees no hits itself
    assert arm.inequality(ctx).h.shape[0] > 0
    assert ctx.read(with_hits).scan_points is None
