"""The world: the scene (boxes, cylinders, tables: ``scene``), the geometry more than one layer needs (``geometry``),
and the map: occupancy grids with nav2 semantics, rasterised from a scene or read from nav2's map_server files, and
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
    "TABLE_TOP_THICKNESS": "scene",
    "Box": "scene",
    "CrossSection": "scene",
    "Cylinder": "scene",
    "Scene": "scene",
    "Table": "scene",
    "point_rectangle_sdf": "geometry",
    "add_scene_geometry": "geometry",
}

__all__ = ["FREE", "OCCUPIED", "TABLE_TOP_THICKNESS", "UNKNOWN", "Box", "CrossSection", "Cylinder", "DistanceField",
           "OccupancyGrid", "Scene", "Table", "add_scene_geometry", "map_summary", "point_rectangle_sdf", "rasterise",
           "read_map", "write_map"]

__getattr__, __dir__ = lazy_exports(globals(), _EXPORTS)
