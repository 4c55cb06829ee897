"""``wbqp scan`` and the robot-mounted scanner."""

from __future__ import annotations

import json
import math

import numpy as np
import pytest

from wbqp.cli import main
from wbqp.robots import load_robot
from wbqp.robots.frames import pose_from_transform
from wbqp.sim.scanner import RobotScanner, Scanner
from wbqp.world.scene import Scene

SCENE = """
obstacles:
  - {type: box, center: [1.5, 0, 0.5], size: [0.2, 2, 1], name: wall}
  - {type: table, center: [-1, 0.5], size: [0.8, 0.6], height: 0.45, leg_radius: 0.03}
"""


@pytest.fixture
def scene_file(tmp_path):
    path = tmp_path / "scene.yaml"
    path.write_text(SCENE)
    return path


def test_scan_json_hsr(scene_file, capsys):
    assert main(["scan", str(scene_file), "--robot", "hsr", "--q", *["0"] * 8, "--json"]) == 0
    data = json.loads(capsys.readouterr().out)
    assert data["frame"] == "base_range_sensor_link" and len(data["angles"]) == len(data["ranges"]) == 721
    assert data["angles"][0] == -2.1 and data["angles"][-1] == 2.1
    front = data["ranges"][360]
    assert data["angles"][360] == pytest.approx(0.0, abs=1e-12)
    assert front == pytest.approx(1.4 - 0.1675, abs=1e-9)  # wall face at x 1.4, scanner 0.1675 ahead of base_link
    assert "inf" in data["ranges"] and None not in data["ranges"]  # REP 117: no return within range_max
    assert all(isinstance(float(r), float) for r in data["ranges"]) and data["inside"] == []


def test_scan_of_a_scanner_inside_an_obstacle_says_so(tmp_path, capsys):
    """Issue 26 item 8: the scanner inside a box reads range 0 on every beam, -inf (REP 117); the line names the
    box, the JSON spells the values as strings and lists it under ``inside``."""
    path = tmp_path / "box.yaml"
    path.write_text("obstacles:\n  - {type: box, name: crate, center: [0.3, 0.0, 0.1], size: [0.2, 0.2, 0.2]}\n")
    q = ["0", "0", "0", "2.94961", "1.13446", "-2.54818", "1.78896", "2.92343"]
    assert main(["scan", str(path), "--robot", "youbot", "--q", *q]) == 0
    out = capsys.readouterr().out
    assert "0 returns" in out and "150 nearer than range_min" in out and "inside the obstacle 'crate'" in out, out
    assert main(["scan", str(path), "--robot", "youbot", "--q", *q, "--json"]) == 0
    data = json.loads(capsys.readouterr().out)
    assert set(data["ranges"]) == {"-inf"} and data["inside"] == ["crate"]
    q[0] = "-1.0"  # backed out of it: free space ahead, the box seen; no return on the other beams
    assert main(["scan", str(path), "--robot", "youbot", "--q", *q]) == 0
    out = capsys.readouterr().out
    assert "inside" not in out and "no return within 5.6 m" in out and "nearest" in out, out


def test_scan_human_text_and_seed(scene_file, capsys):
    q = ["0.2", "0.1", "0.3", "2.94961", "1.13446", "-2.54818", "1.78896", "2.92343"]
    assert main(["scan", str(scene_file), "--robot", "youbot", "--q", *q, "--seed", "3"]) == 0
    out = capsys.readouterr().out
    assert out.startswith("youbot scanner base_laser_front_link: 150 beams") and "nearest" in out


@pytest.mark.parametrize(("argv", "message"), [
    (["--q", "0", "0", "nan", "0", "0", "0", "0", "0"], "argument --q: expected a finite number, got nan"),
    (["--q", "0", "0", "0", "0", "1e308", "0", "0", "0"], ("argument --q: expected a joint position [rad or m] from "
                                                           "-1000 to 1000 (wbqp's sane range), got 1e+308")),
    (["--q", "0", "0", "0"], "--q: expected 8 values"),
])
def test_scan_bad_q(scene_file, capsys, argv, message):
    try:
        rc = main(["scan", str(scene_file), "--robot", "youbot", *argv])
    except SystemExit as exc:  # an argparse usage error (a value of --q)
        rc = exc.code
    assert rc == 2
    err = capsys.readouterr().err
    assert err.startswith("wbqp: error: ") and err.count("\n") == 1 and message in err, err


def test_scan_bad_scene(tmp_path, capsys):
    bad = tmp_path / "bad.yaml"
    bad.write_text("obstacles:\n  - {type: cone, center: [0, 0, 0]}\n")
    assert main(["scan", str(bad), "--robot", "hsr", "--q", *["0"] * 8]) == 2
    err = capsys.readouterr().err
    assert str(bad) in err and "obstacles[0].type" in err
    assert main(["scan", str(tmp_path / "missing.yaml"), "--robot", "hsr", "--q", *["0"] * 8]) == 2
    assert "does not exist" in capsys.readouterr().err


@pytest.mark.parametrize("name", ["youbot", "hsr", "tiago"])
def test_robot_scanner_follows_the_base(name):
    robot = load_robot(name)
    scene = Scene.from_dict({"obstacles": [
        {"type": "cylinder", "center": [1.0, 0.5, 0.5], "radius": 0.2, "height": 1.0},
        {"type": "box", "center": [0.0, -2.0, 0.5], "size": [4, 0.2, 1]}]})
    rs = RobotScanner(robot, scene)
    if name == "youbot":  # the front laser is 0.0515 m above the floor (world floor z = 0)
        assert rs.scanner.height == pytest.approx(0.0815 - 0.03, abs=1e-12)
    rng = np.random.default_rng(1)
    for _ in range(3):
        q = robot.random_configuration(rng)
        x, y, z, yaw = pose_from_transform(*robot.frame_pose(q, robot.scanner.frame))
        px, py, pyaw = rs.pose(q)
        assert (px, py) == pytest.approx((x, y), abs=1e-12)
        assert math.remainder(pyaw - yaw, 2 * math.pi) == pytest.approx(0.0, abs=1e-12)
        assert z == pytest.approx(rs.scanner.height, abs=1e-12)
        ref = Scanner(robot.scanner, scene, z).scan(x, y, yaw).ranges
        scan = rs.scan(q)
        np.testing.assert_allclose(scan.ranges, ref, atol=1e-9)
        # base_link points, moved by the base pose, are the world hit points
        pb = rs.points_in_base(scan)
        c, s = math.cos(q[2]), math.sin(q[2])
        world = np.column_stack((q[0] + c * pb[:, 0] - s * pb[:, 1], q[1] + s * pb[:, 0] + c * pb[:, 1]))
        np.testing.assert_allclose(world, scan.points_world[:, :2], atol=1e-9)
        assert scan.valid.sum() > 0


def test_scan_negative_seed_is_a_usage_error(scene_file, capsys):
    with pytest.raises(SystemExit) as info:
        main(["scan", str(scene_file), "--robot", "youbot", "--q", *["0"] * 8, "--seed", "-1"])
    err = capsys.readouterr().err
    assert info.value.code == 2 and err.startswith("wbqp: error: scan: argument --seed: expected an integer >= 0")
