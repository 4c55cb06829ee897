"""nav2 map_server files: a YAML file naming a PGM or PNG image, read and written with nav2's semantics.

YAML keys (all required except ``mode``, as nav2's loader has them)::

    image: map.pgm            # relative to the YAML file's folder, or absolute
    resolution: 0.05          # [m/cell]
    origin: [x, y, yaw]       # world pose of the lower-left pixel's corner [m, m, rad]
    negate: 0                 # 0/1 or false/true: white is occupied (the thresholds keep their meaning)
    occupied_thresh: 0.65     # occupancy above this is occupied
    free_thresh: 0.196        # occupancy below this is free
    mode: trinary             # trinary (default), scale or raw

Reading a pixel as nav2's map_server does: shade = the mean of its colour channels / the largest value (in
``trinary`` mode an alpha channel's opacity is averaged in too), occupancy p = shade with ``negate`` else 1 - shade;

* trinary: p > occupied_thresh -> 100, p < free_thresh -> 0, else -1 (unknown);
* scale: a pixel that is not opaque -> -1; p > occupied_thresh -> 100, p < free_thresh -> 0, else
  rint((p - free_thresh) / (occupied_thresh - free_thresh) * 100);
* raw: round(shade * 255) when in 0..100, else -1.

The image's top row is the grid's last row (the image shows the map with y up).

Writing (:func:`write_map`), as nav2's map_saver: ``trinary`` pixels 254 free (value <= free percent), 0 occupied
(>= occupied percent), 205 otherwise and unknown; ``scale`` grey (100 - value) / 100, unknown transparent (PNG
only); ``raw`` the value, unknown 255. The thresholds wbqp writes make its files load back to the same grid:
trinary free_thresh 0.196 (so 205, p = 0.196, stays unknown: with nav2's map_saver default 0.25 it would load as
free), occupied 0.65; scale 0.0 and 1.0 (value = rint(100 p): every value 0..100 survives the 8-bit grey).
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import yaml

from wbqp.config import Node, load_yaml
from wbqp.errors import InputError
from wbqp.io import StagedOutputs
from wbqp.world.grid import OCCUPIED, UNKNOWN, OccupancyGrid

MODES = ("trinary", "scale", "raw")
KEYS = ("image", "resolution", "origin", "negate", "occupied_thresh", "free_thresh", "mode")
#: thresholds :func:`write_map` puts in the YAML per mode (module docstring)
WRITE_THRESHOLDS = {"trinary": (0.196, 0.65), "scale": (0.0, 1.0), "raw": (0.196, 0.65)}
IMAGE_FORMATS = ("pgm", "png")


def read_map(path: str | Path) -> OccupancyGrid:
    """The occupancy grid of the nav2 map YAML ``path`` (module docstring). Every problem is a
    :class:`~wbqp.errors.ConfigError` naming the YAML file and the key."""
    node = load_yaml(path)
    node.check_keys(KEYS)
    image = node.path_value("image")
    resolution = node.number("resolution", min=0.0, strict_min=True)
    origin = node.vector("origin", 3)
    negate = _negate(node)
    occupied = node.number("occupied_thresh", min=0.0, max=1.0)
    free = node.number("free_thresh", min=0.0, max=1.0)
    if free >= occupied:
        raise node.error("free_thresh", f"a threshold below occupied_thresh = {occupied:g}, got {free:g}")
    mode = node.string("mode", "trinary", choices=MODES)
    pixels = _read_image(node, image)
    data = occupancy(pixels, mode, negate, free, occupied)
    return OccupancyGrid(data[::-1], resolution, (float(origin[0]), float(origin[1]), float(origin[2])))


def _negate(node: Node) -> bool:
    value = node.raw("negate")
    if isinstance(value, bool) or (isinstance(value, int) and value in (0, 1)):
        return bool(value)
    raise node.error("negate", f"expected 0, 1, true or false, got {value!r}")


def _read_image(node: Node, image: Path) -> np.ndarray:
    """The image's pixels (rows, cols) or (rows, cols, channels) as floats in [0, 1] (channels: grey, or B, G, R and
    an optional alpha), top row first."""
    import cv2

    if not image.exists():
        raise node.error("image", f"expected an image file, but {image} does not exist")
    if not image.is_file():
        raise node.error("image", f"expected an image file, got the directory {image}")
    log = cv2.utils.logging
    level = log.getLogLevel()
    log.setLogLevel(log.LOG_LEVEL_SILENT)  # a broken file is reported below in one line, not by OpenCV's logger
    try:
        pixels = cv2.imread(str(image), cv2.IMREAD_UNCHANGED)
    finally:
        log.setLogLevel(level)
    if pixels is None or pixels.size == 0:
        raise node.error("image", f"expected a PGM or PNG image, cannot read {image} (corrupt or unsupported)")
    if pixels.dtype not in (np.uint8, np.uint16):
        raise node.error("image", f"expected an 8- or 16-bit image, got {pixels.dtype} in {image}")
    if pixels.ndim == 3 and pixels.shape[2] not in (1, 3, 4):
        raise node.error("image", f"expected a grey, colour or colour + alpha image, got {pixels.shape[2]} "
                                  f"channels in {image}")
    return pixels.astype(float) / float(np.iinfo(pixels.dtype).max)


def occupancy(pixels: np.ndarray, mode: str, negate: bool, free: float, occupied: float) -> np.ndarray:
    """Cell values (int8, image row order) of the pixels (floats in [0, 1], module docstring) in ``mode``."""
    if pixels.ndim == 2:
        colour, alpha = pixels[:, :, None], None
    else:
        colour = pixels[:, :, :3] if pixels.shape[2] >= 3 else pixels
        alpha = pixels[:, :, 3] if pixels.shape[2] == 4 else None
    if mode == "trinary" and alpha is not None:
        shade = np.concatenate((colour, alpha[:, :, None]), axis=2).mean(axis=2)
    else:
        shade = colour.mean(axis=2)
    if mode == "raw":
        value = np.round(shade * 255.0)
        return np.where(value <= OCCUPIED, value, UNKNOWN).astype(np.int8)
    p = shade if negate else 1.0 - shade
    if mode == "trinary":
        return np.where(p > occupied, OCCUPIED, np.where(p < free, 0, UNKNOWN)).astype(np.int8)
    scaled = np.rint((p - free) / (occupied - free) * 100.0)
    value = np.where(p > occupied, OCCUPIED, np.where(p < free, 0, scaled))
    if alpha is not None:
        value = np.where(alpha < 1.0, UNKNOWN, value)
    return value.astype(np.int8)


def write_map(grid: OccupancyGrid, path: str | Path, *, mode: str = "scale", image_format: str = "pgm") -> Path:
    """Write ``grid`` as a nav2 map: the YAML ``path`` and the image beside it (same name, ``image_format``),
    both replaced only when both are complete. Returns the image's path.

    ``trinary`` keeps only free, occupied and unknown (values between become unknown or their side of the
    thresholds, as nav2's map_saver does); ``scale`` keeps every value but needs a PNG for unknown cells (their
    pixels are transparent); ``raw`` keeps every value.
    """
    if mode not in MODES:
        raise InputError(f"write_map: expected a mode in {list(MODES)}, got {mode!r}")
    if image_format not in IMAGE_FORMATS:
        raise InputError(f"write_map: expected an image format in {list(IMAGE_FORMATS)}, got {image_format!r}")
    import cv2

    target = Path(path)
    image = target.with_suffix(f".{image_format}")
    if image == target:
        raise InputError(f"{target}: the map YAML needs a name that is not its image's ({image.name})")
    free, occupied = WRITE_THRESHOLDS[mode]
    pixels = _pixels(grid.data[::-1], mode, free, occupied)
    if pixels.ndim == 3 and image_format != "png":
        raise InputError(f"{target}: the grid has unknown cells, which mode 'scale' writes as transparent pixels: "
                         "write a PNG (image_format='png') or use mode 'trinary'")
    meta = {"image": image.name, "mode": mode, "resolution": grid.resolution, "origin": list(grid.origin),
            "negate": 0, "occupied_thresh": occupied, "free_thresh": free}
    with StagedOutputs(target.parent) as out:
        if not cv2.imwrite(str(out.path(image.name)), pixels):
            raise InputError(f"{image}: OpenCV could not write the image")
        out.write_text(target.name, yaml.safe_dump(meta, sort_keys=False, default_flow_style=None))
        out.commit()
    return image


def _pixels(data: np.ndarray, mode: str, free: float, occupied: float) -> np.ndarray:
    """uint8 pixels of the cell values ``data`` (image row order) in ``mode`` (module docstring); (rows, cols, 4)
    BGRA in scale mode with unknown cells, else (rows, cols) grey."""
    known = data >= 0
    value = data.astype(float)
    if mode == "trinary":
        grey = np.where(~known, 205, np.where(data <= round(free * 100), 254,
                                              np.where(data >= round(occupied * 100), 0, 205)))
        return grey.astype(np.uint8)
    if mode == "raw":
        return np.where(known, data, 255).astype(np.uint8)
    grey = np.floor(255.0 * (OCCUPIED - value) / OCCUPIED + 0.5)
    grey = np.where(known, grey, 128).astype(np.uint8)
    if known.all():
        return grey
    bgra = np.repeat(grey[:, :, None], 4, axis=2)
    bgra[:, :, 3] = np.where(known, 255, 0)
    return bgra


def map_summary(grid: OccupancyGrid) -> str:
    """One line: cells, size [m], resolution and how many cells are occupied, partly occupied and unknown."""
    rows, cols = grid.shape
    w, h = grid.size
    n = grid.counts()
    return (f"{cols} x {rows} cells ({w:.2f} x {h:.2f} m at {grid.resolution:g} m), {n['occupied']} occupied, "
            f"{n['partial']} partly occupied, {n['unknown']} unknown")

