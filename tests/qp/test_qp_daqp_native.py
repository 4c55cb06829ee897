"""DAQP's C functions called from the compiled kernel (wbqp.control.qp.daqp_native) against daqp.Model: the same
answers to 1e-9 on the shipped configurations' problems and on warm sequences, where the native model is used, its
fallbacks (a layout that does not read back, a failed setup, arrays that are not C-contiguous)."""

from __future__ import annotations

import copy
import ctypes
import os
import subprocess
import sys
from importlib import metadata

import numpy as np
import pytest

from wbqp import jit
from wbqp.control.qp import daqp_native, qp_from_mapping
from wbqp.control.qp.backends import DaqpDirect
from wbqp.control.qp.problem import QPData


def test_the_native_model_is_used_exactly_where_its_layout_is_verified():
    want = jit.ENABLED and sys.maxsize > 2 ** 32 and metadata.version("daqp") in daqp_native.VERIFIED
    assert daqp_native.AVAILABLE == want
    backend = DaqpDirect()
    assert backend.native == want
    assert DaqpDirect(native=False).native is False
    rng = np.random.default_rng(0)
    backend.solve(_qp(rng, 4, 3))
    (model,) = backend._models.values()
    assert isinstance(model, daqp_native.NativeModel if want else daqp_native.WrapperModel)


def _qp(rng, n, m, stacked=True):
    W = rng.normal(size=(n, n))
    lower, upper = np.full(n + m, -np.inf), np.full(n + m, np.inf)
    upper[:n] = 0.5 + rng.random(n)
    lower[:n] = -upper[:n]
    upper[n:] = 0.2 * rng.random(m)
    return QPData(W.T @ W + 0.1 * np.eye(n), 3.0 * rng.normal(size=n), lower[:n], upper[:n], rng.normal(size=(m, n)),
                  lower[n:], upper[n:], stacked=(lower, upper) if stacked else None)


needs_native = pytest.mark.skipif(not daqp_native.AVAILABLE, reason="the native DAQP model is not available here")


@needs_native
def test_native_and_wrapper_agree_on_the_shipped_configurations(robots, make_input, state_config):
    """300 ticks per robot of its shipped QP configuration, each tick's level-1 problem solved warm by a native and a
    wrapper backend (one each, kept over the ticks as the resolver keeps its own): x and the multipliers to 1e-9, the
    same success."""
    for name, robot in robots.items():
        res = qp_from_mapping(state_config(name), robot)
        native, wrapper = DaqpDirect(), DaqpDirect(native=False)
        rng = np.random.default_rng(11)
        worst, failed = 0.0, 0
        for _ in range(300):
            inp = make_input(robot, rng)
            res.reset(inp.q)
            qp = res.build(inp).qp  # the resolver's buffers: the warm path from the second tick
            a, b = native.solve(qp), wrapper.solve(qp)
            assert a.ok == b.ok
            failed += not a.ok
            if a.ok:
                worst = max(worst, float(np.abs(a.x - b.x).max()))
                np.testing.assert_allclose(native.multipliers, wrapper.multipliers, rtol=0, atol=1e-9)
        assert worst <= 1e-9, (name, worst)
        assert failed < 30
        assert native._warm, name  # the warm path was taken


@needs_native
def test_the_kernel_follows_every_array_a_warm_tick_changes():
    """A warm sequence in which H, f, A and both limits change in place and the real rows come and go (padding
    0 x <= inf): the native backend, the wrapper backend and a cold wrapper solve agree to 1e-9 every round, with the
    multipliers."""
    rng = np.random.default_rng(3)
    n, m = 7, 6
    qp = _qp(rng, n, m)
    native, wrapper = DaqpDirect(), DaqpDirect(native=False)
    for k in range(40):
        W = rng.normal(size=(n, n))
        qp.H[...] = W.T @ W + 0.1 * np.eye(n)
        qp.C[...] = rng.normal(size=qp.C.shape)
        qp.f[:] = 3.0 * rng.normal(size=n)
        qp.ub[:] = 0.5 + rng.random(n)
        qp.lb[:] = -qp.ub
        qp.cu[:] = 0.2 * rng.random(m)
        real = int(rng.integers(0, m + 1))
        qp.C[real:] = 0.0
        qp.cu[real:] = np.inf
        a, b, c = native.solve(qp), wrapper.solve(qp), DaqpDirect(native=False).solve(qp)
        assert a.ok and b.ok and c.ok
        np.testing.assert_allclose(a.x, b.x, rtol=0, atol=1e-9)
        np.testing.assert_allclose(a.x, c.x, rtol=0, atol=1e-9)
        np.testing.assert_allclose(native.multipliers, wrapper.multipliers, rtol=0, atol=1e-9)
    assert id(qp) in native._warm


@needs_native
def test_the_solution_is_the_callers_and_the_multipliers_a_copy():
    """x of a solve is not the model's buffer (the next solve does not change it), nor are the multipliers read."""
    rng = np.random.default_rng(8)
    qp = _qp(rng, 5, 4)
    backend = DaqpDirect()
    first = backend.solve(qp)
    kept, lam = first.x.copy(), backend.multipliers
    lam_kept = lam.copy()
    qp.f[:] = -qp.f
    second = backend.solve(qp)
    np.testing.assert_array_equal(first.x, kept)
    np.testing.assert_array_equal(lam, lam_kept)
    assert np.abs(second.x - first.x).max() > 1e-3


@needs_native
def test_arrays_that_are_not_c_contiguous_float64_are_copied_for_the_call():
    """H and A in Fortran order, f strided, then float32, read-only and big-endian arrays: the kernel's signature
    refuses them (numba's TypeError: nothing called, no other specialisation compiled) and the model passes
    C-contiguous float64 copies; the answers equal the wrapper's, cold and warm (a float32 array handed to DAQP as
    doubles gave NaN or a wrong x with ok)."""
    rng = np.random.default_rng(21)
    n, m = 6, 5
    native, wrapper = DaqpDirect(), DaqpDirect(native=False)
    for _ in range(5):
        base = _qp(rng, n, m, stacked=False)
        f2 = np.zeros(2 * n)
        f2[::2] = base.f
        qp = QPData(np.asfortranarray(base.H), f2[::2], base.lb, base.ub, np.asfortranarray(base.C), base.cl,
                    base.cu)
        a, b = native.solve(qp), wrapper.solve(qp)
        assert a.ok and b.ok
        np.testing.assert_allclose(a.x, b.x, rtol=0, atol=1e-9)
    base = _qp(rng, n, m, stacked=False)
    readonly = base.C.copy()
    readonly.flags.writeable = False
    for name, change in (("H float32", {"H": base.H.astype(np.float32)}), ("C float32", {"C": base.C.astype(np.float32)}),
                         ("f float32", {"f": base.f.astype(np.float32)}), ("C read-only", {"C": readonly}),
                         ("H big-endian", {"H": base.H.astype(">f8")})):
        args = {"H": base.H, "f": base.f, "lb": base.lb, "ub": base.ub, "C": base.C, "cl": base.cl, "cu": base.cu}
        args.update(change)
        qp = QPData(**args)
        native, wrapper = DaqpDirect(), DaqpDirect(native=False)
        for _ in range(3):
            a, b = native.solve(qp), wrapper.solve(qp)
            assert a.ok and b.ok, name
            np.testing.assert_allclose(a.x, b.x, rtol=0, atol=1e-9, err_msg=name)
    model = daqp_native.NativeModel()
    qp = _qp(rng, n, m)
    bl, bu = qp.stacked
    assert model.setup(qp.H, qp.f, qp.C, bu, bl, np.zeros(n + m, dtype=np.int32), 1e-10)
    with pytest.raises(TypeError):
        model._kernel(0, model._work, model._qp, model._res, np.asfortranarray(qp.H), qp.f, qp.C, bu, bl)
    assert len(model._kernel.signatures) == 1
    assert model.update_solve(0, np.asfortranarray(qp.H), qp.f, qp.C, bu, bl) >= 0
    assert model.update_solve(daqp_native.RINV, qp.H[:-1, :-1].copy(), qp.f, qp.C, bu, bl) == daqp_native.BAD_SHAPE


@pytest.mark.parametrize("native", [True, False], ids=["native", "wrapper"])
def test_a_warm_problem_whose_bounds_cross_is_a_failed_solve(native):
    """A warm problem whose bounds then cross (lb > ub): DAQP's update fails, and the solve is a failure as a cold
    solve of it is (the update's flag was not read: ok with the last x, 2.25 outside the bound); the model is
    dropped and the next good problem is solved."""
    if native and not daqp_native.AVAILABLE:
        pytest.skip("the native DAQP model is not available here")
    rng = np.random.default_rng(12)
    qp = _qp(rng, 4, 3)
    backend = DaqpDirect(native=native)
    assert backend.solve(qp).ok and backend.solve(qp).ok
    assert id(qp) in backend._warm
    qp.lb[0] = qp.ub[0] + 1.0
    assert not backend.solve(qp).ok
    assert not DaqpDirect(native=native).solve(qp).ok
    assert not backend._models and not backend._warm
    qp.lb[0] = -qp.ub[0]
    a, b = backend.solve(qp), DaqpDirect(native=False).solve(qp)
    assert a.ok and b.ok
    np.testing.assert_allclose(a.x, b.x, rtol=0, atol=1e-9)


@needs_native
def test_an_infeasible_solve_fails_as_the_wrapper_and_drops_the_model():
    """Rows that contradict each other (sum x <= -1 and sum x >= 1), found in the solve, not at the update: the native
    backend fails as the wrapper does, and forgets the model and its warm entry (the exit flag read at its offset)."""
    for stacked in (True, False):
        rng = np.random.default_rng(1)
        n, m = 4, 3
        qp = _qp(rng, n, m, stacked=stacked)
        qp.H[...] = np.eye(n)
        qp.C[...] = 1.0
        qp.cu[:] = 1.0
        native, wrapper = DaqpDirect(), DaqpDirect(native=False)
        for _ in range(2):
            assert native.solve(qp).ok and wrapper.solve(qp).ok
        qp.C[1] = -qp.C[0]
        qp.cu[0] = qp.cu[1] = -1.0
        a, b = native.solve(qp), wrapper.solve(qp)
        assert not a.ok and not b.ok
        assert not native._models and not native._warm


@needs_native
def test_the_native_model_solves_with_the_backends_primal_tolerance():
    rng = np.random.default_rng(9)
    for tol in (1e-10, 1e-7):
        backend = DaqpDirect(primal_tol=tol)
        assert backend.solve(_qp(rng, 4, 3)).ok
        (model,) = backend._models.values()
        assert ctypes.c_double.from_address(int(model._work[daqp_native._W_SETTINGS])).value == tol


@needs_native
def test_the_warm_start_is_daqp_models_iteration_for_iteration():
    """A native model and a daqp.Model on the same sequence (f changing, everything named): the same iteration count
    every solve (the working set carried over: the sense DAQP keeps) and x to 1e-12."""
    import daqp

    rng = np.random.default_rng(5)
    n, m = 6, 8
    H, f, A = np.eye(n), rng.normal(size=n), rng.normal(size=(m, n))
    bu, bl = np.full(n + m, 0.3), np.full(n + m, -0.3)
    sense = np.zeros(n + m, dtype=np.int32)
    native, wrapper = daqp_native.NativeModel(), daqp_native.WrapperModel()
    assert native.setup(H, f, A, bu, bl, sense, 1e-10)
    ref = daqp.Model()
    ref.setup(H.copy(), f.copy(), A.copy(), bu.copy(), bl.copy(), sense.copy())
    s = ref.settings
    s["primal_tol"] = 1e-10
    ref.settings = s
    assert wrapper.setup(H.copy(), f.copy(), A.copy(), bu.copy(), bl.copy(), sense.copy(), 1e-10)
    iterations = []
    for k in range(12):
        mask = 0 if k == 0 else daqp_native.RINV | daqp_native.M | daqp_native.V | daqp_native.D
        if k:
            f[:] = rng.normal(size=n)
            ref.update(H=H, f=f.copy(), A=A, bupper=bu, blower=bl)
        assert native.update_solve(mask, H, f, A, bu, bl) > 0
        assert wrapper.update_solve(mask, H, f.copy(), A, bu, bl) > 0
        x, _, _, info = ref.solve()
        assert native.iterations == info["iterations"] == wrapper.iterations, k
        iterations.append(native.iterations)
        np.testing.assert_allclose(native.x, x, rtol=0, atol=1e-12)
    assert max(iterations) > 1  # the active set changes: the warm start is exercised


@pytest.mark.parametrize("native", [True, False], ids=["native", "wrapper"])
def test_a_failed_setup_is_a_failed_solve_and_the_next_problem_is_solved(native):
    """H not positive definite: DAQP's setup fails; the backend reports a failure (no exception, no model kept)
    and solves the next problem of the same shape."""
    rng = np.random.default_rng(2)
    bad = _qp(rng, 4, 3)
    bad.H[...] = -np.eye(4)
    backend = DaqpDirect(native=native)
    sol = backend.solve(bad)
    assert not sol.ok and sol.x.shape == (4,)
    assert not backend._models
    good = _qp(rng, 4, 3)
    a, b = backend.solve(good), DaqpDirect(native=False).solve(good)
    assert a.ok and b.ok
    np.testing.assert_allclose(a.x, b.x, rtol=0, atol=1e-9)


@needs_native
def test_a_workspace_that_does_not_read_back_turns_the_backend_to_the_wrapper(monkeypatch):
    """The settings read back other than laid out (here: the iteration limit expected changed): the native setup
    refuses, the backend takes daqp.Model from then on and answers as it."""
    monkeypatch.setattr(daqp_native, "_DEFAULT_ITER_LIMIT", 7)
    rng = np.random.default_rng(4)
    qp = _qp(rng, 5, 3)
    backend = DaqpDirect()
    assert backend.native
    got = backend.solve(copy.deepcopy(qp))
    assert not backend.native
    (model,) = backend._models.values()
    assert isinstance(model, daqp_native.WrapperModel)
    want = DaqpDirect(native=False).solve(qp)
    np.testing.assert_allclose(got.x, want.x, rtol=0, atol=1e-9)
    with pytest.raises(daqp_native.LayoutMismatch):
        bl, bu = qp.stacked
        daqp_native.NativeModel().setup(qp.H, qp.f, qp.C, bu, bl, np.zeros(8, dtype=np.int32), 1e-10)


@needs_native
def test_models_free_their_workspace_once_and_the_interpreter_exits_cleanly():
    """A model's DAQP allocations are freed when it is dropped or at exit, before the modules are torn down (a
    __del__ freeing them then met a half torn-down interpreter: "Exception ignored ... ImportError"); freeing twice
    does nothing."""
    rng = np.random.default_rng(6)
    qp = _qp(rng, 5, 3)
    bl, bu = qp.stacked
    model = daqp_native.NativeModel()
    assert model.setup(qp.H, qp.f, qp.C, bu, bl, np.zeros(8, dtype=np.int32), 1e-10)
    assert model._work.any()
    model._free()
    assert not model._work.any()
    model._free()
    del model
    code = ("import numpy as np\nfrom wbqp.control.qp.backends import DaqpDirect\nfrom wbqp.control.qp.problem import "
            "QPData\nb = DaqpDirect()\nfor n in (3, 4, 5):\n    H = np.eye(n)\n    lo, hi = np.full(2 * n, -1.0), "
            "np.full(2 * n, 1.0)\n    q = QPData(H, np.ones(n), lo[:n], hi[:n], np.ones((n, n)), lo[n:], hi[n:], "
            "stacked=(lo, hi))\n    assert b.solve(q).ok\nprint(type(next(iter(b._models.values()))).__name__)\n"
            "import wbqp.control.qp.resolver\nclass Holder:\n    backend = b\n")  # torn down late: a class
    out = subprocess.run([sys.executable, "-c", code], check=False, capture_output=True, text=True, timeout=300)
    assert out.returncode == 0, out.stderr
    assert out.stdout.strip() == "NativeModel"
    assert "Exception ignored" not in out.stderr and "Traceback" not in out.stderr, out.stderr


@needs_native
def test_a_solve_after_the_finalizers_at_exit_fails_instead_of_crashing():
    """An atexit handler registered before wbqp's import runs after weakref's finalizers, which freed the DAQP
    workspaces: its solve is a failure (the kernel sees the freed workspace), not a NULL dereference (rc 139)."""
    code = ("import atexit\nstate = {}\ndef last():\n    print('late', state['b'].solve(state['q']).ok, flush=True)\n"
            "atexit.register(last)\nimport numpy as np\nfrom wbqp.control.qp.backends import DaqpDirect\n"
            "from wbqp.control.qp.problem import QPData\nn = 4\nlo, hi = np.full(2 * n, -1.0), np.full(2 * n, 1.0)\n"
            "q = QPData(np.eye(n), np.ones(n), lo[:n], hi[:n], np.ones((n, n)), lo[n:], hi[n:], stacked=(lo, hi))\n"
            "b = DaqpDirect()\nprint('first', b.solve(q).ok, flush=True)\nstate.update(b=b, q=q)\n")
    out = subprocess.run([sys.executable, "-c", code], check=False, capture_output=True, text=True, timeout=300)
    assert out.returncode == 0, (out.returncode, out.stderr)
    assert out.stdout.split() == ["first", "True", "late", "False"]


@needs_native
def test_the_kernel_is_loaded_from_the_cache_by_the_next_process(tmp_path):
    """DAQP's functions are named by symbol, not by address (a ctypes function in a kernel cannot be cached): a
    second process with the same cache folder loads the kernel instead of compiling it, and it solves."""
    code = ("import numpy as np\nfrom wbqp.control.qp import daqp_native as d\nfrom wbqp.control.qp.backends import "
            "DaqpDirect\nfrom wbqp.control.qp.problem import QPData\nn = 4\nlo, hi = np.full(2 * n, -1.0), "
            "np.full(2 * n, 1.0)\nq = QPData(np.eye(n), np.ones(n), lo[:n], hi[:n], np.ones((n, n)), lo[n:], hi[n:], "
            "stacked=(lo, hi))\nsol = DaqpDirect().solve(q)\nassert sol.ok and np.allclose(sol.x, -0.25)\n"
            "k = d._kernel()\nprint(len(k.stats.cache_hits), len(k.stats.cache_misses))\n")
    env = {**os.environ, "NUMBA_CACHE_DIR": str(tmp_path)}
    got = []
    for _ in range(2):
        out = subprocess.run([sys.executable, "-c", code], check=False, capture_output=True, text=True, timeout=300, env=env)
        assert out.returncode == 0, out.stderr
        got.append(out.stdout.split())
    assert got == [["0", "1"], ["1", "0"]]
