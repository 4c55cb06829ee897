"""Kinematic simulator of a mobile manipulator (SPEC section 6), robot-agnostic.

Public configuration layout q = [x, y, yaw, arm joints...] (nq entries); the commanded velocity qd has the same
layout with the base part (indices 0..2) in world/odom axes, as the resolvers produce it. Per tick (step dt):

1. **Base command to base axes** with the yaw the controller believes (odometry):
   u_b = R(yaw_odom)^T [qd_x, qd_y], u_w = qd_yaw (a real base driver receives base-axis velocities).
2. **Velocity saturation** :func:`saturate_velocity`: u <- clip(u, -v_max, v_max) per entry (the base limits act
   on the base axes vx, vy, wz).
3. **First-order actuator lag** :func:`actuator_lag`: v <- v + alpha (u - v), alpha = 1 - exp(-dt / tau) per joint
   group (base, arm); tau = 0 passes u through exactly.
4. **Pseudo velocity control** (HSR-like, arm joints, optional) :class:`PseudoVelocity`: the velocity is emulated on a
   position loop: target p <- clip(p + v dt, q_min, q_max), the sent position is p quantised to multiples of
   ``quantum``, the joint reaches the position sent ``latency_ticks`` ticks earlier: v_arm = (p_sent[k - L] - q) / dt,
   then saturated to v_max again.
5. **Position limits** (arm joints) :func:`position_limited_velocity`: v <- clip(v, min((q_min - q) / dt, v_max),
   max((q_max - q) / dt, -v_max)): a joint never leaves its limits, and a joint outside them (a start beyond a
   limit) returns at its velocity limit, never faster. Base positions are unbounded.
6. **Base slip** :func:`slip_velocity` (seeded, base axes): s_b = v_b * (1 + sigma_m * n_1) + sigma_a * n_2,
   n_1, n_2 ~ N(0, I_3) from the slip seed.
7. **Integration** (explicit Euler with the yaw at the start of the tick, :func:`integrate_base`):
   truth [x, y] += R(yaw_true) s_xy dt, yaw_true += s_w dt, arm q += v_arm dt;
   odometry [x, y] += R(yaw_odom) o_xy dt, yaw_odom += o_w dt, with o = v_b (``measured``: the wheels' realised
   motion before slip, the default) or o = u_b (``commanded``: the saturated command before lag). The arm's
   encoders are exact: q_odom[3:] = q_true[3:].

Truth and odometry use the same arithmetic, so with slip off and ``measured`` odometry q_odom == q_true bit for bit.
``step`` allocates no arrays (the base part is scalar Python arithmetic, the arm part numpy with ``out=``).

YAML (the ``simulation:`` section of an experiment; every key optional, defaults shown)::

    simulation:
      dt: 0.01                        # s
      actuator_lag: {base: 0.0, arm: 0.0}   # time constants [s]; a single number sets both
      pseudo_velocity: {latency_ticks: 0, quantum: 0.0}   # omit the key to switch it off
      slip: {multiplicative: 0.0, additive: 0.0, seed: 0}  # std devs; a number or [vx, vy, wz]
      odometry: measured              # measured | commanded
      laser: {noise: 0.0, dropout: 0.0}   # the base laser's range noise std [m] and dropout probability;
                                      # omit the key to keep the robot YAML's
      backend: kinematic              # kinematic | mujoco (wbqp.sim.physics: the same items 1-6, then MuJoCo)
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from wbqp.config import Node
from wbqp.errors import InputError
from wbqp.jit import kernel
from wbqp.sim.scanner import np_max, np_min

ODOMETRY_SOURCES = ("measured", "commanded")
#: ``simulation.backend``: wbqp's kinematic integration (this module) or the MuJoCo engine (wbqp.sim.physics)
BACKENDS = ("kinematic", "mujoco")


#: the longest pseudo-velocity latency [ticks] (its command queue is allocated for it)
MAX_LATENCY_TICKS = 10_000


@dataclass(frozen=True)
class PseudoVelocity:
    """HSR-like velocity emulation on a position loop: ``latency_ticks`` ticks of delay, positions sent in
    multiples of ``quantum`` [rad or m] (0 = not quantised)."""

    latency_ticks: int = 0
    quantum: float = 0.0


@dataclass(frozen=True)
class Slip:
    """Base slip: standard deviations of the multiplicative (relative, 1) and additive ([m/s, m/s, rad/s]) noise on the
    realised base velocity (vx, vy, wz) in base axes, drawn from ``numpy.random.default_rng(seed)``."""

    multiplicative: tuple[float, float, float] = (0.0, 0.0, 0.0)
    additive: tuple[float, float, float] = (0.0, 0.0, 0.0)
    seed: int = 0

    @property
    def enabled(self) -> bool:
        return any(self.multiplicative) or any(self.additive)


@dataclass(frozen=True)
class SimConfig:
    """Simulation parameters (see the module doc for the YAML form and the defaults)."""

    dt: float = 0.01
    lag_base: float = 0.0
    lag_arm: float = 0.0
    pseudo_velocity: PseudoVelocity | None = None
    slip: Slip = field(default_factory=Slip)
    odometry: str = "measured"
    backend: str = "kinematic"
    #: ``laser:`` (noise std [m], dropout probability) replacing the robot's scanner's; None: the robot's
    laser: tuple[float, float] | None = None

    @classmethod
    def from_dict(cls, data: dict[str, Any] | None, file: Any = None, path: str = "simulation") -> SimConfig:
        """Read the ``simulation:`` mapping (``file``/``path`` only name it in error messages)."""
        return cls.from_node(Node(dict(data or {}), file, path))

    @classmethod
    def from_node(cls, node: Node) -> SimConfig:
        node.check_keys(["dt", "actuator_lag", "pseudo_velocity", "slip", "odometry", "backend", "laser"])
        dt = node.number("dt", 0.01, min=0.0, strict_min=True, quantity="time_step")
        lag_base = lag_arm = 0.0
        if "actuator_lag" in node and not isinstance(node.raw("actuator_lag"), dict):
            lag_base = lag_arm = node.number("actuator_lag", min=0.0, quantity="duration")
        elif "actuator_lag" in node:
            lag = node.child("actuator_lag")
            lag.check_keys(["base", "arm"])
            lag_base = lag.number("base", 0.0, min=0.0, quantity="duration")
            lag_arm = lag.number("arm", 0.0, min=0.0, quantity="duration")
        pseudo = None
        if node.raw("pseudo_velocity", None) is not None:
            pv = node.child("pseudo_velocity")
            pv.check_keys(["latency_ticks", "quantum"])
            pseudo = PseudoVelocity(pv.integer("latency_ticks", 0, min=0, max=MAX_LATENCY_TICKS),
                                    pv.number("quantum", 0.0, min=0.0, quantity="length"))
        sl = node.child("slip", {})
        sl.check_keys(["multiplicative", "additive", "seed"])
        slip = Slip(_three(sl, "multiplicative", ("ratio",) * 3), _three(sl, "additive", SLIP_ADDITIVE),
                    sl.integer("seed", 0, min=0))
        laser = None
        if node.raw("laser", None) is not None:
            ln = node.child("laser")
            ln.check_keys(["noise", "dropout"])
            laser = (ln.number("noise", 0.0, min=0.0, quantity="length"), ln.number("dropout", 0.0, min=0.0, max=1.0))
        return cls(dt, lag_base, lag_arm, pseudo, slip, node.string("odometry", "measured", choices=ODOMETRY_SOURCES),
                   node.string("backend", "kinematic", choices=BACKENDS), laser)


#: the quantities of the additive slip's standard deviations (vx, vy [m/s], wz [rad/s])
SLIP_ADDITIVE = ("speed", "speed", "angular_speed")


def _three(node: Node, key: str, quantity: tuple[str, str, str]) -> tuple[float, float, float]:
    """A standard deviation given as one number or three (vx, vy, wz), each >= 0 and within its ``quantity``'s
    sane range (one number: the three are equal)."""
    value = node.raw(key, 0.0)
    vec = (node.vector(key, 3, quantity=quantity) if isinstance(value, list)
           else np.full(3, node.number(key, 0.0, min=0.0, quantity=quantity[0])))
    if np.any(vec < 0):
        raise node.error(key, f"expected standard deviations >= 0, got {vec.tolist()}")
    return float(vec[0]), float(vec[1]), float(vec[2])


@kernel
def saturate_velocity(u: np.ndarray, v_max: np.ndarray, out: np.ndarray, neg_v_max: np.ndarray) -> np.ndarray:
    """Velocity saturation: out = clip(u, -v_max, v_max) per entry, as max(min(u, v_max), -v_max) (``neg_v_max`` =
    -v_max, precomputed by the caller)."""
    for i in range(u.shape[0]):
        out[i] = np_max(np_min(u[i], v_max[i]), neg_v_max[i])
    return out


@kernel
def actuator_lag(v: np.ndarray, u: np.ndarray, decay: np.ndarray, passthrough: np.ndarray) -> np.ndarray:
    """First-order actuator lag, exact discretisation of tau v' = u - v over dt for a command u held over the tick:
    v <- v + alpha (u - v) = u + decay (v - u), alpha = 1 - exp(-dt / tau), decay = exp(-dt / tau).
    Entries with tau = 0 (``passthrough``) take u exactly. Updates ``v`` in place."""
    for i in range(v.shape[0]):
        v[i] = u[i] if passthrough[i] else (v[i] - u[i]) * decay[i] + u[i]
    return v


@kernel
def position_limited_velocity(v: np.ndarray, q: np.ndarray, q_min: np.ndarray, q_max: np.ndarray, dt: float,
                              v_max: np.ndarray) -> np.ndarray:
    """Position limits as velocity bounds: v <- clip(v, (q_min - q) / dt, (q_max - q) / dt), in place, the bounds
    capped by ``v_max``: min((q_min - q) / dt, v_max) and max((q_max - q) / dt, -v_max), so that a joint outside its
    limits is brought back at its velocity limit instead of in one tick."""
    for i in range(v.shape[0]):
        hi = np_max((q_max[i] - q[i]) / dt, -v_max[i])
        lo = np_min((q_min[i] - q[i]) / dt, v_max[i])
        v[i] = np_max(np_min(v[i], hi), lo)
    return v


def slip_velocity(vx: float, vy: float, wz: float, n: np.ndarray, mult: tuple[float, float, float],
                  add: tuple[float, float, float]) -> tuple[float, float, float]:
    """Base slip in base axes: s_i = v_i (1 + sigma_m,i n_i) + sigma_a,i n_(3+i), with n (6,) standard normal."""
    return (vx * (1.0 + mult[0] * n[0]) + add[0] * n[3],
            vy * (1.0 + mult[1] * n[1]) + add[1] * n[4],
            wz * (1.0 + mult[2] * n[2]) + add[2] * n[5])


@kernel
def integrate_base(q: np.ndarray, vx: float, vy: float, wz: float, dt: float) -> tuple[float, float]:
    """Explicit Euler step of a planar base from base-axis velocities: [x, y] += R(yaw) [vx, vy] dt,
    yaw += wz dt (yaw taken at the start of the step). Updates q[0:3] in place, returns the world velocity (x', y')."""
    c, s = math.cos(q[2]), math.sin(q[2])
    wx, wy = c * vx - s * vy, s * vx + c * vy
    q[0] += wx * dt
    q[1] += wy * dt
    q[2] += wz * dt
    return wx, wy


@kernel
def _to_actuators(qd_cmd: np.ndarray, yaw_odom: float, v_max: np.ndarray, neg_v_max: np.ndarray, decay: np.ndarray,
                  passthrough: np.ndarray, u: np.ndarray, v: np.ndarray, arm: np.ndarray) -> None:
    """Items 1 to 3 of the module doc: the command ``qd_cmd`` in base axes (the believed yaw ``yaw_odom``)
    saturated into ``u``, the actuators' state ``v`` lagged towards it, its arm part copied into ``arm``."""
    c, s = math.cos(yaw_odom), math.sin(yaw_odom)
    u[0] = c * qd_cmd[0] + s * qd_cmd[1]
    u[1] = c * qd_cmd[1] - s * qd_cmd[0]
    u[2] = qd_cmd[2]
    for i in range(3, u.shape[0]):
        u[i] = qd_cmd[i]
    saturate_velocity(u, v_max, u, neg_v_max)
    actuator_lag(v, u, decay, passthrough)
    for i in range(arm.shape[0]):
        arm[i] = v[3 + i]


@kernel
def _integrate_kinematic(q: np.ndarray, q_odom: np.ndarray, qd: np.ndarray, vx: float, vy: float, wz: float,
                         ox: float, oy: float, ow: float, dt: float, arm_lo: np.ndarray, arm_hi: np.ndarray) -> None:
    """Item 7 of the module doc: truth ``q`` with the slipped base velocity (vx, vy, wz) and the arm's realised
    velocity ``qd[3:]`` (its world base velocity written into ``qd[:3]``), odometry ``q_odom`` with (ox, oy, ow);
    arm positions clipped into their limits, widened to where a joint outside them is (it returns at v_max)."""
    qd[0], qd[1] = integrate_base(q, vx, vy, wz, dt)
    qd[2] = wz
    integrate_base(q_odom, ox, oy, ow, dt)
    for i in range(arm_lo.shape[0]):
        a = q[3 + i]
        hi = np_max(arm_hi[i], a)
        lo = np_min(arm_lo[i], a)
        q[3 + i] = np_max(np_min(a + qd[3 + i] * dt, hi), lo)


class Simulator:
    """Kinematic simulator over the public layout q = [x, y, yaw, arm...].

    ``q_lower``/``q_upper``/``v_max`` (nq,) are the robot's limits (base position limits are ignored; base velocity
    limits act in base axes). ``q0`` is the initial configuration (truth and odometry start equal).
    """

    def __init__(self, q_lower: np.ndarray, q_upper: np.ndarray, v_max: np.ndarray, config: SimConfig | None = None,
                 q0: np.ndarray | None = None):
        self.config = config if config is not None else SimConfig()
        self.q_lower = np.asarray(q_lower, dtype=float).copy()
        self.q_upper = np.asarray(q_upper, dtype=float).copy()
        self.v_max = np.asarray(v_max, dtype=float).copy()
        self._neg_v_max = -self.v_max
        self.nq = self.v_max.shape[0]
        if self.nq < 3 or self.q_lower.shape != (self.nq,) or self.q_upper.shape != (self.nq,):
            raise InputError(f"limits must be three arrays of the same length nq >= 3, got shapes "
                             f"{self.q_lower.shape}, {self.q_upper.shape}, {self.v_max.shape}")
        cfg = self.config
        tau = np.array([cfg.lag_base] * 3 + [cfg.lag_arm] * (self.nq - 3))
        self._passthrough = tau == 0.0
        self._decay = np.where(self._passthrough, 0.0, np.exp(-cfg.dt / np.where(self._passthrough, 1.0, tau)))
        self._q = np.zeros(self.nq)
        self._q_odom = np.zeros(self.nq)
        self._qd = np.zeros(self.nq)  # realised velocity, base in world axes (truth)
        self._u = np.zeros(self.nq)  # saturated command, base in base axes
        self._v = np.zeros(self.nq)  # actuator state, base in base axes
        self._tmp = np.zeros(self.nq - 3)
        # arm views and limits, sliced once (no per-tick view objects)
        self._arm_q, self._arm_qd = self._q[3:], self._qd[3:]
        self._arm_lo, self._arm_hi = self.q_lower[3:], self.q_upper[3:]
        self._arm_vmax, self._arm_neg_vmax = self.v_max[3:], self._neg_v_max[3:]
        self._noise = np.zeros(6)
        latency = cfg.pseudo_velocity.latency_ticks if cfg.pseudo_velocity is not None else 0
        self._target = np.zeros(self.nq - 3)
        self._sent = np.zeros((latency + 1, self.nq - 3))
        self.q_true = self._q.view()
        self.q_odom = self._q_odom.view()
        self.qd_true = self._qd.view()
        for view in (self.q_true, self.q_odom, self.qd_true):
            view.flags.writeable = False
        self.reset(q0 if q0 is not None else np.clip(np.zeros(self.nq), self.q_lower, self.q_upper))

    @classmethod
    def for_robot(cls, robot: Any, config: SimConfig | None = None, q0: np.ndarray | None = None) -> Simulator:
        """A simulator with a :class:`~wbqp.robots.RobotModel`'s limits, starting at ``q0`` (default: neutral)."""
        return cls(robot.q_lower, robot.q_upper, robot.v_max, config, q0 if q0 is not None else robot.neutral())

    def reset(self, q0: np.ndarray) -> None:
        """Restart at ``q0`` (truth = odometry), actuators at rest, slip generator re-seeded."""
        q0 = np.asarray(q0, dtype=float)
        if q0.shape != (self.nq,) or not np.all(np.isfinite(q0)):
            raise InputError(f"q0 must be {self.nq} finite numbers, got {q0.tolist()}")
        self._q[:] = q0
        self._q_odom[:] = q0
        self._qd[:] = 0.0
        self._u[:] = 0.0
        self._v[:] = 0.0
        self._target[:] = q0[3:]
        self._sent[:] = q0[3:]
        self.tick = 0
        self.rng = np.random.default_rng(self.config.slip.seed)

    @property
    def t(self) -> float:
        """Simulated time [s] since the last reset."""
        return self.tick * self.config.dt

    def step(self, qd_cmd: np.ndarray) -> None:
        """Advance one tick under the commanded velocity ``qd_cmd`` (nq,), base part in world/odom axes."""
        vx, vy, wz, ox, oy, ow = self._realised_velocity(qd_cmd)
        self._integrate(vx, vy, wz, ox, oy, ow)
        self._q_odom[3:] = self._q[3:]
        self.tick += 1

    def _realised_velocity(self, qd_cmd: np.ndarray) -> tuple[float, float, float, float, float, float]:
        """Items 1 to 6 of the module doc: the arm's realised velocity into ``self._arm_qd`` (position limits
        applied) and the base's slipped (vx, vy, wz) and odometry (ox, oy, ow) velocities in base axes."""
        cfg, u, v = self.config, self._u, self._v
        arm = self._arm_qd
        _to_actuators(np.asarray(qd_cmd, dtype=float), float(self._q_odom[2]), self.v_max, self._neg_v_max,
                      self._decay, self._passthrough, u, v, arm)
        if cfg.pseudo_velocity is not None:
            self._pseudo_velocity(arm, cfg.pseudo_velocity)
        position_limited_velocity(arm, self._arm_q, self._arm_lo, self._arm_hi, cfg.dt, self._arm_vmax)
        vx, vy, wz = float(v[0]), float(v[1]), float(v[2])
        if cfg.odometry == "measured":
            ox, oy, ow = vx, vy, wz
        else:
            ox, oy, ow = float(u[0]), float(u[1]), float(u[2])
        if cfg.slip.enabled:
            self.rng.standard_normal(out=self._noise)
            vx, vy, wz = slip_velocity(vx, vy, wz, self._noise, cfg.slip.multiplicative, cfg.slip.additive)
        return vx, vy, wz, ox, oy, ow

    def _integrate(self, vx: float, vy: float, wz: float, ox: float, oy: float, ow: float) -> None:
        """Item 7 of the module doc: truth with the slipped base velocity and the arm's realised velocity,
        odometry with (ox, oy, ow); positions clipped into the arm's limits."""
        _integrate_kinematic(self._q, self._q_odom, self._qd, vx, vy, wz, ox, oy, ow, self.config.dt, self._arm_lo,
                             self._arm_hi)

    def _pseudo_velocity(self, arm: np.ndarray, pv: PseudoVelocity) -> None:
        """Velocity emulated on a delayed, quantised position loop (see the module doc, item 4); ``arm`` holds the
        lagged velocity command on entry and the realised velocity on exit."""
        dt, target = self.config.dt, self._target
        np.multiply(arm, dt, out=self._tmp)
        target += self._tmp
        np.minimum(target, self._arm_hi, out=target)
        np.maximum(target, self._arm_lo, out=target)
        sent = self._sent[self.tick % self._sent.shape[0]]
        if pv.quantum > 0.0:
            np.divide(target, pv.quantum, out=sent)
            np.rint(sent, out=sent)
            sent *= pv.quantum
        else:
            sent[:] = target
        reached = self._sent[(self.tick + 1) % self._sent.shape[0]]
        np.subtract(reached, self._arm_q, out=arm)
        arm /= dt
        saturate_velocity(arm, self._arm_vmax, arm, self._arm_neg_vmax)
