"""The base laser's one home (issue 23): REP 117 points and planar poses, the scan's health monitor, scan-to-map
matching, localisation (odometry + scans), and the obstacle memory as a rolling occupancy grid in the odom frame.

The names below are imported on first use (the kernels load numba).
"""

from __future__ import annotations

from wbqp._lazy import lazy_exports

_EXPORTS = {
    "beams_to_points": "polar",
    "between": "polar",
    "compose": "polar",
    "MatcherSettings": "matcher",
    "MatchResult": "matcher",
    "ScanMatcher": "matcher",
    "Estimate": "localiser",
    "LocalisationStatus": "localiser",
    "Localiser": "localiser",
    "OdometryNoise": "localiser",
    "ObstacleGrid": "obstacle_grid",
    "FrozenScan": "monitor",
    "ScanMonitor": "monitor",
}

__all__ = ["Estimate", "FrozenScan", "LocalisationStatus", "Localiser", "MatchResult", "MatcherSettings",
           "ObstacleGrid", "OdometryNoise", "ScanMatcher", "ScanMonitor", "beams_to_points", "between", "compose"]

__getattr__, __dir__ = lazy_exports(globals(), _EXPORTS)
