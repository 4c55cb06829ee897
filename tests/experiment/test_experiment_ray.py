"""`--engine ray` (wbqp.experiment.batch.ray_engine) on a small slice of the whole-body experiment: the same bytes as the
local engine, a killed Ray worker process neither loses nor duplicates a run, and a separate `ray start --head`
cluster on 127.0.0.1 joined with `--address`.

Skipped without the extra `wbqp[ray]`; WBQP_REQUIRE_RAY=1 (CI) turns the skip into a failure. One local Ray
instance (2 CPUs) serves the in-process tests of this module; the head-node test runs its compare in a subprocess.
"""

from __future__ import annotations

import os
import shutil
import signal
import socket
import subprocess
import sys
import tempfile
import threading
import time
from collections.abc import Iterator
from pathlib import Path

import pytest

from wbqp.cli import main
from wbqp.control.runfile import load_run
from wbqp.experiment.batch.ray_engine import ray_session
from wbqp.experiment.compare import CompareOptions, CompareResult, compare

os.environ.setdefault("RAY_ENABLE_WINDOWS_OR_OSX_CLUSTER", "0")  # Ray on 127.0.0.1, not the machine's address
try:
    import ray
except ImportError:
    ray = None

pytestmark = pytest.mark.skipif(ray is None and os.environ.get("WBQP_REQUIRE_RAY") != "1",
                                reason="needs the extra wbqp[ray] (WBQP_REQUIRE_RAY=1 makes this a failure)")

ROOT = Path(__file__).resolve().parents[2]
WHOLE_BODY = ROOT / "experiments" / "youbot_whole_body.yaml"
SLICE = CompareOptions(trials=2, controllers=("baseline", "qp"), primitives=("parabola",), goals=(1,),
                       figures=False, progress=False)
BIN = Path(sys.executable).parent


def _require_ray() -> None:
    if ray is None:
        pytest.fail("WBQP_REQUIRE_RAY=1 but ray is not installed (pip install 'wbqp[ray]')")


@pytest.fixture(scope="module")
def local_reference(tmp_path_factory: pytest.TempPathFactory) -> CompareResult:
    """The slice on the local engine (1 process): the bytes every Ray run must reproduce."""
    return compare(WHOLE_BODY, tmp_path_factory.mktemp("local"), SLICE)


@pytest.fixture(scope="module")
def ray_instance() -> Iterator[None]:
    """wbqp's local Ray instance of 2 CPUs, shared by the module's in-process tests (compare reuses it)."""
    _require_ray()
    with ray_session(None, 2):
        assert {n["NodeManagerAddress"] for n in ray.nodes()} == {"127.0.0.1"}
        yield
    assert not ray.is_initialized()


def _same_outputs(a: Path, b: Path) -> None:
    for name in ("summary.csv", "runs.csv"):
        assert (a / name).read_bytes() == (b / name).read_bytes(), name
    assert sorted(p.name for p in (a / "runs").iterdir()) == sorted(p.name for p in (b / "runs").iterdir())


def test_ray_engine_gives_the_local_bytes_and_resumes(ray_instance: None, local_reference: CompareResult,
                                                      tmp_path: Path) -> None:
    opts = CompareOptions(**{**SLICE.__dict__, "engine": "ray", "workers": 2})
    res = compare(WHOLE_BODY, tmp_path, opts)
    assert res.stats.ran == 4
    _same_outputs(local_reference.out, tmp_path)
    meta = load_run(tmp_path / "runs" / "qp__parabola__g1__t00.npz")["meta"]
    assert meta["experiment_file"] == str(WHOLE_BODY)  # the driver's file, not the worker's copy
    assert meta["scene"] == str((ROOT / "experiments" / "scenes" / "youbot_whole_body.yaml").resolve())
    again = compare(WHOLE_BODY, tmp_path, opts)
    assert (again.stats.skipped, again.stats.ran) == (4, 0)


def _descendants(pid: int) -> list[int]:
    """Every process below ``pid`` (from /proc)."""
    parent = {}
    for entry in Path("/proc").iterdir():
        if entry.name.isdigit():
            try:
                parent[int(entry.name)] = int((entry / "stat").read_text().rsplit(")", 1)[1].split()[1])
            except (OSError, IndexError, ValueError):
                continue
    out, frontier = [], [pid]
    while frontier:
        kids = [p for p, pp in parent.items() if pp in frontier]
        out += kids
        frontier = kids
    return out


def _busy_workers() -> list[int]:
    """Ray worker processes of this test's instance that are running a job (process title ray::run_remote)."""
    busy = []
    for pid in _descendants(os.getpid()):
        try:
            title = Path(f"/proc/{pid}/cmdline").read_bytes().split(b"\0")[0]
        except OSError:
            continue
        if title.startswith(b"ray::run_remote"):
            busy.append(pid)
    return busy


def test_a_killed_worker_loses_and_duplicates_no_run(ray_instance: None, local_reference: CompareResult,
                                                     tmp_path: Path) -> None:
    result: dict[str, CompareResult] = {}
    opts = CompareOptions(**{**SLICE.__dict__, "engine": "ray", "workers": 2})
    sweep = threading.Thread(target=lambda: result.update(res=compare(WHOLE_BODY, tmp_path, opts)))
    sweep.start()
    killed = None
    deadline = time.monotonic() + 600
    while killed is None and sweep.is_alive() and time.monotonic() < deadline:
        busy = _busy_workers()
        if busy:
            # into the run, not at its first tick; short: a run of this slice takes 0.2-0.7 s since issue 25 (the
            # 0.5 s wait this had let the run end first on a quiet machine)
            time.sleep(0.03)
            if busy[0] in _busy_workers():
                os.kill(busy[0], signal.SIGKILL)
                killed = busy[0]
        time.sleep(0.01)
    sweep.join()
    assert killed is not None, "no busy Ray worker was seen to kill"
    assert result["res"].stats.ran == 4 and result["res"].stats.failed == 0
    _same_outputs(local_reference.out, tmp_path)
    assert not list((tmp_path / "runs").glob("*.failed.json"))
    assert len((tmp_path / "runs.csv").read_text().splitlines()) == 1 + 4  # header + one row per job


def _free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def test_compare_joins_a_separate_head_node(local_reference: CompareResult, tmp_path: Path) -> None:
    _require_ray()
    port = _free_port()
    temp = tempfile.mkdtemp(prefix="wbqp-ray-head-")  # short: Ray's socket paths live below it
    # every Ray process on 127.0.0.1; no token auth between these two processes: Ray keeps one token file per
    # user, which the module's other instance (another xdist worker) may rewrite meanwhile
    env = {**os.environ, "RAY_ENABLE_WINDOWS_OR_OSX_CLUSTER": "0", "RAY_AUTH_MODE": "disabled"}
    head = subprocess.Popen(
        [str(BIN / "ray"), "start", "--head", "--node-ip-address=127.0.0.1", f"--port={port}", "--num-cpus=2",
         "--include-dashboard=false", "--disable-usage-stats", f"--temp-dir={temp}", "--block"],
        stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL, start_new_session=True, env=env)
    try:
        out = tmp_path / "joined"
        cmd = [str(BIN / "wbqp"), "compare", str(WHOLE_BODY), "--out", str(out), "--trials", "2",
               "--controllers", "baseline", "--primitives", "parabola", "--goals", "1", "--no-figures", "--quiet",
               "--engine", "ray", "--address", f"127.0.0.1:{port}"]
        for _ in range(60):  # the head needs a few seconds before it accepts drivers
            proc = subprocess.run(cmd, check=False, capture_output=True, text=True, cwd=tmp_path, timeout=900, env=env)
            if proc.returncode == 0 or "no Ray cluster answers" not in proc.stderr or head.poll() is not None:
                break
            time.sleep(2)
        assert proc.returncode == 0, proc.stderr
        runs = (out / "runs.csv").read_text().splitlines()
        reference = (local_reference.out / "runs.csv").read_text().splitlines()
        assert len(runs) == 3 and runs[0] == reference[0]
        assert set(runs[1:]) <= set(reference[1:])  # the baseline's two runs, byte for byte
    finally:
        os.killpg(head.pid, signal.SIGTERM)  # ray start --block stops the processes it started
        try:
            head.wait(timeout=60)
        except subprocess.TimeoutExpired:
            os.killpg(head.pid, signal.SIGKILL)
            head.wait()
        shutil.rmtree(temp, ignore_errors=True)


def test_an_address_where_no_cluster_answers_fails_before_anything_runs(tmp_path: Path,
                                                                        capsys: pytest.CaptureFixture) -> None:
    _require_ray()
    port = _free_port()
    out = tmp_path / "never"
    assert main(["compare", str(WHOLE_BODY), "--out", str(out), "--engine", "ray", "--address",
                 f"127.0.0.1:{port}"]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and f"--address 127.0.0.1:{port}: no Ray cluster answers there" in err
    assert not out.exists()
