"""meshcat playback of runs: offline HTML export (:func:`write_html`) and a live viewer (:func:`play_live`).

See docs/viz.md. The names are imported on first use, so that ``wbqp --help`` (which imports ``wbqp.viz.cli``)
does not load numpy, meshcat or pinocchio.
"""

from __future__ import annotations

import importlib
from typing import Any

_EXPORTS = {"write_html": "wbqp.viz.html", "play_live": "wbqp.viz.live", "Playback": "wbqp.viz.playback",
            "load_playback": "wbqp.viz.playback"}

__all__ = ["Playback", "load_playback", "play_live", "write_html"]


def __getattr__(name: str) -> Any:
    if name in _EXPORTS:
        return getattr(importlib.import_module(_EXPORTS[name]), name)
    raise AttributeError(f"module 'wbqp.viz' has no attribute {name!r}")
