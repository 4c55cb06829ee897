"""Offline HTML export: one self-contained file (meshcat's viewer script + the scene commands), no server.

meshcat 0.3.2 builds its static HTML in the server process (``Visualizer.static_html()`` asks the server for its
scene tree). :class:`RecordingWindow` keeps the same tree in this process instead (same replacement rules), so the
export needs no server, no port and no network; :func:`render_html` embeds the recorded commands in the viewer page
the way the server does, plus a small script:

- URL parameters ``?t=SECONDS`` (run time; pauses the animation there, closes the control panel: for stills and
  tests) and ``?speed=S`` (playback speed, default the one given at export);
- ``window.wbqp.seek(t)`` and ``window.wbqp.duration`` for scripting; ``document.title`` ends with ``[ready]``
  once every command has been applied;
- a legend (top left) with each run's label and colours.
"""

from __future__ import annotations

import base64
import html
import json
import re
from collections.abc import Sequence
from pathlib import Path
from typing import Any

from wbqp.viz.drawing import SceneSummary, draw_runs
from wbqp.viz.playback import Playback, load_playback


class RecordingWindow:
    """A stand-in for meshcat's ``ViewerWindow`` that records the scene tree instead of sending it to a server.

    Rules (those of meshcat's server): ``set_object`` replaces a node's object and clears its properties;
    ``set_transform`` replaces its transform; ``set_property`` appends; ``delete`` removes a subtree; the
    animation is kept once and replayed last. Floats are packed in single precision (the viewer uses float32).
    meshcat's time-based element UUIDs are renumbered in order of appearance, so that the same scene gives the
    same bytes.
    """

    def __init__(self) -> None:
        from meshcat.servers.tree import SceneTree

        self.tree = SceneTree()
        self.animation: bytes | None = None
        self._ids: dict[str, str] = {}

    def send(self, command: Any) -> None:
        import umsgpack
        from meshcat.servers.tree import SceneTree, find_node

        data = _renumber(command.lower(), self._ids)
        kind = data["type"]
        blob = umsgpack.packb(data, force_float_precision="single")
        path = [p for p in data.get("path", "").split("/") if p]
        if kind == "set_animation":
            self.animation = blob
            return
        if kind == "delete":
            if path:
                find_node(self.tree, path[:-1]).pop(path[-1], None)
            else:
                self.tree = SceneTree()
            return
        node = find_node(self.tree, path)
        if kind == "set_object":
            node.object, node.properties = blob, []
        elif kind == "set_transform":
            node.transform = blob
        elif kind == "set_property":
            node.properties.append(blob)
        else:
            raise ValueError(f"RecordingWindow cannot record a {kind!r} command")

    def commands(self) -> list[bytes]:
        """The recorded commands in replay order (tree walk: object, properties, transform; animation last)."""
        from meshcat.servers.tree import walk

        out: list[bytes] = []
        for node in walk(self.tree):
            if node.object is not None:
                out.append(node.object)
            out.extend(node.properties)
            if node.transform is not None:
                out.append(node.transform)
        if self.animation is not None:
            out.append(self.animation)
        return out


_UUID = re.compile(r"[0-9a-f]{8}-[0-9a-f]{4}-[0-9a-f]{4}-[0-9a-f]{4}-[0-9a-f]{12}")


def _renumber(obj: Any, ids: dict[str, str]) -> Any:
    """``obj`` with every UUID string replaced by a counter-based one (the same UUID maps to the same number)."""
    if isinstance(obj, str) and _UUID.fullmatch(obj):
        return ids.setdefault(obj, f"00000000-0000-4000-8000-{len(ids):012x}")
    if isinstance(obj, dict):
        return {k: _renumber(v, ids) for k, v in obj.items()}
    if isinstance(obj, list):
        return [_renumber(v, ids) for v in obj]
    return obj


_PAGE = """<!DOCTYPE html>
<html>
<head><meta charset="utf-8"><title>{title}</title>
<style>
body {{ margin: 0; }}
#meshcat-pane {{ width: 100vw; height: 100vh; overflow: hidden; }}
#wbqp-legend {{ position: fixed; left: 8px; top: 8px; font: 12px sans-serif; background: rgba(255,255,255,0.85);
  padding: 4px 8px; border-radius: 4px; pointer-events: none; }}
#wbqp-legend span {{ display: inline-block; width: 18px; height: 4px; margin: 0 2px 3px 0; }}
</style></head>
<body>
<div id="meshcat-pane"></div>
<div id="wbqp-legend">{legend}</div>
<script>{viewer_js}</script>
<script>
var viewer = new MeshCat.Viewer(document.getElementById("meshcat-pane"));
(function () {{
  const commands = {commands};
  for (const c of commands) {{
    const s = atob(c), b = new Uint8Array(s.length);
    for (let i = 0; i < s.length; i++) b[i] = s.charCodeAt(i);
    viewer.handle_command_bytearray(b);
  }}
  const info = {info};
  const params = new URLSearchParams(window.location.search);
  let speed = parseFloat(params.get("speed") || info.speed);
  if (!(speed > 0)) speed = info.speed;
  viewer.animator.mixer.timeScale = speed / info.speed;
  window.wbqp = {{
    duration: info.duration,
    seek: function (t) {{ viewer.animator.pause(); viewer.animator.seek(t / info.speed); }}
  }};
  if (params.has("t")) {{
    window.wbqp.seek(parseFloat(params.get("t")));
    viewer.gui.close();
  }}
  document.title = document.title + " [ready]";
}})();
</script>
</body>
</html>
"""


def render_html(window: RecordingWindow, summary: SceneSummary, title: str) -> str:
    """The self-contained page for the recorded scene (meshcat's ``main.min.js`` inlined)."""
    import meshcat

    js_path = Path(meshcat.__file__).resolve().parent / "viewer" / "dist" / "main.min.js"
    viewer_js = js_path.read_text(encoding="utf-8")
    commands = "[" + ",\n".join(f'"{base64.b64encode(c).decode("ascii")}"' for c in window.commands()) + "]"
    legend = "<br>".join(
        f'<span style="background:{e.executed}"></span><span style="background:{e.planned}"></span>'
        f"{html.escape(e.label)}" for e in summary.legend)
    info = json.dumps({"duration": summary.duration, "speed": summary.speed})
    return _PAGE.format(title=html.escape(title), legend=legend, viewer_js=viewer_js.replace("</script", "<\\/script"),
                        commands=commands, info=info)


def write_html(runs: Sequence[str | Path | Playback], path: str | Path, *, speed: float = 1.0,
               source: str = "ground-truth", fps: float = 20.0, title: str | None = None) -> dict[str, Any]:
    """Write one offline HTML replaying ``runs`` together (run files or :class:`Playback`); the first run opaque,
    the others translucent, each with its own path colours. Written through :func:`wbqp.io.atomic_path`.

    Returns a JSON-ready summary: output path, size [bytes], duration [s], frames, runs with their notes.
    """
    import meshcat

    from wbqp.errors import InputError
    from wbqp.io import write_text_atomic

    if not runs:
        raise InputError("write_html: no runs to draw")
    if not speed > 0:
        raise InputError(f"speed: expected a positive playback speed, got {speed}")
    plays = [r if isinstance(r, Playback) else load_playback(r, source) for r in runs]
    window = RecordingWindow()
    vis = meshcat.Visualizer(window=window)
    summary = draw_runs(vis, plays, fps=fps, speed=speed)
    page = render_html(window, summary, title or "wbqp: " + ", ".join(p.label for p in plays))
    write_text_atomic(path, page)
    return {"html": str(path), "bytes": len(page.encode("utf-8")), "duration": summary.duration,
            "frames": summary.frames, "speed": speed, "source": source,
            "runs": [{"name": p.name, "label": p.label, "robot": p.robot, "ticks": int(p.t.size), "notes": notes}
                     for p, notes in zip(plays, summary.notes)]}
