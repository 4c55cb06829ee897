"""Live viewing: a meshcat server on loopback that this process starts, feeds, and always stops.

meshcat 0.3.2's ``Visualizer.close()`` does not stop the server it started, and its server runs in its own session
(Ctrl-C in the terminal does not reach it). :class:`MeshcatServer` therefore starts
``python -m meshcat.servers.zmqserver`` itself (it binds 127.0.0.1 only), reads the ZMQ and web URLs it prints,
and on exit terminates it (SIGTERM, then SIGKILL after a grace period) and reaps it. :func:`play_live` converts
SIGTERM and SIGHUP into the same clean exit as Ctrl-C while it runs.
"""

from __future__ import annotations

import contextlib
import os
import select
import signal
import subprocess
import sys
import time
from collections.abc import Callable, Iterator, Sequence
from typing import Any

from wbqp.errors import WbqpError
from wbqp.viz.drawing import SceneSummary, draw_runs
from wbqp.viz.playback import Playback

#: Seconds allowed for the server to print its URLs, and for it to exit after SIGTERM.
START_TIMEOUT = 30.0
STOP_TIMEOUT = 5.0
#: Seconds a ZMQ request to the server may take before the server is declared dead.
REQUEST_TIMEOUT_MS = 20000


class MeshcatServer:
    """A meshcat server child process: ``start()`` -> (zmq_url, web_url); ``stop()`` terminates and reaps it."""

    def __init__(self) -> None:
        self.proc: subprocess.Popen[bytes] | None = None
        self.zmq_url = ""
        self.web_url = ""

    @property
    def pid(self) -> int | None:
        return None if self.proc is None else self.proc.pid

    def start(self, timeout: float = START_TIMEOUT) -> tuple[str, str]:
        env = dict(os.environ)
        self.proc = subprocess.Popen([sys.executable, "-u", "-m", "meshcat.servers.zmqserver"],
                                     stdout=subprocess.PIPE, stderr=subprocess.DEVNULL, stdin=subprocess.DEVNULL,
                                     env=env, start_new_session=True)
        assert self.proc.stdout is not None
        deadline = time.monotonic() + timeout
        lines: dict[str, str] = {}
        fd = self.proc.stdout.fileno()
        buf = b""
        while not ("zmq_url" in lines and "web_url" in lines):
            left = deadline - time.monotonic()
            if left <= 0 or self.proc.poll() is not None:
                rc = self.proc.poll()
                self.stop()
                raise WbqpError("the meshcat server did not start" + (f" (exit status {rc})" if rc is not None
                                                                      else f" within {timeout:.0f} s"))
            ready, _, _ = select.select([fd], [], [], min(left, 0.5))
            if ready:
                buf += os.read(fd, 4096)
                *done, buf = buf.split(b"\n")
                for line in done:
                    key, sep, value = line.decode("utf-8", "replace").strip().partition("=")
                    if sep and key in ("zmq_url", "web_url"):
                        lines[key] = value
        self.zmq_url, self.web_url = lines["zmq_url"], lines["web_url"]
        return self.zmq_url, self.web_url

    def stop(self, timeout: float = STOP_TIMEOUT) -> None:
        """Terminate the server (SIGTERM, SIGKILL after ``timeout`` s) and wait for it; safe to call twice."""
        proc, self.proc = self.proc, None
        if proc is None:
            return
        if proc.poll() is None:
            proc.terminate()
            try:
                proc.wait(timeout)
            except subprocess.TimeoutExpired:
                proc.kill()
                proc.wait()
        if proc.stdout is not None:
            proc.stdout.close()


def _window(zmq_url: str, web_url: str) -> Any:
    """A meshcat ``ViewerWindow`` on an already running server (without meshcat's banner and URL round trip)."""
    import zmq
    from meshcat.visualizer import ViewerWindow

    window = ViewerWindow.__new__(ViewerWindow)
    window.server_proc = None
    window.zmq_url, window.web_url = zmq_url, web_url
    window.connect_zmq()
    window.zmq_socket.setsockopt(zmq.RCVTIMEO, REQUEST_TIMEOUT_MS)
    window.zmq_socket.setsockopt(zmq.LINGER, 0)
    return window


class _Stop(Exception):
    """Raised by the SIGTERM/SIGHUP handler to leave :func:`play_live` through its clean-up path."""


@contextlib.contextmanager
def _signals_stop() -> Iterator[None]:
    def handler(signum: int, frame: object) -> None:
        raise _Stop(signal.Signals(signum).name)

    old = {s: signal.signal(s, handler) for s in (signal.SIGTERM, signal.SIGHUP)}
    try:
        yield
    finally:
        for s, h in old.items():
            signal.signal(s, h)


def play_live(runs: Sequence[Playback], *, speed: float = 1.0, hold: float | None = None, fps: float = 20.0,
              on_ready: Callable[[str, int, SceneSummary], None] | None = None) -> dict[str, Any]:
    """Start a meshcat server, draw ``runs`` with their animation, call ``on_ready(url, server_pid, summary)``,
    then serve until Ctrl-C / SIGTERM / SIGHUP, or for ``hold`` seconds when given. The server is stopped on every
    way out. A browser opening the URL (at any time) gets the scene and plays the animation.

    Returns {url, server_pid, duration, frames, stopped_by}.
    """
    import meshcat
    import zmq

    server = MeshcatServer()
    window: Any = None
    result: dict[str, Any] = {"url": None, "server_pid": None, "duration": None, "frames": None,
                              "stopped_by": "hold"}
    with _signals_stop():
        try:
            zmq_url, web_url = server.start()
            result["url"], result["server_pid"] = web_url, server.pid
            window = _window(zmq_url, web_url)
            try:
                summary = draw_runs(meshcat.Visualizer(window=window), runs, fps=fps, speed=speed)
            except zmq.ZMQError as exc:
                raise WbqpError(f"the meshcat server stopped answering ({exc})") from None
            result["duration"], result["frames"] = summary.duration, summary.frames
            if on_ready is not None:
                on_ready(web_url, int(server.pid or 0), summary)
            end = None if hold is None else time.monotonic() + hold
            while end is None or time.monotonic() < end:
                time.sleep(0.1 if end is None else max(0.0, min(0.1, end - time.monotonic())))
                if server.proc is not None and server.proc.poll() is not None:
                    raise WbqpError(f"the meshcat server exited (status {server.proc.returncode})")
        except _Stop as exc:
            result["stopped_by"] = str(exc)
        finally:
            server.stop()
            if window is not None:
                window.zmq_socket.close(0)
    return result
