"""The map: occupancy grids with nav2 semantics, rasterised from a scene or read from nav2's map_server files, and
their signed distance field.

The names below are imported on first use (``wbqp --help`` stays fast; the distance field loads numba).
"""

from __future__ import annotations

from wbqp._lazy import lazy_exports

_EXPORTS = {
    "FREE": "grid",
    "OCCUPIED": "grid",
    "UNKNOWN": "grid",
    "OccupancyGrid": "grid",
    "rasterise": "raster",
    "DistanceField": "distance",
    "read_map": "mapfile",
    "write_map": "mapfile",
    "map_summary": "mapfile",
}

__all__ = ["FREE", "OCCUPIED", "UNKNOWN", "DistanceField", "OccupancyGrid", "map_summary", "rasterise", "read_map",
           "write_map"]

__getattr__, __dir__ = lazy_exports(globals(), _EXPORTS)
