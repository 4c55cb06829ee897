"""Optional just-in-time compilation of pure-array kernels (numba ``njit``), one source for both paths.

A kernel is a plain Python function over numpy arrays and scalars, written with loops the way numba compiles them
well, and declared with :func:`kernel`::

    @kernel
    def total(a: np.ndarray) -> float:
        s = 0.0
        for i in range(a.shape[0]):
            s += a[i]
        return s

With the JIT on, the module name ``total`` is numba's dispatcher (compiled on its first call for the argument
types it meets, then loaded from the on-disk cache in later processes); :func:`reference` gives the same function
run by the Python interpreter, with every kernel it calls also the Python one: the reference the tests compare the
compiled code with. Without the JIT the decorator returns the function itself, so the reference runs.

The JIT is off when the environment variable ``WBQP_JIT`` is ``0`` (read once, at import), or when numba cannot be
imported. Compiled code is cached in a per-user folder, never beside the sources (a read-only install works):
``$NUMBA_CACHE_DIR`` when the user set it, else ``$XDG_CACHE_HOME/wbqp/numba`` or ``~/.cache/wbqp/numba``; the
variable is set before numba is imported. When that folder cannot be written, kernels are compiled in every
process and not cached.
"""

from __future__ import annotations

import os
import tempfile
import types
from collections.abc import Callable
from pathlib import Path
from typing import Any, TypeVar

F = TypeVar("F", bound=Callable[..., Any])

#: environment variable that switches the JIT off when set to ``0``
ENV = "WBQP_JIT"


def cache_folder() -> Path:
    """The folder numba caches compiled kernels in (module docstring); not created here."""
    if os.environ.get("NUMBA_CACHE_DIR"):
        return Path(os.environ["NUMBA_CACHE_DIR"])
    base = os.environ.get("XDG_CACHE_HOME") or str(Path.home() / ".cache")
    return Path(base) / "wbqp" / "numba"


def _writable(folder: Path) -> bool:
    """True when ``folder`` exists or can be created, and a file can be written in it."""
    try:
        folder.mkdir(parents=True, exist_ok=True)
        fd, probe = tempfile.mkstemp(prefix=".write_check.", dir=folder)
    except OSError:
        return False
    os.close(fd)
    os.unlink(probe)
    return True


def _load_numba() -> tuple[Any, bool]:
    """(the numba module or None, whether compiled kernels are cached on disk)."""
    if os.environ.get(ENV, "1").strip() == "0":
        return None, False
    folder = cache_folder()
    cache = _writable(folder)
    if cache:
        os.environ.setdefault("NUMBA_CACHE_DIR", str(folder))
    try:
        import numba
    except ImportError:
        return None, False
    if cache and not numba.config.CACHE_DIR:  # numba was imported before this module: point it at the folder
        numba.config.CACHE_DIR = str(folder)
    return numba, cache


_NUMBA, CACHED = _load_numba()

#: True when kernels are compiled (numba importable and ``WBQP_JIT`` not ``0``)
ENABLED = _NUMBA is not None

#: compiled kernel -> its Python function
_PYTHON: dict[Any, Callable[..., Any]] = {}
#: compiled kernel -> the Python reference built by :func:`reference`
_REFERENCES: dict[Any, Callable[..., Any]] = {}


def kernel(fn: F) -> F:
    """Compile ``fn`` with numba ``njit`` (lazily, on its first call) when the JIT is on; else return ``fn``.

    The compiled kernel keeps the GIL: most run for a microsecond or less inside the control tick, where releasing
    and taking it back costs more than the kernel (measured: 0.06-0.11 us a call, 12-20 % of the smallest kernels'
    call), and nothing in wbqp runs kernels on two threads at once."""
    if _NUMBA is None:
        return fn
    compiled = _NUMBA.njit(cache=CACHED)(fn)
    _PYTHON[compiled] = fn
    return compiled


def native(fn: F, signature: str) -> F | None:
    """Compile ``fn`` for the one numba ``signature`` (its string form), now, cached like a :func:`kernel`: for a
    kernel that calls C functions (numba's ``ExternalFunction``) and so has no Python reference. A call with other
    argument types raises TypeError. None when the JIT is off (the caller then takes its other path)."""
    if _NUMBA is None:
        return None
    return _NUMBA.njit(signature, cache=CACHED)(fn)


def reference(k: F) -> F:
    """The Python reference of kernel ``k``: its own source run by the interpreter, calling the Python reference of
    every kernel it names (``k`` itself when the JIT is off)."""
    if k not in _PYTHON:
        return k
    got = _REFERENCES.get(k)
    if got is None:
        fn = _PYTHON[k]
        scope = dict(fn.__globals__)
        got = types.FunctionType(fn.__code__, scope, fn.__name__, fn.__defaults__, fn.__closure__)
        _REFERENCES[k] = got
        for name, value in list(scope.items()):
            if _is_kernel(value):
                scope[name] = reference(value)
    return got  # type: ignore[return-value]


def _is_kernel(value: object) -> bool:
    try:
        return value in _PYTHON
    except TypeError:  # unhashable module globals (lists, dicts)
        return False


def describe() -> str:
    """One line: whether kernels are compiled and where they are cached (printed by the benchmarks)."""
    if _NUMBA is None:
        why = f"{ENV}=0" if os.environ.get(ENV, "1").strip() == "0" else "numba not importable"
        return f"JIT off ({why}): Python reference kernels"
    where = os.environ.get("NUMBA_CACHE_DIR", "") if CACHED else "not cached (cache folder not writable)"
    return f"JIT on: numba {_NUMBA.__version__}, cache {where}"


__all__ = ["CACHED", "ENABLED", "ENV", "cache_folder", "describe", "kernel", "native", "reference"]
