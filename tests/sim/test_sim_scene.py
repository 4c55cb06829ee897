"""Scene YAML: obstacle types, table parts, errors naming the file and the key."""

from __future__ import annotations

import math

import pytest

from wbqp.errors import ConfigError
from wbqp.world.scene import TABLE_TOP_THICKNESS, Box, Cylinder, Scene


def write(tmp_path, text: str):
    path = tmp_path / "scene.yaml"
    path.write_text(text)
    return path


def test_all_types_from_yaml(tmp_path):
    scene = Scene.from_yaml(write(tmp_path, """
obstacles:
  - {type: box, center: [1, 2, 0.5], size: [0.2, 3, 1], yaw: 0.3, name: wall}
  - {type: cylinder, center: [0, -1, 0.4], radius: 0.1, height: 0.8}
  - {type: table, center: [2, 0], size: [1.0, 0.6], height: 0.75, leg_radius: 0.03}
"""))
    wall, cyl, table = scene.obstacles
    assert wall == Box((1.0, 2.0, 0.5), (0.2, 3.0, 1.0), 0.3, "wall")
    assert cyl == Cylinder((0.0, -1.0, 0.4), 0.1, 0.8, "cylinder1")
    assert table.name == "table2" and table.thickness == TABLE_TOP_THICKNESS and table.yaw == 0.0
    assert len(scene.primitives()) == 1 + 1 + 5


def test_table_parts_geometry():
    scene = Scene.from_dict({"obstacles": [{"type": "table", "center": [1, 2], "size": [1.0, 0.6], "height": 0.8,
                                            "leg_radius": 0.05, "thickness": 0.04, "yaw": math.pi / 2}]})
    top, *legs = scene.obstacles[0].parts()
    assert top.name == "table0/top" and top.z_range == pytest.approx((0.76, 0.8))
    assert top.size == (1.0, 0.6, 0.04) and top.yaw == math.pi / 2
    for leg in legs:
        assert leg.radius == 0.05 and leg.z_range == pytest.approx((0.0, 0.76))
    # yaw pi/2: the table's x axis is the world's y axis; legs inset by r from both edges
    centres = sorted((round(leg.center[0], 12), round(leg.center[1], 12)) for leg in legs)
    assert centres == sorted([(1 + sx, 2 + sy) for sx in (-0.25, 0.25) for sy in (-0.45, 0.45)])


def test_cross_section_selects_by_height():
    scene = Scene.from_dict({"obstacles": [
        {"type": "table", "center": [0, 0], "size": [1, 1], "height": 0.7, "leg_radius": 0.05},
        {"type": "box", "center": [3, 0, 1.5], "size": [1, 1, 1]},
    ]})
    low = scene.cross_section(0.2)
    assert low.rect_names == () and len(low.circ_names) == 4
    slab = scene.cross_section(0.69)
    assert slab.rect_names == ("table0/top",) and slab.circ_names == ()
    assert scene.cross_section(0.8).names == ()
    band = scene.cross_section(0.0, 1.0)
    assert set(band.names) == {"table0/top", "box1", *(f"table0/leg{i}" for i in range(4))}


def test_empty_scene(tmp_path):
    with pytest.raises(ConfigError, match=r"the file is empty.*obstacles: \[\]"):  # a file cut to nothing
        Scene.from_yaml(write(tmp_path, ""))
    assert Scene.from_yaml(write(tmp_path, "obstacles: []\n")).obstacles == ()
    assert len(Scene().cross_section(0.1)) == 0


@pytest.mark.parametrize(("obstacle", "key", "expected"), [
    ("{type: sphere, center: [0, 0, 0]}", "obstacles[2].type", "expected one of"),
    ("{type: box, size: [1, 1, 1]}", "obstacles[2].center", "missing required key"),
    ("{type: box, center: [0, 0], size: [1, 1, 1]}", "obstacles[2].center", "3 finite numbers"),
    ("{type: box, center: [0, 0, 0], size: [1, -1, 1]}", "obstacles[2].size", "positive"),
    ("{type: cylinder, center: [0, 0, 0], radius: -0.1, height: 1}", "obstacles[2].radius", "> 0"),
    ("{type: table, center: [0, 0, 0], size: [1, 1], height: 1, leg_radius: 0.1}", "obstacles[2].center",
     "2 finite numbers"),
    ("{type: table, center: [0, 0], size: [1, 1], height: 0.7}", "obstacles[2].leg_radius", "missing"),
    ("{type: table, center: [0, 0], size: [1, 1], height: 0.7, leg_radius: 0.6}", "obstacles[2].leg_radius",
     "fit under the top"),
    ("{type: box, center: [0, 0, 0], size: [1, 1, 1], raduis: 1}", "obstacles[2].raduis", "unknown key"),
    ("{type: box, center: [0, 0, 0], size: [1, 1, 1], name: a}", "obstacles[2].name", "unique"),
])
def test_errors_name_file_and_key(tmp_path, obstacle, key, expected):
    path = write(tmp_path, f"""
obstacles:
  - {{type: box, center: [0, 0, 0], size: [1, 1, 1], name: a}}
  - {{type: cylinder, center: [0, 0, 0], radius: 1, height: 1}}
  - {obstacle}
""")
    with pytest.raises(ConfigError) as info:
        Scene.from_yaml(path)
    message = str(info.value)
    assert str(path) in message and f"'{key}'" in message and expected in message


def test_missing_file_and_bad_top_level(tmp_path):
    with pytest.raises(ConfigError, match="does not exist"):
        Scene.from_yaml(tmp_path / "nope.yaml")
    with pytest.raises(ConfigError, match="obstacles"):
        Scene.from_yaml(write(tmp_path, "obstacles: {type: box}\n"))
