"""wbqp.jit: the same kernels with and without numba, the switch, the missing-numba fallback and the cache folder.

Each case runs in a fresh interpreter: the switch and the cache folder are read when wbqp.jit is first imported.
"""

from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

import numpy as np

from wbqp import jit
from wbqp.world import distance

PACKAGE = Path(jit.__file__).resolve().parent
#: the probe's matched pose (x, y, yaw rounded to mm and mrad) and whether it explains the scan
EXPECTED = ["0.1", "-0.2", "0.1", "True"]

#: a small end-to-end use of kernels: a map, its field, one lookup and a scan match; prints the JIT state
PROBE = """
import math, sys
import numpy as np
from types import SimpleNamespace
import wbqp.jit as jit
from wbqp.world.distance import DistanceField
from wbqp.world.raster import rasterise
from wbqp.scan.matcher import ScanMatcher
sec = SimpleNamespace(rect_center=np.array([[2.0, 0.0], [0.0, 2.0], [-2.0, 0.0], [0.0, -2.0]]),
                      rect_half=np.array([[0.05, 2.0], [2.0, 0.05], [0.05, 2.0], [2.0, 0.05]]),
                      rect_yaw=np.zeros(4), circ_center=np.array([[0.7, 0.6]]), circ_radius=np.array([0.1]))
field = DistanceField(rasterise(sec, 0.05))
angles = np.linspace(-2.0, 2.0, 60)
ranges = np.empty(60)
for k, a in enumerate(angles):  # the square room seen from (0.1, -0.2), yaw 0.1 (the pillar ignored: few beams)
    c, s = math.cos(a + 0.1), math.sin(a + 0.1)
    t = [(1.95 - 0.1) / c if c > 0 else (-1.95 - 0.1) / c if c < 0 else math.inf,
         (1.95 + 0.2) / s if s > 0 else (-1.95 + 0.2) / s if s < 0 else math.inf]
    ranges[k] = min(t)
m = ScanMatcher(field, 0.05, 10.0).match(ranges, angles, (0.0, 0.0, 0.0), (0.12, -0.19, 0.11))
print(jit.ENABLED, jit.CACHED, round(float(m.pose[0]), 3),
      round(float(m.pose[1]), 3), round(float(m.pose[2]), 3), m.inlier_share > 0.8)
"""


def _run(env_changes: dict[str, str | None], prelude: str = "") -> list[str]:
    env = dict(os.environ)
    for k, v in env_changes.items():
        if v is None:
            env.pop(k, None)
        else:
            env[k] = v
    out = subprocess.run([sys.executable, "-c", prelude + PROBE], env=env, capture_output=True, text=True,
                         timeout=600, check=True)
    return out.stdout.split()


def test_the_switch_off_runs_the_python_reference(tmp_path):
    words = _run({"WBQP_JIT": "0", "XDG_CACHE_HOME": str(tmp_path)})
    assert words[:2] == ["False", "False"]
    assert words[2:] == EXPECTED
    assert not (tmp_path / "wbqp").exists()  # nothing cached


def test_without_numba_the_reference_runs(tmp_path):
    words = _run({"XDG_CACHE_HOME": str(tmp_path), "NUMBA_CACHE_DIR": None}, "import sys; sys.modules['numba'] = None\n")
    assert words[:2] == ["False", "False"] and words[2:] == EXPECTED


def test_compiled_kernels_are_cached_per_user_never_beside_the_sources(tmp_path):
    before = set(PACKAGE.rglob("*.nbi"))
    words = _run({"XDG_CACHE_HOME": str(tmp_path), "NUMBA_CACHE_DIR": None})
    assert words[:2] == ["True", "True"] and words[2:] == EXPECTED
    cached = list((tmp_path / "wbqp" / "numba").rglob("*.nbi"))
    assert cached and set(PACKAGE.rglob("*.nbi")) == before == set()
    # a second process loads them (same results)
    assert _run({"XDG_CACHE_HOME": str(tmp_path), "NUMBA_CACHE_DIR": None}) == words


def test_an_unwritable_cache_folder_compiles_without_caching(tmp_path):
    blocker = tmp_path / "not_a_folder"
    blocker.write_text("a file where the cache folder would be")
    words = _run({"XDG_CACHE_HOME": str(blocker), "NUMBA_CACHE_DIR": None, "HOME": str(blocker)})
    assert words[:2] == ["True", "False"] and words[2:] == EXPECTED


def test_reference_runs_every_kernel_it_calls_in_python():
    ref = jit.reference(distance.lookup_points)
    if jit.ENABLED:
        assert ref is not distance.lookup_points and ref.__globals__["sample"] is jit.reference(distance.sample)
        assert ref.__globals__["sample"] is not distance.sample
    pts = np.array([[0.25, 0.25], [0.3, 0.1]])
    values = np.arange(16.0).reshape(4, 4)
    a, b = np.empty((2, 3)), np.empty((2, 3))
    distance.lookup_points(values, 0.0, 0.0, 1.0, 0.0, 10.0, pts, a)
    ref(values, 0.0, 0.0, 1.0, 0.0, 10.0, pts, b)
    assert np.allclose(a, b, rtol=1e-15, atol=0.0)
    assert jit.reference(len) is len  # not a kernel: itself
    assert "JIT" in jit.describe()
