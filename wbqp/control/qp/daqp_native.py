"""DAQP's C solver called from one compiled kernel, past its Python wrapper (the ``daqp-direct`` backend's models).

A warm tick of a level is two C calls: ``daqp_update_ldp`` (what H, A, f or the limits change: the factor, M, v,
d) and ``daqp_solve``. Through ``daqp.Model`` they cost 4.7-7.3 us hot where the C work is 2-3 us: the wrapper
checks and converts every array it is named, builds an info dict and copies x and the multipliers out.
:class:`NativeModel` makes the same two calls, with the same update mask the wrapper would form, from one numba
kernel (:func:`_update_solve`) on the C structs laid out here: the same x in 3.4-3.8 us (docs/qp.md).
:class:`WrapperModel` drives ``daqp.Model`` through the same methods: the fallback. The two differ in one way that
:class:`~wbqp.control.qp.backends.DaqpDirect` never meets (it names a model the arrays it holds): the native model
points DAQP at the arrays of each call, the wrapper's keeps reading those it was last named.

The layouts are DAQP 0.11.0's (``csrc/include/types.h`` and ``api.h`` of its sdist; the offsets were checked with
``offsetof``): ``DAQPProblem`` 80 bytes (n, m, ms as int32, then the pointers H f A bupper blower sense
break_points, then nh and problem_type), ``DAQPWorkspace`` 328 bytes (its sense pointer at byte 64, the settings
pointer at 224), ``DAQPResult`` 64 bytes (x and lam pointers first, exitflag at byte 32, iter at 36),
``DAQPSettings`` with primal_tol first and iter_limit at byte 44. The native model is used only when

- the imported daqp extension is the file of an installed daqp distribution whose version is in :data:`VERIFIED`
  (another version may lay its structs out otherwise): this is the guard;
- the JIT is on (the kernel calls C; it has no Python reference), on a 64-bit platform; and
- DAQP's default settings, then the set-up workspace (the problem's address, n, m, ms), read back as laid out
  (:meth:`NativeModel.setup`; else :class:`LayoutMismatch` and the backend takes the wrapper). This catches a layout
  that differs in these fields; it runs after DAQP's setup has used the structs, so it is a check, not the guard.

The workspace is allocated 1024 bytes (three times DAQP 0.11.0's). The kernel takes only C-contiguous float64
arrays of the set-up shapes (its signature; other arrays are copied for the call) and returns a failure instead of
calling DAQP on a workspace that was freed (at interpreter exit the finalizers run before late atexit handlers).
"""

from __future__ import annotations

import ctypes
import sys
import weakref
from importlib import metadata
from pathlib import Path

import numpy as np

from wbqp import jit

#: daqp versions whose struct layouts are the ones above
VERIFIED = frozenset({"0.11.0"})

#: DAQP_UPDATE_* bits of daqp's constants.h
RINV, M, V, D, SENSE = 1, 2, 4, 8, 16

_WORK_WORDS = 128  # 1024 bytes; DAQPWorkspace is 328
_W_SENSE, _W_SETTINGS = 8, 28  # int64 words of the workspace: int *sense (byte 64), DAQPSettings *settings (224)
_Q_H, _Q_F, _Q_A, _Q_BU, _Q_BL, _Q_SENSE = 2, 3, 4, 5, 6, 7  # int64 words of DAQPProblem
_R_EXITFLAG, _R_ITER = 8, 9  # int32 words of DAQPResult (bytes 32, 36)
_S_ITER_LIMIT = 44  # byte of DAQPSettings (primal_tol at 0)
_DEFAULT_PRIMAL_TOL, _DEFAULT_ITER_LIMIT = 1e-6, 10000
#: returned by the kernel, without calling DAQP, when an array's shape is not the set-up one or the workspace was
#: freed (DAQP's own exit flags are small integers)
BAD_SHAPE, FREED = -1001, -1002


def _daqp_extension_verified(path: str) -> bool:
    """Whether ``path`` (the imported daqp extension) is a file of the installed daqp distribution, whose version is
    one of :data:`VERIFIED` (not a daqp module of another build shadowing it)."""
    try:
        dist = metadata.distribution("daqp")
    except metadata.PackageNotFoundError:
        return False
    if dist.version not in VERIFIED:
        return False
    target = Path(path).resolve()
    return any(Path(dist.locate_file(f)).resolve() == target for f in dist.files or () if f.suffix in (".so", ".pyd"))


def _load_library():
    """The daqp extension as a ctypes library with the setup and free functions typed, DAQP's two C calls as
    numba external functions (resolved by name: the kernel caches), or None: the conditions of the module
    docstring, or any failure to load them."""
    if not jit.ENABLED or sys.maxsize <= 2 ** 32:
        return None
    try:
        import daqp
        import llvmlite.binding as llvm
        from numba import types

        if not _daqp_extension_verified(daqp.__file__):
            return None
        llvm.load_library_permanently(daqp.__file__)  # the kernel's calls resolve DAQP's symbols by name
        lib = ctypes.CDLL(daqp.__file__)
        p = ctypes.c_void_p
        for name, args, res in (("allocate_daqp_settings", [p], None), ("setup_daqp_main", [p, p, p, ctypes.c_int],
                                ctypes.c_int), ("free_daqp_workspace", [p], None), ("free_daqp_ldp", [p], None)):
            fn = getattr(lib, name)
            fn.argtypes, fn.restype = args, res
        return (lib, types.ExternalFunction("daqp_update_ldp", types.int32(types.int32, types.uintp, types.uintp)),
                types.ExternalFunction("daqp_solve", types.void(types.uintp, types.uintp)))
    except (ImportError, OSError, AttributeError, RuntimeError):  # no such library or symbol: the wrapper
        return None


_LOADED = _load_library()
if _LOADED is not None:
    _LIB, _daqp_update_ldp, _daqp_solve = _LOADED


def _update_solve(mask, work, qp, res, H, f, A, bu, bl):
    """daqp.Model.update(named by ``mask``) then solve, on the structs ``work``, ``qp``, ``res`` (int64 words):
    DAQP's exit flag (the update's when it fails: no solve then), or FREED / BAD_SHAPE without calling DAQP."""
    if work[_W_SETTINGS] == 0:
        return FREED
    q32 = qp.view(np.int32)
    n, m, ms = q32[0], q32[1], q32[2]
    if H.shape[0] != n or H.shape[1] != n or f.shape[0] != n or A.shape[0] != m - ms or A.shape[1] != n \
            or bu.shape[0] != m or bl.shape[0] != m:
        return BAD_SHAPE
    qp[_Q_H] = H.ctypes.data
    qp[_Q_F] = f.ctypes.data
    qp[_Q_A] = A.ctypes.data
    qp[_Q_BU] = bu.ctypes.data
    qp[_Q_BL] = bl.ctypes.data
    if mask & (RINV | M):  # as daqp.Model.update after a solve: DAQP's own sense (the last working set)
        qp[_Q_SENSE] = work[_W_SENSE]
        mask |= SENSE
    if mask:
        flag = _daqp_update_ldp(mask, work.ctypes.data, qp.ctypes.data)
        if flag < 0:  # a failed update (bounds that cross, H not positive definite): no solve on it
            return flag
    _daqp_solve(res.ctypes.data, work.ctypes.data)
    return res.view(np.int32)[_R_EXITFLAG]


#: the kernel's one signature: C-contiguous float64 arrays (numba refuses others: they are copied for the call)
_SIGNATURE = ("int32(int64, int64[::1], int64[::1], int64[::1], float64[:, ::1], float64[::1], float64[:, ::1], "
              "float64[::1], float64[::1])")
_KERNEL = None


def _kernel():
    """The compiled kernel, compiled (or loaded from the cache) on the first native model's setup."""
    global _KERNEL
    if _KERNEL is None:
        _KERNEL = jit.native(_update_solve, _SIGNATURE)
    return _KERNEL


#: True when the backend's models call DAQP's C functions from the kernel (module docstring)
AVAILABLE = _LOADED is not None


class LayoutMismatch(RuntimeError):
    """A set-up workspace does not read back as this module lays it out: the caller takes the wrapper."""


class NativeModel:
    """One QP shape's DAQP workspace, driven by :func:`_update_solve` (module docstring). ``x`` and ``lam`` are the
    buffers DAQP writes the last solve's solution and multipliers into."""

    def __init__(self):
        self._lib, self._kernel = _LIB, _kernel()
        self._work = np.zeros(_WORK_WORDS, dtype=np.int64)
        # DAQP's allocations are freed with the model, or at exit (before the modules are torn down)
        weakref.finalize(self, _free_workspace, self._lib, self._work, self._work.ctypes.data)
        self._qp = np.zeros(10, dtype=np.int64)
        self._res = np.zeros(8, dtype=np.int64)
        self.x = self.lam = np.zeros(0)

    def setup(self, H, f, A, bu, bl, sense, primal_tol: float) -> bool:
        """DAQP's setup of the QP (``sense`` int32; the others copied when not C-contiguous float64), as
        ``daqp.Model.setup``, then its primal tolerance; False when DAQP's setup fails (H not positive definite,
        bounds that cross). Raises :class:`LayoutMismatch` (nothing left allocated) when the workspace does not read
        back as laid out."""
        c = _contiguous
        H, f, A, bu, bl = c(H), c(f), c(A), c(bu), c(bl)
        n, mA = f.shape[0], A.shape[0]
        m = bu.shape[0]
        self._arrays = (H, f, A, bu, bl, sense)  # DAQP reads them during the setup
        q32 = self._qp.view(np.int32)
        q32[0], q32[1], q32[2] = n, m, m - mA
        for word, a in zip((_Q_H, _Q_F, _Q_A, _Q_BU, _Q_BL, _Q_SENSE), self._arrays):
            self._qp[word] = a.ctypes.data
        self._lib.allocate_daqp_settings(self._work.ctypes.data)
        settings = int(self._work[_W_SETTINGS])
        if not settings or ctypes.c_double.from_address(settings).value != _DEFAULT_PRIMAL_TOL \
                or ctypes.c_int.from_address(settings + _S_ITER_LIMIT).value != _DEFAULT_ITER_LIMIT:
            self._free()
            raise LayoutMismatch("DAQP's settings do not read back as laid out")
        setup_time = np.zeros(1)
        flag = self._lib.setup_daqp_main(self._qp.ctypes.data, self._work.ctypes.data, setup_time.ctypes.data, 0)
        if flag < 0:
            self._work[_W_SETTINGS] = settings  # a failed setup forgets (not frees) the settings it was given
            self._free()
            return False
        w32 = self._work.view(np.int32)
        if int(self._work[0]) != self._qp.ctypes.data or tuple(w32[2:5]) != (n, m, m - mA):
            self._free()
            raise LayoutMismatch("DAQP's workspace does not read back as laid out")
        ctypes.c_double.from_address(settings).value = primal_tol
        self.x, self.lam = np.zeros(n), np.zeros(m)
        self._res[0], self._res[1] = self.x.ctypes.data, self.lam.ctypes.data
        return True

    def update_solve(self, mask: int, H, f, A, bu, bl) -> int:
        """``daqp.Model.update`` of what ``mask`` names (RINV: H, M: A, V: f, D: both limits; 0: no update), then
        its solve: DAQP's exit flag (negative: failed; the update's when it fails). DAQP reads the arrays of this
        call, during the call only; an array that is not C-contiguous float64 is copied for it."""
        try:
            return int(self._kernel(mask, self._work, self._qp, self._res, H, f, A, bu, bl))
        except TypeError:  # not the kernel's signature
            c = _contiguous
            return int(self._kernel(mask, self._work, self._qp, self._res, c(H), c(f), c(A), c(bu), c(bl)))

    @property
    def iterations(self) -> int:
        """DAQP's iteration count of the last solve."""
        return int(self._res.view(np.int32)[_R_ITER])

    def _free(self) -> None:
        _free_workspace(self._lib, self._work, self._work.ctypes.data)


def _free_workspace(lib, work: np.ndarray, address: int) -> None:
    """Free what DAQP allocated in the workspace ``work`` at ``address`` (its arrays, the settings) and zero it;
    idempotent."""
    if work.any():
        lib.free_daqp_workspace(address)  # the settings, the solver's arrays
        lib.free_daqp_ldp(address)
        work[:] = 0


def _contiguous(a) -> np.ndarray:
    """``a`` as a C-contiguous, writable, native-order float64 array (a copy when it is not one)."""
    return np.require(a, dtype=np.float64, requirements=["C", "W", "A"])


class WrapperModel:
    """:class:`NativeModel`'s methods over ``daqp.Model`` (when the native model cannot be used). ``update_solve``
    names ``daqp.Model`` only the arrays ``mask`` names; it keeps reading the others from those it holds."""

    def __init__(self):
        import daqp

        self._model = daqp.Model()
        self.x = self.lam = np.zeros(0)
        self.iterations = 0

    def setup(self, H, f, A, bu, bl, sense, primal_tol: float) -> bool:
        c = _contiguous  # daqp.Model's memoryviews refuse read-only arrays
        flag, _ = self._model.setup(c(H), c(f), c(A), c(bu), c(bl), sense)
        if flag < 0:
            return False
        s = self._model.settings
        s["primal_tol"] = primal_tol
        self._model.settings = s
        return True

    def update_solve(self, mask: int, H, f, A, bu, bl) -> int:
        if mask:
            c = _contiguous
            flag = self._model.update(H=c(H) if mask & RINV else None, f=c(f) if mask & V else None,
                                      A=c(A) if mask & M else None, bupper=c(bu) if mask & D else None,
                                      blower=c(bl) if mask & D else None)
            if flag < 0:  # as the native model: no solve on a failed update
                return int(flag)
        self.x, _, flag, info = self._model.solve()
        self.lam, self.iterations = info["lam"], int(info["iterations"])
        return int(flag)


def new_model(native: bool = True) -> NativeModel | WrapperModel:
    """A native model when it can be used (module docstring) and ``native``, else the wrapper's."""
    return NativeModel() if native and AVAILABLE else WrapperModel()
