"""The Ray engine of the sweep (``wbqp compare --engine ray``, ``wbqp sweep --engine ray``): the same jobs as the
local pool's, as Ray tasks; needs the extra ``wbqp[ray]``.

- **Cluster**: ``address=None`` starts a local Ray instance (``ray.init(num_cpus=workers)``, on 127.0.0.1) for the
  sweep and stops it afterwards; ``address="auto"`` or ``"HOST:PORT"`` joins a running cluster (``ray start --head`` on one
  machine, ``ray start --address HOST:PORT`` on the others). An already connected driver (a test's shared
  instance, the sweep's one instance for all its grid points) is reused and left running.
- **What a worker gets**: ``build(folder, *build_args)`` with picklable arguments; the comparison passes its
  :class:`~wbqp.experiment.batch.sources.Sources` (experiment, scene, robot, controller YAMLs as data), put into Ray's
  object store once. Each worker process materializes it into a temporary folder of its own and builds the
  experiment once per configuration token (a small per-process cache), as the pool's initializer does. Workers
  need wbqp installed (the same version), nothing of the driver's working directory or file system.
- **Results stream back**: a task returns its run file (or failure record) as bytes; the driver writes it into
  ``runs/`` atomically as each task finishes, so progress, resume and the output files are those of the local
  engine. Workers write nothing the driver reads.
- **Worker death**: a task whose worker process dies is retried by Ray (``max_retries``); since only the driver
  writes, a retried task leaves neither a lost nor a duplicated run. An exception inside a run is data (a failure
  record), as in the local engine; Ray does not retry it.
"""

from __future__ import annotations

import contextlib
import importlib.util
import os
import shutil
import socket
import sys
import tempfile
from collections.abc import Callable, Iterator, Sequence
from pathlib import Path
from typing import Any

from wbqp.errors import InputError, WbqpError
from wbqp.experiment.batch.jobs import Job, JobOutcome, execute_job, failure_path, run_path
from wbqp.io import atomic_path, write_json_atomic
from wbqp.ranges import RANGES

#: Ray's switch between the machine's network address (unset, on Linux) and 127.0.0.1 ("0") for its processes
LOOPBACK_ENV = "RAY_ENABLE_WINDOWS_OR_OSX_CLUSTER"
#: seconds to wait for a cluster's address to accept a connection
PROBE_TIMEOUT = 10.0
#: tries to start a local instance (Ray gives its raylet 30 s to register, which a loaded machine can miss)
START_ATTEMPTS = 2
#: retries of a task whose worker process died (Ray's default for tasks is 3)
MAX_RETRIES = 3
#: configurations a worker process keeps built at once (a sweep moves from one grid point to the next)
CACHE_SIZE = 2
#: results collected per wait (ray.wait over the pending list is linear in its length)
WAIT_BATCH = 64

# Worker-process state: token -> (built experiment, its folder), oldest first.
_CACHE: dict[str, tuple[Any, Path]] = {}


def require_ray(address: str | None = None) -> None:
    """Fail with a one-line error, before anything runs, when Ray is not installed or ``address`` (HOST:PORT)
    does not answer (ray.init would retry for minutes)."""
    if importlib.util.find_spec("ray") is None:
        raise InputError("--engine ray needs Ray: pip install 'wbqp[ray]'")
    if address is None or address == "auto":
        return
    host, _, port = address.rpartition(":")
    if not host or not port.isdigit():
        raise InputError(f"--address: expected 'auto' or HOST:PORT, got {address!r}")
    why = RANGES["port"].violation(int(port))
    if why:
        raise InputError(f"--address {address}: {why} (the port)")
    try:
        socket.create_connection((host, int(port)), timeout=PROBE_TIMEOUT).close()
    except OSError as exc:
        raise InputError(f"--address {address}: no Ray cluster answers there ({exc.strerror or exc})") from None


@contextlib.contextmanager
def ray_session(address: str | None = None, num_cpus: int | None = None) -> Iterator[Any]:
    """A connected Ray driver for the block: reuse a connection, else start a local instance (``address`` None)
    or join ``address``; what this call started is shut down at the end.

    A local instance listens on 127.0.0.1 only: Ray's ``RAY_ENABLE_WINDOWS_OR_OSX_CLUSTER=0`` (which makes Ray use
    the loopback address instead of the machine's network address) is set when this process has not imported
    Ray yet; it does not stop a driver from joining a cluster."""
    if address is None and "ray" not in sys.modules:
        os.environ.setdefault(LOOPBACK_ENV, "0")
    import ray

    if ray.is_initialized():
        yield ray
        return
    for attempt in range(START_ATTEMPTS):
        try:
            if address is None:
                ray.init(address="local", num_cpus=num_cpus, include_dashboard=False, log_to_driver=False)
            else:
                ray.init(address=address, log_to_driver=False)
            break
        except Exception as exc:  # noqa: BLE001 - ray.init raises bare Exception when its raylet starts late
            ray.shutdown()
            if attempt + 1 == START_ATTEMPTS or address is not None:
                where = f"connect to the Ray cluster at {address!r}" if address else "start a local Ray instance"
                raise WbqpError(f"--engine ray: cannot {where} ({str(exc).splitlines()[0]})") from None
    try:
        yield ray
    finally:
        ray.shutdown()


def run_remote(shipped: tuple[Callable[..., Any], tuple], token: str, job: Job) -> tuple[JobOutcome, str, bytes]:
    """Body of one Ray task: build (or reuse) the experiment ``build(folder, *build_args)`` of ``shipped`` in this
    worker process, run ``job`` into the worker's folder and return (outcome, file name, file bytes) of its run
    file or failure record."""
    if token not in _CACHE:
        build, build_args = shipped
        while len(_CACHE) >= CACHE_SIZE:
            _, old = _CACHE.pop(next(iter(_CACHE)))
            shutil.rmtree(old, ignore_errors=True)
        _remove_orphans()
        folder = Path(tempfile.mkdtemp(prefix=f"wbqp-ray-{os.getpid()}-"))
        _CACHE[token] = (build(folder, *build_args), folder)
    exp, folder = _CACHE[token]
    runs = folder / "runs"
    runs.mkdir(exist_ok=True)
    out = execute_job(exp, job, runs, token)
    origin: dict[str, str] = getattr(exp, "origin", {})
    if not out.ok and origin:  # name the driver's files, not this worker's copies
        for local, original in origin.items():
            out.reason = out.reason.replace(local, original)
        write_json_atomic(failure_path(runs, job),
                          {"job": job.name, "reason": out.reason, "seed": job.seed, "token": token})
    produced = run_path(runs, job) if out.ok else failure_path(runs, job)
    data = produced.read_bytes()
    produced.unlink()
    return out, produced.name, data


def _remove_orphans() -> None:
    """Remove the folders of worker processes that are gone (Ray ends its workers without running their exit
    handlers, so a worker cannot clean up after itself)."""
    for folder in Path(tempfile.gettempdir()).glob("wbqp-ray-*-*"):
        pid = folder.name.split("-")[2]
        if not pid.isdigit():
            continue
        try:
            os.kill(int(pid), 0)
        except ProcessLookupError:
            shutil.rmtree(folder, ignore_errors=True)
        except PermissionError:
            continue


def run_jobs(todo: Sequence[Job], runs_dir: Path, build: Callable[..., Any], build_args: tuple, token: str,
             address: str | None, workers: int | None, on_done: Callable[[JobOutcome], None]) -> None:
    """Run ``todo`` as Ray tasks (module doc) and write each result into ``runs_dir`` as it arrives;
    ``on_done(outcome)`` after each."""
    with ray_session(address, workers) as ray:
        task = ray.remote(num_cpus=1, max_retries=MAX_RETRIES, retry_exceptions=False)(run_remote)
        shipped = ray.put((build, build_args))
        pending = {task.remote(shipped, token, job): job for job in todo}
        try:
            while pending:
                done, _ = ray.wait(list(pending), num_returns=min(WAIT_BATCH, len(pending)), timeout=1.0)
                for ref in done:
                    job = pending.pop(ref)
                    try:
                        out, name, data = ray.get(ref)
                    except ray.exceptions.RayError as exc:
                        raise WbqpError(f"--engine ray: job {job.name} could not run on the cluster "
                                        f"({type(exc).__name__}: {str(exc).splitlines()[0]})") from None
                    with atomic_path(runs_dir / name) as tmp:
                        tmp.write_bytes(data)
                    on_done(out)
        finally:  # an error or Ctrl-C: leave no task of this sweep running on a shared cluster
            for ref in pending:
                ray.cancel(ref, force=True)

