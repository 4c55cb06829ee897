"""nav2 map_server files: round trips of wbqp's writer, hand-written nav2 files, and one-line errors for bad ones."""

from __future__ import annotations

from pathlib import Path

import cv2
import numpy as np
import pytest

from wbqp.errors import ConfigError, InputError
from wbqp.world.grid import OccupancyGrid
from wbqp.world.mapfile import read_map, write_map

NAV2_YAML = """image: {image}
resolution: 0.1
origin: [-1.0, 2.0, 0.0]
negate: {negate}
occupied_thresh: 0.65
free_thresh: {free}
{mode}"""


def _write(tmp_path: Path, text: str, name: str = "map.yaml") -> Path:
    p = tmp_path / name
    p.write_text(text, encoding="utf-8")
    return p


def _grid(seed: int = 0, unknown: bool = True) -> OccupancyGrid:
    rng = np.random.default_rng(seed)
    data = rng.integers(-1 if unknown else 0, 101, (7, 9)).astype(np.int8)
    return OccupancyGrid(data, 0.05, (1.5, -2.25, 0.3))


@pytest.mark.parametrize(("mode", "image_format"), [("scale", "png"), ("raw", "pgm"), ("raw", "png")])
def test_every_grid_loads_back_the_same(tmp_path, mode, image_format):
    g = _grid()
    image = write_map(g, tmp_path / "m.yaml", mode=mode, image_format=image_format)
    assert image == tmp_path / f"m.{image_format}"
    assert read_map(tmp_path / "m.yaml") == g


def test_every_value_survives_scale_mode_in_a_pgm(tmp_path):
    g = OccupancyGrid(np.arange(101, dtype=np.int8).reshape(1, -1), 0.02, (0.0, 0.0, 0.0))
    write_map(g, tmp_path / "m.yaml")
    assert read_map(tmp_path / "m.yaml") == g


def test_trinary_round_trip_keeps_unknown_unknown(tmp_path):
    data = np.array([[0, 100, -1], [-1, 0, 100]], dtype=np.int8)
    g = OccupancyGrid(data, 0.05, (0.0, 0.0, 0.0))
    write_map(g, tmp_path / "m.yaml", mode="trinary")
    pixels = cv2.imread(str(tmp_path / "m.pgm"), cv2.IMREAD_UNCHANGED)
    assert pixels.tolist() == [[205, 254, 0], [254, 0, 205]]  # nav2's colours, image top row = last grid row
    assert read_map(tmp_path / "m.yaml") == g


def test_scale_mode_refuses_unknown_cells_in_a_pgm_and_writes_nothing(tmp_path):
    with pytest.raises(InputError, match="PNG"):
        write_map(_grid(), tmp_path / "m.yaml", mode="scale", image_format="pgm")
    assert list(tmp_path.iterdir()) == []


def test_a_hand_written_nav2_ascii_pgm_loads(tmp_path):
    # 3 rows x 4 columns; top row first, as an image: free 254, occupied 0, unknown 205, and two greys around the
    # thresholds (p = 1 - 90/255 = 0.647 -> unknown, p = 1 - 80/255 = 0.686 -> occupied)
    (tmp_path / "room.pgm").write_text("P2\n# written by hand\n4 3\n255\n"
                                       "254 254 0 205\n254 90 80 254\n0 0 0 0\n", encoding="ascii")
    path = _write(tmp_path, NAV2_YAML.format(image="room.pgm", negate=0, free=0.196, mode="mode: trinary\n"))
    g = read_map(path)
    assert g.resolution == 0.1 and g.origin == (-1.0, 2.0, 0.0)
    assert g.data.tolist() == [[100, 100, 100, 100], [0, -1, 100, 0], [0, 0, 100, -1]]
    # the world point at the centre of the image's top-left pixel is in the grid's last row
    rows, cols = g.cell_of(np.array([[-0.95, 2.25]]))
    assert (rows[0], cols[0]) == (2, 0)


def test_a_hand_written_binary_pgm_with_nav2s_saver_thresholds_reads_unknown_as_free(tmp_path):
    # nav2's map_saver writes free_thresh 0.25: unknown grey 205 is p = 0.196 < 0.25, so nav2 loads it as free
    # (and so does wbqp: the same semantics); negate flips which end is occupied
    pixels = np.array([[205, 254], [0, 128]], dtype=np.uint8)
    cv2.imwrite(str(tmp_path / "m.pgm"), pixels)
    path = _write(tmp_path, NAV2_YAML.format(image="m.pgm", negate=0, free=0.25, mode=""))
    assert read_map(path).data.tolist() == [[100, -1], [0, 0]]
    path = _write(tmp_path, NAV2_YAML.format(image="m.pgm", negate="true", free=0.25, mode=""), "neg.yaml")
    assert read_map(path).data.tolist() == [[0, -1], [100, 100]]


def test_scale_and_raw_modes_of_hand_written_files(tmp_path):
    # scale: a transparent pixel is unknown, greys between the thresholds map linearly onto 0..100
    bgra = np.zeros((1, 3, 4), dtype=np.uint8)
    bgra[0, :, :3] = [[255, 255, 255], [127, 127, 127], [0, 0, 0]]
    bgra[0, :, 3] = [255, 255, 0]
    cv2.imwrite(str(tmp_path / "s.png"), bgra)
    path = _write(tmp_path, NAV2_YAML.format(image="s.png", negate=0, free=0.25, mode="mode: scale\n"))
    p = 1 - 127 / 255
    assert read_map(path).data.tolist() == [[0, round((p - 0.25) / 0.4 * 100), -1]]
    cv2.imwrite(str(tmp_path / "r.pgm"), np.array([[0, 42, 100, 101, 255]], dtype=np.uint8))
    path = _write(tmp_path, NAV2_YAML.format(image="r.pgm", negate=0, free=0.25, mode="mode: raw\n"), "r.yaml")
    assert read_map(path).data.tolist() == [[0, 42, 100, -1, -1]]


GOOD = {"image": "m.pgm", "resolution": 0.05, "origin": "[0.0, 0.0, 0.0]", "negate": 0, "occupied_thresh": 0.65,
        "free_thresh": 0.196}


@pytest.mark.parametrize(("change", "key", "words"), [
    ({"image": None}, "image", "missing required key"),
    ({"resolution": None}, "resolution", "missing required key"),
    ({"negate": None}, "negate", "missing required key"),
    ({"resolution": -0.05}, "resolution", "> 0.0"),
    ({"resolution": "fine"}, "resolution", "finite number"),
    ({"origin": "[0.0, 0.0]"}, "origin", "3 finite numbers"),
    ({"negate": 2}, "negate", "0, 1, true or false"),
    ({"occupied_thresh": 1.5}, "occupied_thresh", "<= 1.0"),
    ({"free_thresh": 0.7}, "free_thresh", "below occupied_thresh"),
    ({"mode": "binary"}, "mode", "one of"),
    ({"resolutoin": 0.05}, "resolutoin", "unknown key (did you mean 'resolution'?)"),
    ({"image": "missing.pgm"}, "image", "does not exist"),
    ({"image": "broken.pgm"}, "image", "cannot read"),
    ({"image": "folder"}, "image", "directory"),
])
def test_bad_map_files_give_one_line_errors_naming_the_file_and_key(tmp_path, change, key, words):
    cv2.imwrite(str(tmp_path / "m.pgm"), np.zeros((2, 2), dtype=np.uint8))
    (tmp_path / "broken.pgm").write_bytes(b"P5\n3 2\n255\nab")
    (tmp_path / "folder").mkdir()
    fields = {**GOOD, **change}
    text = "".join(f"{k}: {v}\n" for k, v in fields.items() if v is not None)
    path = _write(tmp_path, text)
    with pytest.raises(ConfigError) as info:
        read_map(path)
    message = str(info.value)
    assert message.startswith(f"{path}: key '{key}': ") and words in message and "\n" not in message


def test_a_file_that_is_not_a_mapping_or_is_missing(tmp_path):
    with pytest.raises(ConfigError, match="does not exist"):
        read_map(tmp_path / "none.yaml")
    with pytest.raises(ConfigError, match="mapping at the top level"):
        read_map(_write(tmp_path, "- 1\n- 2\n"))


def test_a_failed_write_keeps_the_old_files(tmp_path):
    g = _grid(unknown=False)
    write_map(g, tmp_path / "m.yaml")
    before = {p.name: p.read_bytes() for p in tmp_path.iterdir()}
    data = g.data.copy()
    data[0, 0] = -1
    with pytest.raises(InputError):  # unknown cells in a scale-mode PGM: refused
        write_map(OccupancyGrid(data, 0.05), tmp_path / "m.yaml", mode="scale", image_format="pgm")
    assert {p.name: p.read_bytes() for p in tmp_path.iterdir()} == before
