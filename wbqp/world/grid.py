"""A 2-D occupancy grid map with the semantics of nav2 (``nav_msgs/OccupancyGrid``, map_server).

Cell values (int8): 0 free, 100 occupied, -1 unknown; 1..99 the occupancy between (nav2's ``scale`` mode). wbqp's
own rasterised maps (:func:`wbqp.world.raster.rasterise`) store there the share of the cell's area that obstacles
cover, in percent, so that the distance field can place an obstacle's boundary inside a cell
(:mod:`wbqp.world.distance`).

Layout as in nav_msgs/OccupancyGrid: ``data[row, col]``, row 0 the row at the origin, rows along the map's y axis,
columns along its x axis. The map frame's origin is the lower-left corner of cell (0, 0), at the world pose
``origin`` = (x [m], y [m], yaw [rad]) (map_server's ``origin``). A world point p has map coordinates

    (u, v) = Rz(yaw)^T (p - (x, y))        [m]

and lies in cell (row, col) = (floor(v / res), floor(u / res)); the centre of a cell is at
(u, v) = ((col + 1/2) res, (row + 1/2) res). ``res`` is the resolution [m/cell].
"""

from __future__ import annotations

import math

import numpy as np

from wbqp.errors import InputError
from wbqp.robots.frames import yaw_matrix

FREE = 0
OCCUPIED = 100
UNKNOWN = -1


class OccupancyGrid:
    """Cells ``data`` (rows, cols) of int8 values (module docstring), ``resolution`` [m/cell] and ``origin``
    (x [m], y [m], yaw [rad]) of the lower-left corner of cell (0, 0) in the world. The data are copied and made
    read-only."""

    def __init__(self, data: np.ndarray, resolution: float, origin: tuple[float, float, float] = (0.0, 0.0, 0.0)):
        arr = np.asarray(data)
        if arr.ndim != 2 or arr.shape[0] < 1 or arr.shape[1] < 1:
            raise InputError(f"occupancy grid: expected a 2-D array of cells, got shape {arr.shape}")
        if not np.issubdtype(arr.dtype, np.integer):
            raise InputError(f"occupancy grid: expected integer cell values, got {arr.dtype}")
        bad = (arr != UNKNOWN) & ((arr < FREE) | (arr > OCCUPIED))
        if np.any(bad):
            raise InputError(f"occupancy grid: expected cell values -1 or 0..100, got {int(arr[bad][0])}")
        if not (math.isfinite(resolution) and resolution > 0.0):
            raise InputError(f"occupancy grid: expected a resolution > 0 [m/cell], got {resolution}")
        org = tuple(float(v) for v in origin)
        if len(org) != 3 or not all(math.isfinite(v) for v in org):
            raise InputError(f"occupancy grid: expected an origin (x, y, yaw) of 3 finite numbers, got {origin}")
        self.data = arr.astype(np.int8, copy=True)
        self.data.setflags(write=False)
        self.resolution = float(resolution)
        self.origin: tuple[float, float, float] = org  # type: ignore[assignment]
        self._rot = yaw_matrix(org[2])[:2, :2]

    @property
    def shape(self) -> tuple[int, int]:
        """(rows, cols)."""
        return self.data.shape  # type: ignore[return-value]

    @property
    def size(self) -> tuple[float, float]:
        """(width along the map's x, height along its y) [m]."""
        return self.data.shape[1] * self.resolution, self.data.shape[0] * self.resolution

    def coverage(self) -> np.ndarray:
        """(rows, cols) float: the occupancy of each cell as a share in [0, 1] (value / 100); unknown cells 0."""
        return np.clip(self.data, 0, OCCUPIED).astype(float) / OCCUPIED

    def thresholded(self, percent: int = 50) -> OccupancyGrid:
        """The grid with only free, occupied and unknown cells: occupied where the value is ``percent`` or more
        (with covered shares, the cells whose centre an obstacle's straight edge covers), free below, unknown kept."""
        d = self.data
        data = np.where(d == UNKNOWN, UNKNOWN, np.where(d >= percent, OCCUPIED, FREE)).astype(np.int8)
        return OccupancyGrid(data, self.resolution, self.origin)

    def counts(self) -> dict[str, int]:
        """How many cells are free (0), occupied (100), partly occupied (1..99) and unknown (-1)."""
        d = self.data
        return {"free": int(np.count_nonzero(d == FREE)), "occupied": int(np.count_nonzero(d == OCCUPIED)),
                "partial": int(np.count_nonzero((d > FREE) & (d < OCCUPIED))),
                "unknown": int(np.count_nonzero(d == UNKNOWN))}

    # -- frames ------------------------------------------------------------------------------------------
    def to_map(self, points: np.ndarray) -> np.ndarray:
        """World points (n, 2) [m] -> map coordinates (u, v) (n, 2) [m] (module docstring)."""
        return (np.asarray(points, dtype=float) - self.origin[:2]) @ self._rot

    def from_map(self, uv: np.ndarray) -> np.ndarray:
        """Map coordinates (n, 2) [m] -> world points (n, 2) [m]: p = (x, y) + Rz(yaw) (u, v)."""
        return np.asarray(uv, dtype=float) @ self._rot.T + self.origin[:2]

    def cell_of(self, points: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """(rows, cols) int arrays of the cells holding the world points (n, 2); outside the grid they are out of
        range (see :meth:`contains`)."""
        uv = self.to_map(points) / self.resolution
        return np.floor(uv[:, 1]).astype(np.intp), np.floor(uv[:, 0]).astype(np.intp)

    def contains(self, rows: np.ndarray, cols: np.ndarray) -> np.ndarray:
        """Mask of the (rows, cols) that are cells of the grid."""
        return (rows >= 0) & (rows < self.data.shape[0]) & (cols >= 0) & (cols < self.data.shape[1])

    def cell_centres(self, rows: np.ndarray, cols: np.ndarray) -> np.ndarray:
        """World points (n, 2) of the centres of cells (rows, cols)."""
        uv = np.column_stack(((np.asarray(cols) + 0.5) * self.resolution, (np.asarray(rows) + 0.5) * self.resolution))
        return self.from_map(uv)

    def __eq__(self, other: object) -> bool:
        if not isinstance(other, OccupancyGrid):
            return NotImplemented
        return (self.resolution == other.resolution and self.origin == other.origin
                and self.data.shape == other.data.shape and bool(np.array_equal(self.data, other.data)))

    def __hash__(self) -> int:
        return hash((self.resolution, self.origin, self.data.shape, self.data.tobytes()))

    def __repr__(self) -> str:
        rows, cols = self.data.shape
        return (f"OccupancyGrid({cols} x {rows} cells at {self.resolution:g} m, origin "
                f"({self.origin[0]:g}, {self.origin[1]:g}, {self.origin[2]:g}))")
