"""The arm rows' broad phase and kernels (wbqp/tasks/arm_obstacle_damper.py): the spheres' bound never exceeds coal's
distance, a pair just inside d_i is kept and the rows equal those without the broad phase (every pair to coal) on
the shipped HSR scene and on scan prisms, the kernel's kinematics is pinocchio's, and each kernel equals its Python
reference."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from wbqp.control.interface import ResolverInput
from wbqp.jit import reference
from wbqp.robots import load_robot
from wbqp.tasks import ArmObstacleDamper
from wbqp.tasks import arm_obstacle_damper as aod
from wbqp.tasks.base import TickContext, variable_columns
from wbqp.world import Scene

SCENE = Path(__file__).resolve().parents[2] / "experiments" / "scenes" / "hsr_pick_place.yaml"
#: rows with and without the broad phase: the same code after the cut, on the same placements
ROWS_TOL = 1e-12


@pytest.fixture(scope="module")
def hsr():
    return load_robot("hsr")


@pytest.fixture(scope="module")
def youbot():
    return load_robot("youbot")


def _ctx(robot, q, points=None):
    x, R = robot.frame_pose(q)
    inp = ResolverInput(0.0, 0.01, q, np.zeros(robot.nv), np.zeros(6), x, R,
                        **({} if points is None else {"obstacle_points": points}))
    return TickContext(robot, inp)


def _tick(damper, robot, q, points=None):
    """(G, h, d_min, closest, support) of one tick at q, copied."""
    robot.update(q)
    G, h = damper.inequality(_ctx(robot, q, points))
    return G.copy(), h.copy(), damper.d_min, damper.closest, damper.support


def _same_rows(a, b):
    assert a[0].shape == b[0].shape and a[2:4] == b[2:4]
    np.testing.assert_allclose(a[0], b[0], atol=ROWS_TOL)
    np.testing.assert_allclose(a[1], b[1], atol=ROWS_TOL)
    assert [s[:2] for s in a[4]] == [s[:2] for s in b[4]]


def _hsr_dampers(robot, d_i=0.15):
    scene = Scene.from_yaml(SCENE)
    cols = variable_columns(robot.nv, False)
    out = []
    for broad in (True, False):
        d = ArmObstacleDamper(robot, cols, d_i=d_i, broad_phase=broad)
        d.set_scene(scene)
        out.append(d)
    return out


def _near_tables(robot, rng):
    """A random HSR configuration with its base within 1.2 m of the scene's tables (hsr_pick_place)."""
    q = robot.random_configuration(rng, base_box=0.6)
    q[:2] += (0.6, 0.0)
    return q


def test_the_sphere_bounds_never_exceed_coals_distance(hsr, youbot):
    """Per pair, the broad phase's bound (centre to primitive or prism, minus the shape's radius) is below coal's
    distance (1e-6: coal's tolerance), so the cut at d_i + BROAD_MARGIN keeps every pair coal finds within d_i."""
    rng = np.random.default_rng(3)
    free, _ = _hsr_dampers(hsr, d_i=10.0)
    out = np.zeros(1, dtype=np.int64)
    checked = 0
    for _ in range(30):
        q = _near_tables(hsr, rng)
        hsr.update(q)
        free._place(q)
        for d, pair, *_ in free.pair_distances():
            i, k = divmod(pair, len(free._obstacles))
            assert aod.scene_candidates(free._st[i:i + 1], free._r_shape[i:i + 1], free._obs[k:k + 1], d + 1e-6,
                                        out) == 1
            checked += 1
    assert checked > 300
    scan = ArmObstacleDamper(youbot, variable_columns(youbot.nv, False), source="scan", d_i=10.0, broad_phase=False)
    near = np.zeros(len(scan._shapes), dtype=np.uint8)
    checked = 0
    for _ in range(30):
        q = youbot.random_configuration(rng, base_box=0.0)
        pts = rng.uniform(-0.8, 0.8, (1, 2))
        youbot.update(q)
        scan._place(q)
        for d, i, *_ in scan.scan_distances(pts):
            assert aod.scan_near(scan._st[i:i + 1], scan._r_shape[i:i + 1], pts, scan.scan_height, d + 1e-6,
                                 near[:1]) == 1
            checked += 1
    assert checked > 100


def _bisect(f, lo, hi, target, iters=60):
    """t in [lo, hi] with f(t) = target, f increasing."""
    for _ in range(iters):
        mid = 0.5 * (lo + hi)
        lo, hi = (mid, hi) if f(mid) < target else (lo, mid)
    return 0.5 * (lo + hi)


def test_a_scene_pair_just_inside_d_i_is_kept_and_the_rows_equal_those_without_the_broad_phase(hsr):
    """Fresh dampers at each configuration: coal warm-starts a pair's query from its last one (``DistanceRequest``
    cached guesses), so two dampers with different histories differ by coal's tolerance; fresh ones call coal once
    per pair, from the same guess."""
    probe, _ = _hsr_dampers(hsr, d_i=10.0)
    broad = every = None
    rng = np.random.default_rng(7)
    just_inside = 0
    for _ in range(40):
        q = _near_tables(hsr, rng)
        hsr.update(q)
        pairs = [p for p in probe.pair_distances() if 0.2 < p[0] < 1.0]
        if not pairs:
            continue
        pair = pairs[0][1]
        direction = pairs[0][4][:2] / np.linalg.norm(pairs[0][4][:2])  # the base moves towards the obstacle

        def dist(t, q=q, pair=pair, direction=direction):
            qt = q.copy()
            qt[:2] += t * direction
            hsr.update(qt)
            return next((d for d, p, *_ in probe.pair_distances() if p == pair), np.inf)

        t = _bisect(lambda t: -dist(t), 0.0, 1.2, -(0.15 - 2e-4))
        if abs(dist(t) - (0.15 - 2e-4)) > 1e-5:
            continue  # another face of the pair came first: not a clean approach
        qt = q.copy()
        qt[:2] += t * direction
        broad, every = _hsr_dampers(hsr)
        a, b = _tick(broad, hsr, qt), _tick(every, hsr, qt)
        _same_rows(a, b)
        assert pair in [p for _, p, *_ in broad._pair_list(broad._n)]
        just_inside += 1
    assert just_inside >= 5
    for _ in range(40):  # and anywhere near the tables
        q = _near_tables(hsr, rng)
        broad, every = _hsr_dampers(hsr)
        _same_rows(_tick(broad, hsr, q), _tick(every, hsr, q))


def test_a_scan_prism_just_inside_d_i_is_kept_and_the_rows_equal_those_without_the_broad_phase(youbot):
    """Fresh dampers for each comparison (coal's cached guesses: the scene test)."""
    cols = variable_columns(youbot.nv, False)

    def fresh():
        return (ArmObstacleDamper(youbot, cols, source="scan"),
                ArmObstacleDamper(youbot, cols, source="scan", broad_phase=False))

    broad, probe = fresh()
    rng = np.random.default_rng(11)
    kept = 0
    for _ in range(30):
        q = youbot.random_configuration(rng, base_box=0.5)
        youbot.update(q)
        broad._place(q)
        i = int(rng.integers(len(broad._shapes)))
        if not 0.0 < broad._st[i, 2] < broad.scan_height:
            continue
        bearing = rng.uniform(-np.pi, np.pi)
        u = np.array([np.cos(bearing), np.sin(bearing)])

        def dist(t, q=q, i=i, u=u):
            youbot.update(q)
            got = [d for d, j, *_ in probe.scan_distances((broad._st[i, :2] + t * u)[None, :]) if j == i]
            return got[0] if got else np.inf

        t = _bisect(dist, 0.0, 1.0, broad.d_i - 2e-4)
        pt = (broad._st[i, :2] + t * u)[None, :]
        if abs(dist(t) - (broad.d_i - 2e-4)) > 1e-5:
            continue
        b1, e1 = fresh()
        a, b = _tick(b1, youbot, q, pt), _tick(e1, youbot, q, pt)
        _same_rows(a, b)
        assert a[2] <= broad.d_i - 2e-4 + 1e-5 and a[0].shape[0] > 0
        kept += 1
        pts = rng.uniform(-1.0, 1.0, (60, 2)) + q[:2]  # and a cloud around the base
        b1, e1 = fresh()
        _same_rows(_tick(b1, youbot, q, pts), _tick(e1, youbot, q, pts))
    assert kept >= 5


@pytest.mark.parametrize("name", ["youbot", "hsr", "tiago"])
def test_the_kernels_kinematics_is_pinocchios(name):
    robot = load_robot(name)
    damper = ArmObstacleDamper(robot, variable_columns(robot.nv, False), source="scan")
    assert damper._fk is not None
    rng = np.random.default_rng(1)
    for _ in range(20):
        q = robot.random_configuration(rng, base_box=5.0)
        robot.update(q)
        damper._place(q)
        sR, st = damper._sR.copy(), damper._st.copy()
        damper._place_pin()
        np.testing.assert_allclose(sR, damper._sR, atol=1e-12)
        np.testing.assert_allclose(st, damper._st, atol=1e-12)


def test_the_row_kernel_is_the_support_points_and_the_joint_jacobians(hsr):
    """support_rows' rows are n^T J_s with J_s = J_v - [s - o]x J_w of the shape's joint (pinocchio's
    LOCAL_WORLD_ALIGNED Jacobian at its origin o) on the support points of :meth:`support_points` (1e-12)."""
    damper = ArmObstacleDamper(hsr, variable_columns(hsr.nv, False), d_i=0.4, max_rows=200)
    damper.set_scene(Scene.from_yaml(SCENE))
    rng = np.random.default_rng(2)
    rows = 0
    for _ in range(30):
        q = _near_tables(hsr, rng)
        G, h, *_ = _tick(damper, hsr, q)
        expect = []
        for d, pair, p_r, p_o, n in damper._pair_list(damper._n):
            i = pair // len(damper._obstacles)
            expect.append((d, i, p_r, n))
            pts = damper.support_points(i, n)
            dk = (p_o - pts) @ n if pts.shape[0] else np.zeros(0)
            expect += [(float(dk[j]), i, pts[j], n) for j in range(pts.shape[0])
                       if dk[j] < damper.d_i and np.abs(pts[j] - p_r).max() > 1e-9]
        assert len(expect) == G.shape[0]
        for r, (dk_r, i_r, s_r, _) in enumerate(damper.support):  # the same rows; equal d_k in either order
            match = [a for a, e in enumerate(expect)
                     if e[1] == i_r and abs(e[0] - dk_r) < 1e-12 and np.abs(e[2] - s_r).max() < 1e-12]
            assert match, (r, dk_r)
            dk, i, s, n = expect.pop(match[0])
            j = damper._joint[i]
            J = hsr.joint_jacobian_cached(j)
            off = s - hsr.pin_data.oMi[j].translation
            w = np.concatenate([n, np.cross(off, n)])
            np.testing.assert_allclose(G[r], w @ J, atol=1e-12)
            assert h[r] == pytest.approx((dk - damper.d_s) * damper._gain, abs=1e-12)
            rows += 1
        assert all(b[0] >= a[0] for a, b in zip(damper.support, damper.support[1:]))  # in order of d_k
    assert rows > 50


def test_the_kernels_equal_their_python_reference(hsr, youbot):
    rng = np.random.default_rng(4)
    damper = ArmObstacleDamper(hsr, variable_columns(hsr.nv, False), d_i=0.4, max_rows=20)
    damper.set_scene(Scene.from_yaml(SCENE))
    jint, jf, sj, sf, oR, ot = damper._fk
    compared = 0
    for _ in range(20):
        q = _near_tables(hsr, rng)
        hsr.update(q)
        out = []
        for fn in (aod.arm_placements, reference(aod.arm_placements)):
            sR, st = np.zeros_like(damper._sR), np.zeros_like(damper._st)
            fn(q, jint, jf, sj, sf, oR.copy(), ot.copy(), sR, st)
            out.append((sR, st))
        np.testing.assert_allclose(out[0][0], out[1][0], atol=1e-14)
        np.testing.assert_allclose(out[0][1], out[1][1], atol=1e-14)
        damper._place(q)
        got = []
        for fn in (aod.scene_candidates, reference(aod.scene_candidates)):
            buf = np.zeros_like(damper._survivors)
            got.append(buf[:fn(damper._st, damper._r_shape, damper._obs, 0.4, buf)].tolist())
        assert got[0] == got[1]
        n, _ = damper._scene_pairs(False)
        if n == 0:
            continue
        rows = []
        for fn in (aod.support_rows, reference(aod.support_rows)):
            G, h = np.zeros_like(damper._G), np.zeros_like(damper._h)
            order, porder = np.zeros_like(damper._order), np.zeros_like(damper._porder)
            k, best = fn(n, damper._pd, damper._ps, damper._pw, damper._shape_kind, damper._shape_size, damper._sR,
                         damper._st, damper.d_i, damper.d_s, 0.5, hsr.pin_data.J, damper._vmap, damper._sup, 0,
                         porder, damper._cd.copy(), damper._cs.copy(), damper._cp.copy(), damper._cn.copy(), order, G,
                         h)
            rows.append((k, best, order[:k].copy(), G[:k].copy(), h[:k].copy()))
        assert rows[0][:2] == rows[1][:2] and rows[0][2].tolist() == rows[1][2].tolist()
        np.testing.assert_allclose(rows[0][3], rows[1][3], atol=1e-14)
        np.testing.assert_allclose(rows[0][4], rows[1][4], atol=1e-14)
        compared += 1
    assert compared > 5
    scan = ArmObstacleDamper(youbot, variable_columns(youbot.nv, False), source="scan", d_i=0.5)
    for _ in range(20):
        q = youbot.random_configuration(rng, base_box=0.0)
        scan._place(q)
        pts = rng.uniform(-0.8, 0.8, (50, 2))
        near = [np.zeros(len(scan._shapes), dtype=np.uint8) for _ in range(2)]
        counts = [fn(scan._st, scan._r_shape, pts, scan.scan_height, 0.5, nr)
                  for fn, nr in zip((aod.scan_near, reference(aod.scan_near)), near)]
        assert counts[0] == counts[1] and near[0].tolist() == near[1].tolist()
        for i in range(len(scan._shapes)):
            idx = [np.zeros(aod.SCAN_PER_SHAPE, dtype=np.int64) for _ in range(2)]
            m = [fn(scan._st[i], float(scan._r_shape[i]), pts, scan.scan_height, 0.5, ix)
                 for fn, ix in zip((aod.scan_nearest, reference(aod.scan_nearest)), idx)]
            assert m[0] == m[1] and idx[0][:m[0]].tolist() == idx[1][:m[1]].tolist()
            c = scan._st[i]
            b = (np.hypot(np.hypot(c[0] - pts[:, 0], c[1] - pts[:, 1]), max(0.0, c[2] - scan.scan_height, -c[2]))
                 - scan._r_shape[i] - aod.SCAN_RADIUS)
            expect = [j for j in np.argsort(b, kind="stable") if b[j] < 0.5][:aod.SCAN_PER_SHAPE]
            assert idx[0][:m[0]].tolist() == expect


_FIRST_TICKS = """
import numpy as np
from wbqp.control.interface import ResolverInput
from wbqp.robots import load_robot
from wbqp.tasks import ArmObstacleDamper
from wbqp.tasks import arm_obstacle_damper as aod
from wbqp.tasks.base import TickContext, variable_columns
from wbqp.world import Scene

names = ("arm_placements", "scene_candidates", "scan_near", "scan_nearest", "support_rows")
hsr, youbot = load_robot("hsr"), load_robot("youbot")
scene = ArmObstacleDamper(hsr, variable_columns(hsr.nv, False))
scene.set_scene(Scene.from_yaml(%r))
scan = ArmObstacleDamper(youbot, variable_columns(youbot.nv, False), source="scan")
before = {n: len(getattr(aod, n).signatures) for n in names}
rng = np.random.default_rng(5)
rows = 0
for _ in range(20):
    for robot, damper, base, pts in ((hsr, scene, (0.6, 0.0), None), (youbot, scan, (0.0, 0.0), 40)):
        q = robot.random_configuration(rng, base_box=0.6 if pts is None else 0.0)
        q[:2] += base
        robot.update(q)
        x, R = robot.frame_pose(q)
        extra = {} if pts is None else {"obstacle_points": rng.uniform(-0.6, 0.6, (pts, 2))}
        ctx = TickContext(robot, ResolverInput(0.0, 0.01, q, np.zeros(robot.nv), np.zeros(6), x, R, **extra))
        rows += damper.inequality(ctx).G.shape[0]
after = {n: len(getattr(aod, n).signatures) for n in names}
print(rows, before == after, min(before.values()))
"""


def test_the_first_near_tick_compiles_nothing():
    """The damper calls its kernels when it is built (``_warm_up``): in a fresh process, the ticks with close pairs
    find every kernel compiled (or loaded) for their argument types: no compilation inside the control loop."""
    import subprocess
    import sys

    from wbqp import jit

    if not jit.ENABLED:
        pytest.skip("the JIT is off: nothing is compiled")
    out = subprocess.run([sys.executable, "-c", _FIRST_TICKS % str(SCENE)], capture_output=True, text=True,
                         check=True).stdout.split()
    assert int(out[0]) > 0 and out[1] == "True" and int(out[2]) == 1
