"""``wbqp play``: bad input gives clear errors; the live mode's meshcat server is gone after every way out."""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import time
import urllib.request
from pathlib import Path

import numpy as np
import pytest

from wbqp.cli import main

WBQP = [sys.executable, "-c", "import sys; from wbqp.cli import main; sys.exit(main())"]


def _play(argv: list[str], capsys) -> tuple[int, str, str]:
    try:
        rc = main(["play", *argv])
    except SystemExit as exc:  # an argparse usage error (a flag's value)
        rc = exc.code
    cap = capsys.readouterr()
    return rc, cap.out, cap.err


def test_play_html_writes_the_file(youbot_run, tmp_path, capsys):
    out = tmp_path / "out.html"
    rc, stdout, _ = _play([str(youbot_run), "--html", str(out), "--speed", "2", "--odometry", "--json"], capsys)
    assert rc == 0
    info = json.loads(stdout)
    assert info["source"] == "odometry" and info["speed"] == 2.0
    assert out.stat().st_size == info["bytes"]


def test_missing_run_file(tmp_path, capsys):
    out = tmp_path / "x.html"
    rc, _, err = _play([str(tmp_path / "nope.npz"), "--html", str(out)], capsys)
    assert rc == 2
    assert "nope.npz" in err and "does not exist" in err
    assert not out.exists()


@pytest.mark.parametrize("content", [b"", b"garbage, not a zip archive", b"PK\x03\x04truncated"])
def test_corrupted_run_file(tmp_path, capsys, content):
    bad = tmp_path / "bad.npz"
    bad.write_bytes(content)
    rc, _, err = _play([str(bad), "--html", str(tmp_path / "x.html")], capsys)
    assert rc == 2
    assert "bad.npz" in err and "cannot read" in err
    assert "Traceback" not in err


def test_truncated_npz(youbot_run, tmp_path, capsys):
    cut = tmp_path / "cut.npz"
    data = youbot_run.read_bytes()
    cut.write_bytes(data[: len(data) // 2])
    rc, _, err = _play([str(cut), "--html", str(tmp_path / "x.html")], capsys)
    assert rc == 2 and "cut.npz" in err


def _rewrite(src: Path, dst: Path, drop: tuple[str, ...] = (), **replace) -> Path:
    with np.load(src) as npz:
        data = {k: npz[k] for k in npz.files if k not in drop}
    data.update({k: np.asarray(v) for k, v in replace.items()})
    np.savez(dst, **data)
    return dst


def test_run_from_another_version(youbot_run, tmp_path, capsys):
    old = _rewrite(youbot_run, tmp_path / "old.npz", version=0)
    rc, _, err = _play([str(old), "--html", str(tmp_path / "x.html")], capsys)
    assert rc == 2 and "old.npz" in err and "version" in err
    nover = _rewrite(youbot_run, tmp_path / "nover.npz", drop=("version",))
    rc, _, err = _play([str(nover), "--html", str(tmp_path / "x.html")], capsys)
    assert rc == 2 and "version" in err


def test_run_with_missing_keys(youbot_run, tmp_path, capsys):
    lacking = _rewrite(youbot_run, tmp_path / "lacking.npz", drop=("q_true",))
    rc, _, err = _play([str(lacking), "--html", str(tmp_path / "x.html")], capsys)
    assert rc == 2 and "q_true" in err and "missing" in err
    norobot = _rewrite(youbot_run, tmp_path / "norobot.npz", meta=json.dumps({"experiment": "x"}))
    rc, _, err = _play([str(norobot), "--html", str(tmp_path / "x.html")], capsys)
    assert rc == 2 and "robot" in err


def test_bad_compare_file_and_bad_speed(youbot_run, tmp_path, capsys):
    out = tmp_path / "x.html"
    out.write_text("previous", encoding="utf-8")
    rc, _, err = _play([str(youbot_run), "--compare", str(tmp_path / "other.npz"), "--html", str(out)], capsys)
    assert rc == 2 and "other.npz" in err
    assert out.read_text(encoding="utf-8") == "previous"
    for flag, value, words in (("--speed", "0", "a number >= 0.001, got 0"), ("--speed", "inf", "a finite number, got inf"),
                               ("--speed", "nan", "a finite number"), ("--hold", "nan", "a finite number"),
                               ("--hold", "-1", "a duration [s] from 0 to 86400 (wbqp's sane range), got -1")):
        rc, _, err = _play([str(youbot_run), flag, value, "--html", str(out)], capsys)
        assert rc == 2 and err.startswith("wbqp: error: play: ") and f"argument {flag}: expected {words}" in err, err
    assert out.read_text(encoding="utf-8") == "previous"


def _start_live(run: Path, *extra: str) -> tuple[subprocess.Popen, dict]:
    proc = subprocess.Popen([*WBQP, "play", str(run), "--json", *extra], stdout=subprocess.PIPE,
                            stderr=subprocess.PIPE, text=True)
    line = proc.stdout.readline()
    if not line:
        proc.wait(10)
        pytest.fail(f"wbqp play printed nothing: {proc.stderr.read()}")
    return proc, json.loads(line)


@pytest.fixture
def live():
    """``_start_live`` for a test, and whatever the test's outcome, nothing of it left running afterwards (a failed
    wait left ``wbqp play`` and its meshcat server serving for hours)."""
    started: list[tuple[subprocess.Popen, int | None]] = []

    def start(run: Path, *extra: str) -> tuple[subprocess.Popen, dict]:
        proc, info = _start_live(run, *extra)
        started.append((proc, info.get("server_pid")))
        return proc, info

    yield start
    for proc, server in started:
        if proc.poll() is None:
            proc.kill()
            proc.wait(10)
        if server and Path(f"/proc/{server}").exists():
            try:
                os.kill(server, signal.SIGKILL)
            except ProcessLookupError:
                pass


def _gone(pid: int, timeout: float = 5.0) -> bool:
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        if not Path(f"/proc/{pid}").exists():
            return True
        time.sleep(0.05)
    return False


def test_live_server_serves_and_stops_after_hold(youbot_run, live):
    proc, info = live(youbot_run, "--hold", "1.5")
    pid = info["server_pid"]
    assert info["url"].startswith("http://127.0.0.1:")
    assert Path(f"/proc/{pid}").exists()
    with urllib.request.urlopen(info["url"], timeout=10) as resp:
        assert resp.status == 200 and b"<script" in resp.read()
    assert proc.wait(30) == 0
    assert _gone(pid)


@pytest.mark.parametrize(("sig", "rc"), [(signal.SIGINT, 130), (signal.SIGTERM, 0)])
def test_live_server_stops_on_ctrl_c_and_sigterm(youbot_run, live, sig, rc):
    proc, info = live(youbot_run)
    pid = info["server_pid"]
    assert Path(f"/proc/{pid}").exists()
    os.kill(proc.pid, sig)
    assert proc.wait(30) == rc
    assert _gone(pid)
