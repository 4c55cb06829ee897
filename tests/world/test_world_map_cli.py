"""``wbqp map``: a scene at a robot's scanner height as a nav2 map that loads back, and one-line errors."""

from __future__ import annotations

import json

import numpy as np
import pytest

from wbqp.cli import main
from wbqp.robots import load_robot
from wbqp.sim.scanner import RobotScanner
from wbqp.world.distance import DistanceField
from wbqp.world.mapfile import read_map
from wbqp.world.raster import rasterise
from wbqp.world.scene import Scene

SCENE = """
obstacles:
  - {type: box, name: wall, center: [1.5, 0.0, 0.5], size: [0.1, 2.0, 1.0]}
  - {type: box, name: low, center: [0.0, 1.2, 0.06], size: [0.8, 0.1, 0.12]}
  - {type: cylinder, name: post, center: [-0.7, -0.4, 0.5], radius: 0.1, height: 1.0}
"""


@pytest.fixture
def scene_file(tmp_path):
    path = tmp_path / "scene.yaml"
    path.write_text(SCENE)
    return path


def test_map_round_trips_and_cuts_the_scene_at_the_scanner_height(scene_file, tmp_path, capsys):
    out = tmp_path / "maps" / "room.yaml"
    assert main(["map", str(scene_file), "--robot", "hsr", "-o", str(out)]) == 0
    line = capsys.readouterr().out.strip()
    assert line.startswith(f"{out}: ") and "cells" in line and "occupied" in line and "z = 0.184 m" in line
    assert "\n" not in line
    grid = read_map(out)
    assert (tmp_path / "maps" / "room.pgm").is_file()
    # the same grid as rasterising the cross-section the robot's scanner sees; the 0.12 m high box is below the
    # HSR's scan plane (0.184 m), so it is not in the map
    robot = load_robot("hsr")
    section = RobotScanner(robot, Scene.from_yaml(scene_file)).scanner.section
    assert grid == rasterise(section, 0.02)
    assert set(section.names) == {"wall", "post"}
    field = DistanceField(grid)
    assert abs(field.distance(np.array([[1.45, 0.3]]))[0]) < 1e-3  # the wall's face
    assert field.distance(np.array([[0.0, 1.2]]))[0] > 0.3  # no low box


def test_map_json_and_options(scene_file, tmp_path, capsys):
    out = tmp_path / "m.yaml"
    assert main(["map", str(scene_file), "--robot", "youbot", "-o", str(out), "--resolution", "0.05",
                 "--mode", "trinary", "--margin", "0.2", "--json"]) == 0
    data = json.loads(capsys.readouterr().out)
    grid = read_map(out)
    assert data["resolution"] == 0.05 and data["cells"] == [grid.shape[1], grid.shape[0]]
    assert data["occupied"] == grid.counts()["occupied"] and data["partial"] == 0 and data["unknown"] == 0
    assert "low" in RobotScanner(load_robot("youbot"), Scene.from_yaml(scene_file)).scanner.section.names


@pytest.mark.parametrize(("option", "value", "words"), [
    ("--resolution", "0", "argument --resolution: expected a number > 0"),
    ("--resolution", "fine", "argument --resolution: expected a number > 0"),
    ("--margin", "-1", "argument --margin: expected a number >= 0"),
])
def test_map_usage_errors(scene_file, tmp_path, capsys, option, value, words):
    with pytest.raises(SystemExit) as info:
        main(["map", str(scene_file), "--robot", "hsr", "-o", str(tmp_path / "m.yaml"), option, value])
    assert info.value.code == 2
    err = capsys.readouterr().err
    assert err.startswith("wbqp: error: map: ") and words in err and "Traceback" not in err
    assert not (tmp_path / "m.yaml").exists()


def test_map_unknown_robot(scene_file, tmp_path, capsys):
    assert main(["map", str(scene_file), "--robot", "nobot", "-o", str(tmp_path / "m.yaml")]) == 2
    err = capsys.readouterr().err
    assert err.startswith("wbqp: error: ") and "nobot" in err and "Traceback" not in err


def test_map_bad_scene_and_empty_plane(tmp_path, capsys):
    bad = tmp_path / "bad.yaml"
    bad.write_text("obstacles:\n  - {type: box, center: [0, 0], size: [1, 1, 1]}\n")
    assert main(["map", str(bad), "--robot", "hsr", "-o", str(tmp_path / "m.yaml")]) == 2
    err = capsys.readouterr().err.strip()
    assert err.startswith(f"wbqp: error: {bad}: key 'obstacles[0].center': expected a list of 3") and "\n" not in err
    high = tmp_path / "high.yaml"
    high.write_text("obstacles:\n  - {type: box, center: [1, 0, 1.5], size: [1, 1, 1]}\n")
    assert main(["map", str(high), "--robot", "hsr", "-o", str(tmp_path / "m.yaml")]) == 2
    err = capsys.readouterr().err.strip()
    assert err.startswith(f"wbqp: error: {high}: no obstacle meets the plane") and "\n" not in err
    assert list(tmp_path.glob("m.*")) == []


def test_map_into_a_directory_is_refused_before_writing(scene_file, tmp_path, capsys):
    target = tmp_path / "m.yaml"
    target.mkdir()
    assert main(["map", str(scene_file), "--robot", "hsr", "-o", str(target)]) == 2
    assert "expected an output file" in capsys.readouterr().err
    assert not (tmp_path / "m.pgm").exists()
