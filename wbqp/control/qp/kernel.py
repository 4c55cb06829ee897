"""The compiled kernel of the QP resolver's direct path, when it was built (``_kernel.c``, an optional extension).

It computes what :meth:`QPResolver._solve_direct <wbqp.control.qp.resolver.QPResolver._solve_direct>` computes in
Python around the DAQP call (the frame task's H and f, the fused velocity + position bounds, the base velocity rows,
the few-point damper rows, the clip and the active-constraint status), into the resolver's own buffers, in two C
calls per tick. The pure-Python direct path stays the reference (tests compare the two) and the fallback:

- without a C compiler at install time the extension is not built (``available()`` is False);
- ``WBQP_PURE_PYTHON=1`` in the environment turns the kernel off (read when a resolver is built);
- a configuration the kernel does not cover (other bounds than velocity then position limits, a damper with scan
  memory, densified or edge-extrapolated points, or reducing a full scan) runs in Python.
"""

from __future__ import annotations

import math
import os

import numpy as np

try:
    from wbqp.control.qp._kernel import Kernel
except ImportError:  # not built (no compiler at install time): the pure-Python direct path
    Kernel = None


def available() -> bool:
    """True when the compiled kernel is importable and not turned off by ``WBQP_PURE_PYTHON``."""
    return Kernel is not None and os.environ.get("WBQP_PURE_PYTHON", "") in ("", "0")


def make_kernel(resolver, parts: dict):
    """A Kernel over ``resolver``'s buffers for the direct-path ``parts`` (``QPResolver._direct_parts``), or None
    when the kernel is not available or the configuration is not one it covers (module docstring)."""
    if not available():
        return None
    fused = parts["bounds"]
    if fused is None or fused.cols != resolver.cols:
        return None
    damper = parts["damper"]
    if damper is not None and (damper.memory.size or damper.extrapolate > 0.0 or damper.reduce
                               or (damper.max_gap > 0.0 and damper.pieces > 1)):
        return None
    base = parts["base"]
    fp = damper.footprint if damper is not None else None
    W = np.ascontiguousarray(parts["task"].W, dtype=float)
    lo = np.ascontiguousarray(fused.lo, dtype=float)
    hi = np.ascontiguousarray(fused.hi, dtype=float)
    cols = resolver.cols
    return Kernel(
        H=resolver._H, f=resolver._f, lb=resolver._lb, ub=resolver._ub, C=resolver._C, cu=resolver._cu,
        reg=np.ascontiguousarray(resolver.reg), W=W, v_lo=lo, v_hi=hi,
        q_min=np.ascontiguousarray(fused.position.q_min, dtype=float),
        q_max=np.ascontiguousarray(fused.position.q_max, dtype=float),
        col0=cols.start or 0, diag=parts["diag"], gain=float(fused.position.gain),
        base_rows=4 if base is not None else 0,
        vx_max=float(base.vx_max) if base is not None else 0.0, vy_max=float(base.vy_max) if base is not None else 0.0,
        damper=damper is not None, kind=1 if fp is not None and fp.kind == "circle" else 0,
        hx=fp.size[0] / 2.0 if fp is not None and fp.kind == "rectangle" else 0.0,
        hy=fp.size[1] / 2.0 if fp is not None and fp.kind == "rectangle" else 0.0,
        radius=float(fp.radius) if fp is not None and fp.kind == "circle" else 0.0,
        cx=float(fp.center[0]) if fp is not None else 0.0, cy=float(fp.center[1]) if fp is not None else 0.0,
        d_s=damper.d_s if damper is not None else 0.0, d_i=damper.d_i if damper is not None else math.inf,
        xi=damper.xi if damper is not None else 0.0, max_rows=damper.max_rows if damper is not None else 0)
