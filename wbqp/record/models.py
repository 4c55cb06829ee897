"""Camera, board and extrinsic descriptions read from YAML (SPEC section 3).

CAM.yaml::

    width: 1280          # image size [px]
    height: 800
    fps: 30              # frame rate [1/s]; timestamps are frame_index / fps
    K: [[900, 0, 639.5], [0, 900, 399.5], [0, 0, 1]]   # pinhole intrinsics [px]
    dist: [0, 0, 0, 0, 0]                               # OpenCV order k1 k2 p1 p2 [k3 [k4 k5 k6 [s1..s4 [tx ty]]]]

BOARD.yaml::

    type: grid
    dictionary: DICT_4X4_50
    markers: [4, 5]           # markers along x and y
    marker_length: 0.045      # black square side [m]
    marker_separation: 0.01   # gap between markers [m]
    first_id: 0

EXT.yaml::

    T_base_camera: {position: [x, y, z], quaternion: [x, y, z, w]}   # camera pose in base_link
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np

from wbqp.config import Node, load_yaml
from wbqp.record.poses import Pose

#: Distortion vector lengths OpenCV accepts.
DIST_LENGTHS = (0, 4, 5, 8, 12, 14)
#: the widest or tallest image [px] a camera YAML may give
MAX_IMAGE_SIZE = 100_000


@dataclass(frozen=True)
class CameraModel:
    """Pinhole camera with OpenCV distortion: ``K`` 3 x 3 [px], ``dist`` (k1, k2, p1, p2, ...), size [px], fps."""

    width: int
    height: int
    fps: float
    K: np.ndarray
    dist: np.ndarray
    source: str = "<api>"

    @property
    def size(self) -> tuple[int, int]:
        """(width, height) as OpenCV wants it."""
        return (self.width, self.height)

    @property
    def has_distortion(self) -> bool:
        return bool(np.any(self.dist != 0.0))


@dataclass(frozen=True)
class BoardModel:
    """An ArUco grid board: ``markers`` = (nx, ny), ``marker_length`` and ``marker_separation`` [m].

    The board frame is OpenCV's ``GridBoard`` frame: origin at the outer corner of marker ``first_id``, x along the
    rows of markers, y along the columns, z = x cross y (pointing into the board, away from a viewer).
    """

    dictionary: str
    markers: tuple[int, int]
    marker_length: float
    marker_separation: float
    first_id: int = 0
    source: str = "<api>"

    @property
    def size(self) -> tuple[float, float]:
        """Outer size of the marker grid (x, y) [m]: n L + (n - 1) s."""
        nx, ny = self.markers
        return (nx * self.marker_length + (nx - 1) * self.marker_separation,
                ny * self.marker_length + (ny - 1) * self.marker_separation)

    def dictionary_object(self):
        """The OpenCV predefined dictionary (``cv2.aruco.Dictionary``)."""
        import cv2

        return cv2.aruco.getPredefinedDictionary(getattr(cv2.aruco, self.dictionary))

    def cv_board(self):
        """The ``cv2.aruco.GridBoard`` with these markers and ids first_id .. first_id + nx ny - 1."""
        import cv2

        nx, ny = self.markers
        ids = np.arange(self.first_id, self.first_id + nx * ny, dtype=np.int32)
        return cv2.aruco.GridBoard((nx, ny), self.marker_length, self.marker_separation,
                                   self.dictionary_object(), ids)


def dictionary_names() -> list[str]:
    """Names of OpenCV's predefined ArUco dictionaries (``DICT_4X4_50`` ...)."""
    import cv2

    return sorted(n for n in dir(cv2.aruco) if n.startswith("DICT_"))


def camera_from_node(node: Node) -> CameraModel:
    """Build a :class:`CameraModel` from a YAML node; errors name the file and the key."""
    node.check_keys(["width", "height", "fps", "K", "dist"])
    width = node.integer("width", min=1, max=MAX_IMAGE_SIZE)
    height = node.integer("height", min=1, max=MAX_IMAGE_SIZE)
    fps = node.number("fps", min=0.0, strict_min=True, quantity="frequency")
    K = node.matrix("K", (3, 3))
    node.check_range("K", np.abs(K), "pixels")
    if K[0, 0] <= 0 or K[1, 1] <= 0 or abs(K[2, 2] - 1.0) > 1e-9 or np.any(K[2, :2] != 0) or K[1, 0] != 0:
        raise node.error("K", f"expected [[fx, s, cx], [0, fy, cy], [0, 0, 1]] with fx, fy > 0, got {K.tolist()}")
    dist = node.vector("dist", None, default=[], quantity="distortion")
    if len(dist) not in DIST_LENGTHS:
        raise node.error("dist", f"expected {', '.join(map(str, DIST_LENGTHS))} coefficients "
                                 f"(OpenCV order), got {len(dist)}")
    return CameraModel(width, height, fps, K, dist, str(node.file))


def load_camera(path: str | Path) -> CameraModel:
    """Read CAM.yaml (see the module docstring)."""
    return camera_from_node(load_yaml(path))


def board_from_node(node: Node) -> BoardModel:
    """Build a :class:`BoardModel` from a YAML node; an unknown dictionary names the known ones."""
    node.check_keys(["type", "dictionary", "markers", "marker_length", "marker_separation", "first_id"])
    node.string("type", choices=["grid"])
    names = dictionary_names()
    name = node.string("dictionary")
    if name not in names:
        raise node.error("dictionary", f"expected an OpenCV predefined dictionary name ({', '.join(names)}), "
                                       f"got {name!r}")
    markers = node.vector("markers", 2)
    if np.any(markers != np.round(markers)) or np.any(markers < 1):
        raise node.error("markers", f"expected [nx, ny], two positive integers, got {markers.tolist()}")
    nx, ny = int(markers[0]), int(markers[1])
    length = node.number("marker_length", min=0.0, strict_min=True, quantity="length")
    sep = node.number("marker_separation", min=0.0, strict_min=True, quantity="length")
    first_id = node.integer("first_id", default=0, min=0)
    board = BoardModel(name, (nx, ny), length, sep, first_id, str(node.file))
    size = len(board.dictionary_object().bytesList)
    if first_id + nx * ny > size:
        raise node.error("markers", f"expected at most {size - first_id} markers for {name} from id {first_id}, "
                                    f"got {nx} x {ny} = {nx * ny}")
    return board


def load_board(path: str | Path) -> BoardModel:
    """Read BOARD.yaml (see the module docstring)."""
    return board_from_node(load_yaml(path))


def pose_from_node(node: Node) -> Pose:
    """``{position: [x, y, z], quaternion: [x, y, z, w]}`` -> :class:`Pose` (quaternion normalised)."""
    node.check_keys(["position", "quaternion"])
    position = node.vector("position", 3, quantity="position")
    quat = node.vector("quaternion", 4, quantity="quaternion")
    norm = float(np.linalg.norm(quat))
    if norm < 1e-9:
        raise node.error("quaternion", "expected a non-zero quaternion [x, y, z, w]")
    return Pose(position, quat / norm)


def load_extrinsic(path: str | Path) -> Pose:
    """Read EXT.yaml: the camera pose in ``base_link`` (``T_base_camera``)."""
    node = load_yaml(path)
    node.check_keys(["T_base_camera"])
    return pose_from_node(node.child("T_base_camera"))


def data_path(name: str) -> Path:
    """Path of an example file shipped in ``wbqp/record/data`` (``camera_1280x800.yaml`` ...)."""
    return Path(__file__).parent / "data" / name
