"""``wbqp robot info`` / ``wbqp robot fk``: JSON output, errors on one line with exit status 2."""

from __future__ import annotations

import json
import math

import pytest

from wbqp.cli import main


def run(capsys, *argv):
    rc = main(list(argv))
    out, err = capsys.readouterr()
    return rc, out, err


def test_robot_info_json(capsys):
    rc, out, _ = run(capsys, "robot", "info", "hsr", "--json")
    assert rc == 0
    d = json.loads(out)
    assert d["tool_frame"] == "hand_palm_link"
    assert [j["name"] for j in d["joints"]][3:] == ["arm_lift_joint", "arm_flex_joint", "arm_roll_joint",
                                                    "wrist_flex_joint", "wrist_roll_joint"]
    assert d["footprint"] == {"type": "circle", "radius": 0.23, "center": [0.0, 0.0]}
    assert d["base"]["mount"] == [0.0, 0.0, 0.0]
    assert d["scanner"]["frame"] == "base_range_sensor_link"


def test_robot_fk_json_world_pose(capsys):
    rc, out, _ = run(capsys, "robot", "fk", "hsr", "--q", "1", "2", str(math.pi / 2), "0.2", str(-math.pi / 2),
                     "0", "0", "0", "--json")
    assert rc == 0
    d = json.loads(out)
    # base-relative (0.6265, 0.078, 0.523) rotated by 90 degrees and moved to (1, 2)
    assert d["position"] == pytest.approx([1 - 0.078, 2 + 0.6265, 0.523], abs=1e-4)
    assert len(d["quaternion"]) == 4


def test_robot_fk_other_frame(capsys):
    rc, out, _ = run(capsys, "robot", "fk", "youbot", "--q", *["0"] * 8, "--frame", "base_laser_front_link", "--json")
    assert rc == 0
    assert json.loads(out)["position"] == pytest.approx([0.3, 0.0, 0.0815 - 0.03])


@pytest.mark.parametrize("argv,needle", [
    (["robot", "fk", "youbot", "--q", "0", "0"], "expected 8 values"),
    (["robot", "fk", "youbot", "--q", *["0"] * 7, "nan"], "NaN"),
    (["robot", "fk", "youbot", "--q", *["0"] * 8, "--frame", "nope"], "unknown frame 'nope'"),
    (["robot", "info", "no_such_robot.yaml"], "no_such_robot.yaml: file does not exist"),
])
def test_robot_cli_errors_are_one_line(capsys, argv, needle):
    rc, _, err = run(capsys, *argv)
    assert rc == 2
    assert needle in err
    assert err.count("\n") == 1 and "Traceback" not in err


def test_robot_info_shows_the_mount_and_the_footprint_centre(capsys, tmp_path):
    from wbqp.robots.loader import DATA_DIR

    text = (DATA_DIR / "youbot.yaml").read_text().replace("urdf: youbot.urdf", f"urdf: {DATA_DIR / 'youbot.urdf'}")
    text = text.replace("footprint: {type: rectangle, size: [0.570, 0.360]}",
                        "footprint: {type: rectangle, size: [0.570, 0.360], center: [0.05, 0.0]}")
    text = text.replace("base:\n", "base:\n  mount: [0.1, -0.05, 0.5]\n")
    path = tmp_path / "mounted.yaml"
    path.write_text(text)
    rc, out, _ = run(capsys, "robot", "info", str(path), "--json")
    assert rc == 0
    d = json.loads(out)
    assert d["footprint"]["center"] == [0.05, 0.0] and d["base"]["mount"] == [0.1, -0.05, 0.5]
    rc, out, _ = run(capsys, "robot", "info", str(path))
    assert "mount (x, y, yaw) [0.1, -0.05, 0.5]" in out and "centre (x, y) [0.05, 0.0] m" in out
