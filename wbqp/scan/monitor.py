"""The base laser's health at each tick (issues 18, 23 and 27): a controller must treat a missing, blind,
implausible or frozen scan as unknown space, not as free space. :class:`ScanMonitor` is run by both resolvers
(``wbqp.control.qp.resolver``, ``wbqp.control.baseline.resolver``) on each tick's resolver input; the frozen-scan
rule (:class:`FrozenScan`) is shared with the localiser (:mod:`wbqp.scan.localiser`).

The monitor reads the tick's input duck-typed, as any object with the attributes of
``wbqp.control.interface.ResolverInput`` it uses: ``t`` [s], ``q`` (the believed configuration, public layout:
q[:3] the base pose x, y, yaw), ``scan_ranges`` (B,) (REP 117), ``scan_time`` [s] (NaN: not stamped) and
``obstacle_points`` (k, 2).
"""

from __future__ import annotations

import math

import numpy as np

from wbqp.errors import InputError
from wbqp.jit import kernel
from wbqp.robots.frames import wrap_angle

#: the faults of :class:`ScanMonitor` (fixed strings: a run file keeps one code per distinct reason)
SCAN_MISSING = "scan missing"
SCAN_STALE = "scan stale"
SCAN_INVALID = "scan invalid: most beams NaN (no valid reading)"
SCAN_BLOCKED = "scan blocked: most beams nearer than range_min (the scanner is inside or against an obstacle)"
SCAN_IMPLAUSIBLE = ("scan implausible: a surface seen near on many beams vanished from them within one scan "
                    "(a laser fault, or something that left faster than the robot and the scene can move)")
SCAN_FROZEN = ("scan frozen: ranges identical to the last new scan's while the believed base moved (a driver "
               "republishing old ranges with fresh stamps)")

#: [m, rad] the frozen-scan rule's motion (:class:`FrozenScan`): the path and the turn of the base since the
#: ranges last changed beyond which identical ranges are a frozen scan. Small, so that a base creeping at 0.1 mm a
#: tick (the QP's as its arm starts first) is caught within 3 ticks of the freeze; any motion at all changes a live
#: laser's ranges (its noise, and the geometry: a range moves by far more than a float's last bit)
FROZEN_MOTION = (0.0002, 0.0005)


class FrozenScan:
    """The frozen-scan rule, the one definition the scan monitor and the localiser use: a new scan whose ranges are
    identical (bit for bit, NaN beams equal) to the last new scan's, at least one of them a hit (finite), while
    the base moved more than ``motion`` = (m, rad) since the ranges last changed (its path length or its total
    turn: :meth:`move` adds each tick's motion) is frozen: a driver republishing old ranges with fresh stamps.

    Why motion: a real laser with noise never repeats a scan bit for bit, but a simulated laser without noise on a
    robot standing still does, and that is a live scan. Why a hit: a scan without one (open space, every beam +inf,
    or a blind one) reads the same from anywhere. What the rule cannot tell: a frozen scan on a robot standing
    still (nothing says its ranges should have changed; it is caught once the base moves), and a frozen scan of
    open space. What it calls frozen wrongly: a laser without noise translating exactly along the only surfaces it
    sees (a corridor whose ends lie beyond range_max) repeats its ranges bit for bit too; a simulation artefact (a
    real laser's noise, or slip, changes them), tested as a documented limit
    (tests/control/test_scan_monitor.py).

    A hit on the robot itself (a cable, a bumper in the laser's view: inside the footprint) moves with the base and
    reads the same from anywhere too, so it is no hit here: ``inside`` = (t_in, t_out) (B,) [m], the ranges over
    which each beam is inside the footprint (:func:`wbqp.scan.beams.footprint_interval`; None: no beam is), and a
    hit counts only outside them (an open space seen past the robot's own cable is no frozen scan).

    ``beams``: the size of the buffers allocated up front (a scan of another size reallocates them once).
    """

    def __init__(self, motion: tuple[float, float] = FROZEN_MOTION, beams: int = 0,
                 inside: tuple[np.ndarray, np.ndarray] | None = None):
        if len(motion) != 2 or not all(math.isfinite(v) and v > 0.0 for v in motion):
            raise InputError(f"frozen_motion: expected (m, rad), two finite numbers > 0, got {motion}")
        self.motion = (float(motion[0]), float(motion[1]))
        self._inside = None if inside is None else (np.asarray(inside[0], float), np.asarray(inside[1], float))
        self._alloc(int(beams))
        self.reset()

    def _alloc(self, n: int) -> None:
        self._last = np.empty(n)
        self._use_inside = self._inside is not None and self._inside[0].shape == (n,)
        self._lo, self._hi = self._inside if self._use_inside else (self._last[:0], self._last[:0])

    def reset(self) -> None:
        """A new run: no scan seen, no motion."""
        self._has = False
        self.moved_m = self.moved_rad = 0.0

    def move(self, distance: float, turn: float) -> None:
        """The base moved ``distance`` [m] and turned ``turn`` [rad] (>= 0) since the last call."""
        self.moved_m += distance
        self.moved_rad += turn

    @property
    def moved(self) -> bool:
        """The base moved more than ``motion`` since the ranges last changed."""
        return self.moved_m > self.motion[0] or self.moved_rad > self.motion[1]

    def repeated(self, ranges: np.ndarray) -> bool:
        """Take a new scan's ``ranges`` (1-D): True when they are the last new scan's with a hit among them (the
        motion goes on adding up); else they become the last new scan's, the motion restarts from 0, False. The
        scan is frozen when this is True and :attr:`moved` (:func:`frozen_repeated`)."""
        if ranges.shape != self._last.shape:
            self._alloc(ranges.shape[0])
            self._has = False
        if frozen_repeated(ranges, self._last, self._lo, self._hi, self._use_inside, self._has):
            return True
        self.took()
        return False

    def took(self) -> None:
        """The ranges of :meth:`repeated` False (copied into the last new scan's): the motion restarts from 0."""
        self._has = True
        self.moved_m = self.moved_rad = 0.0


@kernel
def frozen_repeated(r: np.ndarray, last: np.ndarray, lo: np.ndarray, hi: np.ndarray, use_inside: bool,
                    has: bool) -> bool:
    """:meth:`FrozenScan.repeated`'s test of the ranges ``r`` against the last new scan's ``last`` (``has``: there
    is one): True when they are identical (bit for bit, NaN beams equal) and one of them is a hit (finite, and with
    ``use_inside`` not inside the footprint: lo < r < hi); else ``r`` is copied into ``last``, False."""
    n = r.shape[0]
    if has:
        same = True
        for k in range(n):
            if not (r[k] == last[k] or (math.isnan(r[k]) and math.isnan(last[k]))):
                same = False
                break
        if same:
            for k in range(n):
                if math.isfinite(r[k]) and not (use_inside and r[k] > lo[k] and r[k] < hi[k]):
                    return True
    for k in range(n):
        last[k] = r[k]
    return False


#: :func:`scan_health`'s verdicts: usable, and its faults (:class:`ScanMonitor`)
USABLE, BLOCKED, INVALID, FROZEN, IMPLAUSIBLE = 0, 1, 2, 3, 4


@kernel
def scan_health(r: np.ndarray, ref: np.ndarray, last: np.ndarray, lo: np.ndarray, hi: np.ndarray, use_inside: bool,
                limits: np.ndarray, new_scan: bool, has_last: bool, moved: bool, has_ref: bool) -> tuple[int, bool]:
    """The checks of :meth:`ScanMonitor.check` on ranges ``r`` of the spec's size after its age, in one pass each:
    (verdict: :data:`USABLE` or the fault, whether ``r`` became the last new scan's).

    Blind first (:data:`BLOCKED` / :data:`INVALID`: more than max_invalid of the beams -inf, or NaN or finite out of
    the window; nothing changes). A ``new_scan``: :func:`frozen_repeated` against ``last`` (``has_last``: there is
    one), :data:`FROZEN` when repeated and the base ``moved``. With a reference ``ref`` (``has_ref``): of its beams
    nearer than near_range, more than max_vanished and at least min_vanished of them now beyond it by near_range
    (or +inf) is :data:`IMPLAUSIBLE`. Usable: ``r`` becomes the reference. ``limits``: range_min, range_max,
    max_invalid, near_range, max_vanished, min_vanished (:class:`ScanMonitor`)."""
    range_min, range_max, max_invalid = limits[0], limits[1], limits[2]
    near_range, max_vanished, min_vanished = limits[3], limits[4], limits[5]
    n = r.shape[0]
    n_near = 0
    n_bad = 0
    for k in range(n):
        v = r[k]
        if v == -math.inf:
            n_near += 1
        elif math.isnan(v):
            n_bad += 1
        elif math.isfinite(v):  # out of the window
            n_bad += int(v < range_min) + int(v > range_max)
    if not n_near + n_bad <= max_invalid * n:
        return (BLOCKED if n_near >= n_bad else INVALID), False
    took = False
    if new_scan:
        if frozen_repeated(r, last, lo, hi, use_inside, has_last):
            if moved:
                return FROZEN, False
        else:
            took = True
    if has_ref:
        m = 0
        gone = 0
        for k in range(n):
            if ref[k] < near_range and math.isfinite(ref[k]):
                m += 1
                if r[k] - ref[k] > near_range:
                    gone += 1
        if m >= min_vanished and gone >= min_vanished and gone > max_vanished * m:
            return IMPLAUSIBLE, took
    for k in range(n):
        ref[k] = r[k]
    return USABLE, took


class ScanMonitor:
    """Health of the base laser's scan at each tick (issues 18, 23 and 27): a controller must treat a missing,
    blind, implausible or frozen scan as unknown space, not as free space.

    The ranges follow REP 117: a finite range in [range_min, range_max] is a hit; **+inf** is no return within
    range_max (the beam crossed free space up to range_max: open space is a usable scan); **-inf** is something
    nearer than range_min (it blocks the beam and says nothing beyond it); **NaN** is an invalid reading (a
    dropout, a sensor error: it proves nothing). A finite value outside the window (a legacy driver's code) counts
    as invalid.

    :meth:`check` returns "" for a usable scan, else the fault:

    - :data:`SCAN_MISSING` (no ranges and no points, the robot having a scanner);
    - ``inp.scan_fault`` when the caller set it (the localiser's verdict: a frozen scan, or scans no pose near the
      prediction explains, :mod:`wbqp.scan.localiser`);
    - :data:`SCAN_STALE` (``inp.t - inp.scan_time`` > ``max_age`` [s]);
    - :data:`SCAN_BLOCKED` / :data:`SCAN_INVALID`: more than ``max_invalid`` of the beams are -inf or invalid (the
      one of the two that holds more beams names the fault); a scanner inside an obstacle reads range 0 on every
      beam, all -inf: blind;
    - :data:`SCAN_IMPLAUSIBLE`: of the beams whose last usable range was a hit nearer than ``near_range`` [m] (the
      reference scan), more than ``max_vanished`` of them and more than ``vanish_angle`` [rad] of beams now read
      +inf or a range beyond their reference + ``near_range``. A surface within a metre cannot leave a whole span
      of beams within one scan period: the base moves a few millimetres and turns about a hundredth of a radian
      per tick, so only the beams at an edge of what is seen can flip (a few beams a tick), while a laser that
      fails to +inf, or to range_max, flips all of them at once. The reference is only replaced by a usable scan,
      so the fault lasts until the near surface is seen again (the base is held meanwhile, ``on_scan_fault:
      stop``). Not told apart without a map: a laser failing before its first usable scan, a surface seen on
      fewer than ``vanish_angle`` of beams (it vanishes like an edge sweeping past), and a real surface that
      truly leaves that fast; a map with a surface where the beams now read +inf would settle all three;
    - :data:`SCAN_FROZEN`: a new scan (its stamp differs from the last one's) frozen by :class:`FrozenScan`'s rule
      (``frozen_motion``), the motion being the believed base's, ``inp.q[:3]``, from tick to tick: ranges
      identical to the last new scan's, with a hit among them, while the base moved more than ``frozen_motion``
      since they last changed. A driver that republishes its last ranges with fresh stamps passes the age check,
      and the frozen ranges, mapped through the pose the base has moved to, move the obstacles with the robot
      (the dampers let it drive on into them). At 0.1 m/s the base moves 1 mm a tick: frozen from the second or
      third tick of the freeze. The fault lasts while the ranges stay the same (the base is held meanwhile,
      ``on_scan_fault: stop``, so the motion stays above the threshold). Not detectable this way: a frozen scan
      on a robot that stands still (a noiseless simulated laser repeats its ranges bit for bit there too, and that
      scan is live; the fault comes once the base moves), a frozen scan with no hit (open space), and an
      unstamped scan (NaN ``scan_time``: a repeated message cannot be told from a new one; its age is not
      checked either). A message presented again with its own stamp (a controller faster than its laser) is not
      a new scan: it is judged by its age.

    ``started`` is False until the first usable scan since :meth:`reset`: a fault then means the robot has never
    seen where it is, and the resolvers stop.
    """

    def __init__(self, spec, max_age: float = 0.2, max_invalid: float = 0.95, near_range: float = 1.0,
                 max_vanished: float = 0.25, vanish_angle: float = 0.1,
                 frozen_motion: tuple[float, float] = FROZEN_MOTION,
                 inside: tuple[np.ndarray, np.ndarray] | None = None):
        self.range_min, self.range_max = float(spec.range_min), float(spec.range_max)
        self.max_age, self.max_invalid = float(max_age), float(max_invalid)
        self.near_range, self.max_vanished = float(near_range), float(max_vanished)
        n = int(spec.beams)
        spacing = abs(float(spec.angle_max) - float(spec.angle_min)) / max(n - 1, 1)
        self.min_vanished = max(1, math.ceil(float(vanish_angle) / spacing)) if spacing > 0.0 else n
        self._ref = np.full(n, np.nan)
        self._limits = np.array([self.range_min, self.range_max, self.max_invalid, self.near_range,
                                 self.max_vanished, float(self.min_vanished)])
        self._frozen = FrozenScan(frozen_motion, n, inside)
        self.reset()

    def reset(self) -> None:
        """A new run: no usable scan seen yet, no reference, no motion."""
        self.started = False
        self._has_ref = False
        self._frozen.reset()
        self._base = (math.nan, math.nan, math.nan)
        self._stamp = math.nan

    def check(self, inp) -> str:
        """"" when the scan of ``inp`` (a resolver input, module docstring) is usable, else the fault (class
        docstring)."""
        q = inp.q
        x, y, yaw = float(q[0]), float(q[1]), float(q[2])
        bx, by, byaw = self._base
        if math.isfinite(bx + by + byaw):  # the believed base's motion since the last tick (not finite: none)
            turn = yaw - byaw
            if not -math.pi <= turn < math.pi:  # wrap_angle, inline
                turn = wrap_angle(turn)
            self._frozen.move(math.hypot(x - bx, y - by), abs(turn))
        self._base = (x, y, yaw)
        r = inp.scan_ranges
        n = r.shape[0]
        if n == 0 and inp.obstacle_points.shape[0] == 0:
            return SCAN_MISSING
        if inp.scan_fault:
            return inp.scan_fault
        if inp.t - inp.scan_time > self.max_age:  # False for an unstamped scan (NaN)
            return SCAN_STALE
        if n and n == self._ref.shape[0]:
            stamp = inp.scan_time
            new = stamp != self._stamp and not math.isnan(stamp)  # a new scan (NaN: unknown, not checked)
            fz = self._frozen
            verdict, took = scan_health(r, self._ref, fz._last, fz._lo, fz._hi, fz._use_inside, self._limits, new,
                                        fz._has, fz.moved, self._has_ref)
            if verdict == BLOCKED or verdict == INVALID:
                return SCAN_BLOCKED if verdict == BLOCKED else SCAN_INVALID
            if new:
                self._stamp = stamp
                if took:
                    fz.took()
            if verdict == FROZEN:
                return SCAN_FROZEN
            if verdict == IMPLAUSIBLE:
                return SCAN_IMPLAUSIBLE
            self._has_ref = True
        elif n:
            fault = self._blind_any(r)
            if fault:
                return fault
        self.started = True
        return ""

    def _blind_any(self, r: np.ndarray) -> str:
        """The blind fault of ranges of another size than the spec's ("" when usable; :func:`scan_health` counts
        the spec's)."""
        with np.errstate(invalid="ignore"):
            bad = np.isnan(r) | (np.isfinite(r) & ((r < self.range_min) | (r > self.range_max)))
        return self._blind_fault(int(np.count_nonzero(r == -np.inf)), int(np.count_nonzero(bad)), r.shape[0])

    def _blind_fault(self, n_near: int, n_bad: int, n: int) -> str:
        if n_near + n_bad <= self.max_invalid * n:
            return ""
        return SCAN_BLOCKED if n_near >= n_bad else SCAN_INVALID
