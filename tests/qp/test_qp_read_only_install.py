"""The QP's compiled kernels from a read-only install (issue 25): a copy of the package with no write permission
anywhere in it, a fresh per-user cache. The tick runs, the kernels are cached in the user's folder, nothing is
written beside the sources, and a second process loads them and gives the same command."""

from __future__ import annotations

import os
import shutil
import stat
import subprocess
import sys
from pathlib import Path

import wbqp

PACKAGE = Path(wbqp.__file__).resolve().parent

PROBE = """
import numpy as np
import wbqp, wbqp.jit as jit
from wbqp.control.interface import ResolverInput
from wbqp.control.qp import default_config_path, qp_from_mapping
from wbqp.robots import load_robot
import yaml
robot = load_robot("youbot")
res = qp_from_mapping(yaml.safe_load(default_config_path("youbot").read_text()), robot)
q = robot.neutral()
q[3:] = [2.95, 1.0, -1.6, 2.2, 2.95]
res.reset(q)
x, R = robot.frame_pose(q)
angles = robot.scanner.angles()
inp = ResolverInput(0.0, 0.01, q, np.zeros(robot.nv), np.array([0.1, 0.05, 0.0, 0, 0, 0]), x, R,
                    scan_angles=angles, scan_ranges=np.full(angles.shape[0], 0.8), scan_time=0.0)
out = res.solve(inp)
print(wbqp.__file__)
print(jit.ENABLED, jit.CACHED, int(out.status), " ".join(f"{v:.9f}" for v in out.qd))
"""


def _tree_files(root: Path) -> set[Path]:
    """The files under root but Python's own bytecode (which Python skips writing on a read-only tree; a root user,
    as CI runs, is not stopped by the permissions, so it appears there)."""
    return {p for p in root.rglob("*") if p.is_file() and "__pycache__" not in p.parts}


def test_a_read_only_install_runs_the_qp_tick_and_caches_per_user(tmp_path):
    site = tmp_path / "site"
    shutil.copytree(PACKAGE, site / "wbqp", ignore=shutil.ignore_patterns("__pycache__"))
    before = _tree_files(site)
    for p in [site, *site.rglob("*")]:
        mode = p.stat().st_mode
        p.chmod(mode & ~(stat.S_IWUSR | stat.S_IWGRP | stat.S_IWOTH))
    cache = tmp_path / "cache"
    env = {k: v for k, v in os.environ.items() if k not in ("NUMBA_CACHE_DIR", "PYTHONDONTWRITEBYTECODE")}
    env.update(PYTHONPATH=str(site), XDG_CACHE_HOME=str(cache))  # Python itself tries to write bytecode there
    try:
        runs = [subprocess.run([sys.executable, "-c", PROBE], check=False, env=env, capture_output=True, text=True, timeout=900,
                               cwd=tmp_path) for _ in range(2)]
        for r in runs:
            assert r.returncode == 0, r.stderr[-2000:]
        first, second = (r.stdout.split("\n") for r in runs)
        assert first[0].startswith(str(site))  # the read-only copy ran, not the working tree
        enabled, cached, status, *qd = first[1].split()
        assert (enabled, cached) == ("True", "True")
        assert int(status) in (0, 1) and any(abs(float(v)) > 1e-6 for v in qd)
        assert second[1] == first[1]  # loaded from the cache: the same command
        assert list((cache / "wbqp" / "numba").rglob("*.nbi"))
        assert _tree_files(site) == before  # nothing written beside the sources
        assert not [p for p in site.rglob("*") if p.suffix in (".nbi", ".nbc")]  # numba's index and code: none
    finally:
        for p in [site, *site.rglob("*")]:
            p.chmod(p.stat().st_mode | stat.S_IWUSR)
