"""RobotModel: FK against ROBOT_FACTS.md, Jacobians against finite differences, the public layout, errors."""

from __future__ import annotations

import math
import shutil
from pathlib import Path

import numpy as np
import pinocchio as pin
import pytest

from wbqp.errors import ConfigError, InputError, ModelError, WbqpError
from wbqp.robots import load_robot
from wbqp.robots.loader import DATA_DIR

D = math.radians

# ROBOT_FACTS.md section 3: gripper_palm_link / hand_palm_link positions relative to the base.
YOUBOT_FK = [
    ((0, 0, 0, 0, 0), (0.1903, -0.0041, 0.3678), (0.2222, -0.0106, 0.4399)),
    ((D(169), D(65), D(-146), D(102.5), D(167.5)), (0.1980, 0.0005, 0.5810), (0.2020, 0.0006, 0.6600)),
    ((2.0, 1.0, -2.0, 1.5, 1.0), (0.2128, 0.0664, 0.5674), (0.2145, 0.0755, 0.6460)),
]
HSR_FK = [
    ((0, 0, 0, 0, 0), (0.1580, 0.0780, 0.8255), (0, 0, 1)),
    ((0.2, -math.pi / 2, 0, 0, 0), (0.6265, 0.0780, 0.5230), (1, 0, 0)),
    ((0.3, -1.0, 0.5, -0.7, 0.4), (0.5642, 0.1295, 0.8052), (0.949, 0.309, -0.063)),
]


@pytest.fixture(scope="module")
def robots():
    return {n: load_robot(n) for n in ("youbot", "hsr", "tiago")}


@pytest.mark.parametrize("arm,palm,tcp", YOUBOT_FK)
def test_youbot_fk_matches_robot_facts(robots, arm, palm, tcp):
    yb = robots["youbot"]
    q = np.r_[0.0, 0.0, 0.0, arm]
    p, _ = yb.frame_pose_in_base(q, "gripper_palm_link")
    assert np.max(np.abs(p - palm)) < 1e-4
    p_tcp, _ = yb.frame_pose_in_base(q, "gripper_tcp")
    assert np.max(np.abs(p_tcp - tcp)) < 1e-4


@pytest.mark.parametrize("arm,palm,zaxis", HSR_FK)
def test_hsr_fk_matches_robot_facts(robots, arm, palm, zaxis):
    hsr = robots["hsr"]
    q = np.r_[0.0, 0.0, 0.0, arm]
    p, R = hsr.frame_pose_in_base(q, "hand_palm_link")
    assert np.max(np.abs(p - palm)) < 1e-4
    assert np.max(np.abs(R[:, 2] - zaxis)) < 1e-3


@pytest.mark.parametrize("name", ["youbot", "hsr", "tiago"])
def test_base_pose_moves_fk_rigidly(robots, name):
    robot = robots[name]
    rng = np.random.default_rng(3)
    q = robot.random_configuration(rng)
    q[:3] = 0.0
    p0, R0 = robot.frame_pose(q)
    x, y, yaw = 1.3, -0.7, 2.1
    q[:3] = (x, y, yaw)
    p1, R1 = robot.frame_pose(q)
    Rz = pin.rpy.rpyToMatrix(0.0, 0.0, yaw)
    assert np.allclose(p1, Rz @ p0 + [x, y, 0.0], atol=1e-12)
    assert np.allclose(R1, Rz @ R0, atol=1e-12)
    # in base_link the pose does not depend on the base
    pb, _Rb = robot.frame_pose_in_base(q)
    assert np.allclose(pb, p0 - [0, 0, robot.base_height], atol=1e-12)


def test_floor_height_of_base_link(robots):
    yb = robots["youbot"]
    q = yb.neutral()
    assert yb.frame_pose(q, "base_link")[0][2] == pytest.approx(0.0815)
    assert robots["hsr"].frame_pose(robots["hsr"].neutral(), "base_link")[0][2] == pytest.approx(0.0)


@pytest.mark.parametrize("name", ["youbot", "hsr", "tiago"])
def test_frame_jacobian_equals_finite_differences(robots, name):
    robot = robots[name]
    rng = np.random.default_rng(11)
    h = 1e-7
    for _ in range(5):
        q = robot.random_configuration(rng, margin=0.05)
        for frame in {robot.tool_frame, robot.scanner.frame}:
            J = robot.frame_jacobian(q, frame)
            assert J.shape == (6, robot.nq)
            M0 = robot.frame_placement(q, frame).copy()
            Jfd = np.empty_like(J)
            for k in range(robot.nq):
                dq = np.zeros(robot.nq)
                dq[k] = h
                Mp = robot.frame_placement(q + dq, frame).copy()
                Mm = robot.frame_placement(q - dq, frame).copy()
                Jfd[:3, k] = (Mp.translation - Mm.translation) / (2 * h)
                # angular: world-aligned rotation rate from R(q+h) R(q-h)^T
                Jfd[3:, k] = pin.log3(Mp.rotation @ Mm.rotation.T) / (2 * h)
            assert np.max(np.abs(J - Jfd)) < 1e-6, (name, frame)
            # cached path gives the same
            robot.update(q)
            assert np.allclose(robot.frame_jacobian_cached(frame), J, atol=1e-14)
            assert np.allclose(robot.frame_placement_cached(frame).translation, M0.translation, atol=1e-14)


def test_every_frame_placement_after_update_is_the_frames_forward_kinematics(robots):
    """RobotModel.update computes the joints' placements and the frames' on demand (frame_placement_cached): every
    frame of every robot, asked in any order after one update, equals pinocchio's framesForwardKinematics of that q
    (to 1e-15), also after an update to another q."""
    rng = np.random.default_rng(4)
    for robot in robots.values():
        model = robot.pin_model
        data = model.createData()
        for _ in range(3):
            q = robot.random_configuration(rng)
            robot.update(q)
            pin.framesForwardKinematics(model, data, robot.to_pin(q))
            for fid in rng.permutation(model.nframes):
                got = robot.frame_placement_cached(int(fid))
                np.testing.assert_allclose(got.homogeneous, data.oMf[int(fid)].homogeneous, rtol=0, atol=1e-15)
            assert robot.frame_placement_cached(robot.tool_frame).translation == pytest.approx(
                data.oMf[robot.frame_id(robot.tool_frame)].translation, abs=1e-15)


def test_the_frame_jacobian_reader_is_the_cached_jacobian(robots):
    """RobotModel.frame_jacobian_reader, made once, returns frame_jacobian_cached of its frame after every update
    (the same numbers: one pinocchio call, or the cached call when the column orders differ), for every frame of
    every robot."""
    rng = np.random.default_rng(8)
    other = load_robot("youbot")
    other._identity_v = False  # every shipped robot's columns are pinocchio's: the other path, through the cached call
    for robot in (*robots.values(), other):
        readers = {fid: robot.frame_jacobian_reader(fid) for fid in range(robot.pin_model.nframes)}
        readers[robot.tool_frame] = robot.frame_jacobian_reader(robot.tool_frame)
        for _ in range(3):
            robot.update(robot.random_configuration(rng))
            for frame, read in readers.items():
                np.testing.assert_allclose(read(), robot.frame_jacobian_cached(frame), rtol=0, atol=1e-15)


def test_public_layout_and_limits(robots):
    yb = robots["youbot"]
    assert yb.joint_names[:3] == ["base_x", "base_y", "base_yaw"]
    assert yb.nq == yb.nv == 8
    assert yb.q_lower[3] == 0.0 and yb.q_upper[3] == pytest.approx(D(338))
    assert yb.q_lower[5] == pytest.approx(-D(297)) and yb.q_upper[5] == 0.0
    assert np.allclose(yb.v_max[3:], math.pi / 2)
    assert np.all(np.isinf(yb.q_lower[:3]))
    hsr = robots["hsr"]
    assert hsr.v_max[3] == pytest.approx(0.2) and hsr.q_upper[3] == pytest.approx(0.69)
    assert hsr.footprint.kind == "circle" and hsr.footprint.radius == pytest.approx(0.23)
    assert yb.footprint.size == (0.57, 0.36)
    assert hsr.scanner.beams == 721
    candle = yb.named_configuration("candle")
    assert yb.frame_pose_in_base(candle)[0][2] == pytest.approx(0.5810, abs=1e-4)


def test_random_configurations_are_valid_and_seeded(robots):
    for robot in robots.values():
        a = robot.random_configuration(np.random.default_rng(5))
        b = robot.random_configuration(np.random.default_rng(5))
        assert np.array_equal(a, b)
        assert np.all(a[3:] >= robot.q_lower[3:]) and np.all(a[3:] <= robot.q_upper[3:])


def test_singular_values_drop_at_the_candle(robots):
    yb = robots["youbot"]
    s_candle = yb.singular_values(yb.named_configuration("candle"))
    q = yb.named_configuration("candle")
    q[4] += 0.6
    q[5] -= 0.9
    s_bent = yb.singular_values(q)
    assert s_candle.shape == (3,)
    assert s_candle[-1] < 5e-3 and s_bent[-1] > 10 * s_candle[-1]


def test_nan_and_wrong_length_q_rejected(robots):
    yb = robots["youbot"]
    with pytest.raises(InputError, match="expected 8 values"):
        yb.check_q(np.zeros(5))
    with pytest.raises(InputError, match="NaN"):
        yb.check_q(np.r_[np.zeros(7), np.nan])


def _write_robot(tmp_path: Path, text: str) -> Path:
    shutil.copy(DATA_DIR / "youbot.urdf", tmp_path / "youbot.urdf")
    p = tmp_path / "robot.yaml"
    p.write_text(text)
    return p


GOOD = """
urdf: youbot.urdf
base: {type: planar, height: 0.0815}
tool_frame: gripper_palm_link
arm_joints: [arm_joint_1, arm_joint_2, arm_joint_3, arm_joint_4, arm_joint_5]
footprint: {type: rectangle, size: [0.57, 0.36]}
"""


def test_robot_yaml_loads_and_errors_name_file_and_key(tmp_path):
    robot = load_robot(_write_robot(tmp_path, GOOD))
    assert robot.nq == 8 and robot.scanner is None
    cases = [
        (GOOD.replace("tool_frame: gripper_palm_link", "tool_frame: no_such_frame"), ModelError, "tool_frame"),
        (GOOD.replace("tool_frame: gripper_palm_link\n", ""), ConfigError, "'tool_frame': missing required key"),
        (GOOD.replace("[0.57, 0.36]", "[0.57]"), ConfigError, "footprint.size"),
        (GOOD.replace("urdf: youbot.urdf", "urdf: nothere.urdf"), ConfigError, "'urdf'"),
        (GOOD.replace("arm_joint_5]", "arm_joint_9]"), ModelError, "arm_joint_9"),
        (GOOD.replace("rectangle", "hexagon"), ConfigError, "footprint.type"),
        (GOOD + "raduis: 3\n", ConfigError, "raduis"),
        (GOOD.replace("height: 0.0815", "height: .nan"), ConfigError, "base.height"),
    ]
    for text, exc, needle in cases:
        with pytest.raises(exc, match=needle) as info:
            load_robot(_write_robot(tmp_path, text))
        assert "robot.yaml" in str(info.value) or "youbot.urdf" in str(info.value)
    with pytest.raises(WbqpError, match="does not exist"):
        load_robot(tmp_path / "missing.yaml")
    with pytest.raises(ConfigError, match="unknown robot"):
        load_robot("r2d2")


def test_extra_frames_and_joints_base(tmp_path):
    text = GOOD + "frames:\n  - {name: my_laser, parent: base_link, xyz: [0.3, 0, 0.1], rpy: [0, 0, 0]}\n"
    robot = load_robot(_write_robot(tmp_path, text))
    q = robot.neutral()
    q[:3] = (1.0, 2.0, math.pi / 2)
    p, _ = robot.frame_pose(q, "my_laser")
    assert np.allclose(p, [1.0, 2.3, 0.0815 + 0.1], atol=1e-12)


def test_fixed_base_keeps_the_public_layout_and_cannot_move(tmp_path):
    """``base: {type: fixed}``: q keeps (x, y, yaw) as the mounting pose, the base velocity limits are zero, and FK
    equals the planar robot's at the same q."""
    fixed = load_robot(_write_robot(tmp_path, GOOD.replace("type: planar", "type: fixed")))
    planar = load_robot(_write_robot(tmp_path, GOOD))
    assert fixed.nq == planar.nq == 8 and fixed.base_locked and not planar.base_locked
    np.testing.assert_array_equal(fixed.v_max[:3], 0.0)
    np.testing.assert_array_equal(fixed.v_max[3:], planar.v_max[3:])
    q = planar.random_configuration(np.random.default_rng(4))
    np.testing.assert_allclose(fixed.frame_pose(q)[0], planar.frame_pose(q)[0], rtol=0, atol=1e-12)


def test_random_configuration_margin_wider_than_a_joint_range():
    """TIAGo's torso lift spans 0.35 m: margin 0.2 shrinks it by a quarter of its range, not past its middle."""
    tiago = load_robot("tiago")
    k = 3 + tiago.arm_joints.index("torso_lift_joint")
    rng = np.random.default_rng(0)
    qs = np.array([tiago.random_configuration(rng, margin=0.2) for _ in range(200)])
    span = tiago.q_upper[k] - tiago.q_lower[k]
    assert np.all(qs[:, k] >= tiago.q_lower[k] + span / 4) and np.all(qs[:, k] <= tiago.q_upper[k] - span / 4)
    wide = [j for j in range(3, tiago.nq) if tiago.q_upper[j] - tiago.q_lower[j] > 0.4]
    assert np.all(qs[:, wide] >= tiago.q_lower[wide] + 0.2) and np.all(qs[:, wide] <= tiago.q_upper[wide] - 0.2)
    outside = np.array([tiago.random_configuration(rng, margin=-0.05) for _ in range(200)])  # beyond the limits
    assert np.any(outside[:, k] < tiago.q_lower[k]) and np.all(outside[:, k] >= tiago.q_lower[k] - 0.05)


def test_base_mount_places_the_urdf_at_an_x_y_yaw_offset(tmp_path):
    """``base.mount: [x, y, yaw]``: every frame of the URDF moves rigidly by the mount in base_link (a Panda-like arm
    mounted off the base's centre); the base's own pose and the public layout are unchanged."""
    text = (DATA_DIR / "youbot.yaml").read_text().replace("urdf: youbot.urdf", f"urdf: {DATA_DIR / 'youbot.urdf'}")
    plain = load_robot("youbot")
    mx, my, myaw = 0.1, -0.05, 0.5
    path = tmp_path / "mounted.yaml"
    path.write_text(text.replace("base:\n", f"base:\n  mount: [{mx}, {my}, {myaw}]\n"))
    mounted = load_robot(path)
    R = np.array([[math.cos(myaw), -math.sin(myaw), 0.0], [math.sin(myaw), math.cos(myaw), 0.0], [0.0, 0.0, 1.0]])
    q = plain.random_configuration(np.random.default_rng(4), margin=0.1)
    for frame in ("gripper_palm_link", "arm_link_3", "base_laser_front_link"):
        p0, R0 = plain.frame_pose_in_base(q, frame)
        p1, R1 = mounted.frame_pose_in_base(q, frame)
        np.testing.assert_allclose(p1, R @ p0 + [mx, my, 0.0], atol=1e-12)
        np.testing.assert_allclose(R1, R @ R0, atol=1e-12)
    for a, b in zip(plain.collision_model.geometryObjects, mounted.collision_model.geometryObjects):
        if a.parentJoint == plain.pin_model.getJointId("root_joint"):  # the shapes the base carries move too
            np.testing.assert_allclose(b.placement.translation, R @ a.placement.translation + [mx, my, 0.0],
                                       atol=1e-12)
    bad = tmp_path / "bad.yaml"
    bad.write_text(text.replace("base:\n", "base:\n  mount: [0.1, 0.2]\n"))
    with pytest.raises(ConfigError, match="base.mount"):
        load_robot(bad)


def test_published_urdfs_pass_the_urdf_check():
    """"Runs on any URDF": every URDF example-robot-data ships passes wbqp's URDF check (its placeholder velocity
    limits of 1000 and 10000 rad/s included), but one whose revolute rotor joints have limits of +-1e16 rad, which is
    refused naming the joint (a continuous joint written as a revolute one)."""
    from wbqp.robots.loader import _package_share_dirs
    from wbqp.robots.model import check_urdf

    shares = _package_share_dirs("example-robot-data")
    if not shares:
        pytest.skip("example-robot-data is not installed (pip install '.[test]')")
    files = sorted((shares[0] / "example-robot-data").rglob("*.urdf"))
    assert len(files) > 30, shares
    refused = {}
    for f in files:
        try:
            check_urdf(f)
        except ConfigError as exc:
            refused[f.name] = str(exc)
    assert list(refused) == ["iris.urdf"], refused
    assert "joint 'iris__rotor_0_joint' limit lower" in refused["iris.urdf"]
