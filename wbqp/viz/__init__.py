"""meshcat playback of runs: offline HTML export (:func:`write_html`) and a live viewer (:func:`play_live`).

See docs/viz.md. The names are imported on first use, so that ``wbqp --help`` (which imports ``wbqp.viz.cli``)
does not load numpy, meshcat or pinocchio.
"""

from __future__ import annotations

from wbqp._lazy import lazy_exports

_EXPORTS = {"write_html": "html", "play_live": "live", "Playback": "playback",
            "load_playback": "playback"}

__all__ = ["Playback", "load_playback", "play_live", "write_html"]

__getattr__, __dir__ = lazy_exports(globals(), _EXPORTS)
