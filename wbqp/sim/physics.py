"""MuJoCo backend of the simulator, the base laser and the ground truth (``simulation.backend: mujoco``).

The MuJoCo model is built at load (:func:`build_model`) from the robot's URDF (MuJoCo's own URDF parser, collision
shapes only), under a planar base body ``wbqp_base`` placed ``base_height`` above the floor with three joints
``base_x``, ``base_y`` (slides along the world axes) and ``base_yaw`` (hinge about z); joints not in
``arm_joints`` are removed (their links welded at 0, as pinocchio's reduced model locks them at neutral). Every
scene primitive (:meth:`Scene.primitives`) is a geom fixed to the world (a box or a vertical cylinder). Contacts
are on between robot and scene geoms only (robot: contype 1, conaffinity 0; scene: contype 0, conaffinity 1), so
the robot's own links do not collide with each other, and there is no floor (the planar joints hold the base).

Every joint has a velocity actuator f = kv (v_cmd - v), clipped to +-force (``robot.physics``:
:class:`~wbqp.robots.spec.PhysicsSpec`, from the robot YAML's ``mujoco:`` section), integrated by MuJoCo's
``implicitfast`` integrator (the actuators' damping is implicit, so stiff gains are stable); with
``gravity_compensation`` the links' weight is cancelled (body ``gravcomp`` 1) as a real arm driver does.

:class:`PhysicsSimulator` keeps items 1 to 6 of :mod:`wbqp.sim.simulator` (command to base axes with the believed
yaw, saturation, lag, pseudo velocity, position limits, slip) and replaces item 7, the integration: the base's
actuators servo to the slipped velocity s_b rotated into world axes with the true yaw at the start of the tick,
u_world = R(yaw) s_b, the arm's to the realised arm velocity; the engine runs ``round(dt / timestep)`` steps.
Odometry (``measured``) is the engine's realised base motion over the tick in base axes at its start, minus the
slip (the wheels do not see it): o_b = R(yaw_0)^T (p_1 - p_0) / dt - (s_b - v_b), integrated like the kinematic
odometry, so with slip off it follows the truth to round-off whatever the engine did (contacts included);
``commanded`` odometry is unchanged. Arm encoders are exact. An arm joint the servo carried past a position limit
is put back on it with its velocity into the limit zeroed (a mechanical stop; MuJoCo's own limits are soft), as
the kinematic simulator clips it.

:class:`PhysicsScanner` casts the same beams as :class:`~wbqp.sim.scanner.Scanner` with ``mj_multiRay`` against
the scene's geoms (the robot's own geoms are not seen, as in the kinematic scanner), then applies the same noise,
range window, dropout and output (:class:`~wbqp.sim.scanner.Scan`).

:class:`PhysicsTruth` is the ground truth of a run from the engine: per tick the number of robot-scene contacts,
the deepest penetration [m] and the largest normal contact force [N] (``mj_contactForce``), and the clearances of
the base and arm geom groups from ``mj_geomDistance`` (MuJoCo's own signed distance between two geoms, negative
in penetration).
"""

from __future__ import annotations

import math
import re
from typing import Any

import numpy as np

from wbqp.errors import InputError, ModelError
from wbqp.robots.spec import ScannerSpec
from wbqp.sim.scanner import Scanner
from wbqp.sim.simulator import SimConfig, Simulator, integrate_base
from wbqp.world.scene import Box, Scene

#: geom group of the scene's primitives (the scanner's rays see only this group)
SCENE_GROUP = 3
#: distances beyond this are reported as this [m] by ``mj_geomDistance`` (farther than any room of wbqp)
DIST_MAX = 100.0
BASE_JOINTS = ("base_x", "base_y", "base_yaw")
#: prefix of the URDF's names (bodies, joints) in the MuJoCo model
URDF_PREFIX = "urdf/"


def import_mujoco() -> Any:
    """The ``mujoco`` module, or a clear error naming the extra to install."""
    try:
        import mujoco
    except ImportError:
        raise InputError("simulation.backend: mujoco needs the MuJoCo Python package: "
                         "pip install 'wbqp[mujoco]'") from None
    return mujoco


class Engine:
    """The MuJoCo model and data of one robot in one scene, with the index maps wbqp needs.

    ``qpos_idx`` / ``dof_idx`` (nq,): the public layout's entries [x, y, yaw, arm...] in ``qpos`` / ``qvel``;
    ``robot_geoms`` the robot's geom ids, ``arm_geom`` (len(robot_geoms),) whether an arm joint moves each;
    ``scene_geoms`` the scene primitives' geom ids (names ``scene/<primitive name>``).
    """

    def __init__(self, robot: Any, scene: Scene | None, dt: float):
        mj = self.mj = import_mujoco()
        spec = build_spec(robot, scene)
        try:
            self.model = spec.compile()
        except ValueError as exc:
            raise ModelError(compile_error(robot, str(exc))) from None
        m = self.model
        self.data = mj.MjData(m)
        self.substeps = max(1, round(dt / robot.physics.timestep))
        m.opt.timestep = dt / self.substeps
        names = [*BASE_JOINTS, *(URDF_PREFIX + n for n in robot.arm_joints)]
        ids = [mj.mj_name2id(m, mj.mjtObj.mjOBJ_JOINT, n) for n in names]
        missing = [n for n, i in zip(names, ids) if i < 0]
        if missing:
            raise ModelError(f"robot {robot.name}: joints {missing} are not in the MuJoCo model of {robot.desc.urdf}")
        self.qpos_idx = np.array([m.jnt_qposadr[i] for i in ids])
        self.dof_idx = np.array([m.jnt_dofadr[i] for i in ids])
        self.actuator_idx = np.array([mj.mj_name2id(m, mj.mjtObj.mjOBJ_ACTUATOR, f"v/{n}") for n in names])
        arm_bodies = {int(m.jnt_bodyid[i]) for i in ids[3:]}
        self.robot_geoms, self.scene_geoms, arm = [], [], []
        for g in range(m.ngeom):
            if m.geom_group[g] == SCENE_GROUP:
                self.scene_geoms.append(g)
                continue
            if m.geom_bodyid[g] == 0:
                continue
            self.robot_geoms.append(g)
            arm.append(_moved_by(m, int(m.geom_bodyid[g]), arm_bodies))
        self.arm_geom = np.array(arm, dtype=bool)
        mj.mj_forward(m, self.data)  # world placements of every geom (the scene's are then fixed)

    def set_q(self, q: np.ndarray) -> None:
        """Place the robot at the public configuration ``q`` at rest and recompute the derived quantities."""
        d = self.data
        d.qpos[:] = 0.0
        d.qvel[:] = 0.0
        d.ctrl[:] = 0.0
        d.qpos[self.qpos_idx] = q
        self.mj.mj_forward(self.model, d)


def compile_error(robot: Any, message: str) -> str:
    """MuJoCo's compile error as one line that names the URDF and its link (MuJoCo names the body
    ``urdf/<link>``, on a second line): a link whose mass and inertia are zero (with the links welded to it) on a
    joint that moves cannot be simulated, and the error says what to give it."""
    text = " ".join(message.split()).removeprefix("Error: ")
    body = re.search(r"Element name '(?:" + re.escape(URDF_PREFIX) + r")?([^']*)'", text)
    link = f"link '{body.group(1)}'" if body else "a link"
    if "mass and inertia of moving bodies" in text:
        return (f"{robot.desc.urdf}: {link} has zero mass and inertia (with the links fixed to it) and an arm or base "
                f"joint moves it: MuJoCo cannot simulate it; give it an <inertial> with a mass > 0 and an inertia "
                f"(the kinematic simulator needs none)")
    return f"robot {robot.name}: MuJoCo cannot compile the model of {robot.desc.urdf} ({link}: {text})"


def _moved_by(m: Any, body: int, movers: set[int]) -> bool:
    """Whether ``body`` is one of ``movers`` or below one of them in the kinematic tree."""
    while body > 0:
        if body in movers:
            return True
        body = int(m.body_parentid[body])
    return False


def build_spec(robot: Any, scene: Scene | None) -> Any:
    """The MjSpec of ``robot`` (URDF + planar base + velocity actuators) in ``scene`` (see the module doc)."""
    mj = import_mujoco()
    phys = robot.physics
    try:
        urdf = mj.MjSpec.from_file(str(robot.desc.urdf))
    except ValueError as exc:
        raise ModelError(f"{robot.desc.urdf}: MuJoCo cannot read the URDF ({exc})") from None
    urdf.compiler.discardvisual = True
    keep = set(robot.arm_joints)
    for joint in list(urdf.joints):
        if joint.name not in keep:
            urdf.delete(joint)
    spec = mj.MjSpec()
    spec.option.integrator = mj.mjtIntegrator.mjINT_IMPLICITFAST
    base = spec.worldbody.add_body(name="wbqp_base", pos=[0.0, 0.0, robot.base_height])
    base.add_joint(name="base_x", type=mj.mjtJoint.mjJNT_SLIDE, axis=[1.0, 0.0, 0.0])
    base.add_joint(name="base_y", type=mj.mjtJoint.mjJNT_SLIDE, axis=[0.0, 1.0, 0.0])
    base.add_joint(name="base_yaw", type=mj.mjtJoint.mjJNT_HINGE, axis=[0.0, 0.0, 1.0])
    base.add_frame().attach_body(urdf.worldbody.first_body(), URDF_PREFIX, "")
    gravcomp = 1.0 if phys.gravity_compensation else 0.0
    for body in spec.bodies:
        if body.name != "world":
            body.gravcomp = gravcomp
    for geom in spec.geoms:
        geom.contype, geom.conaffinity = 1, 0
    arm_force = phys.arm_force if phys.arm_force is not None else _effort_limits(spec, robot)
    for name in robot.arm_joints:
        joint = spec.joint(URDF_PREFIX + name)
        joint.armature = phys.arm_armature
        joint.actfrclimited = mj.mjtLimited.mjLIMITED_FALSE  # the actuator's force range below is the limit
    arm_kv = phys.arm_kv if isinstance(phys.arm_kv, tuple) else (phys.arm_kv,) * robot.n_arm
    gains = [*phys.base_kv, *arm_kv]
    forces = [*phys.base_force, *arm_force]
    for name, kv, force in zip([*BASE_JOINTS, *(URDF_PREFIX + n for n in robot.arm_joints)], gains, forces):
        act = spec.add_actuator(name=f"v/{name}", target=name, trntype=mj.mjtTrn.mjTRN_JOINT)
        act.set_to_velocity(kv=kv)
        act.forcelimited = mj.mjtLimited.mjLIMITED_TRUE
        act.forcerange = [-force, force]
        act.ctrllimited = mj.mjtLimited.mjLIMITED_FALSE
    for prim in (scene.primitives() if scene is not None else ()):
        _add_primitive(mj, spec.worldbody, prim)
    return spec


def _effort_limits(spec: Any, robot: Any) -> list[float]:
    """The URDF's effort limit of each arm joint (MuJoCo reads it as the joint's actuator force range)."""
    out = []
    for name in robot.arm_joints:
        joint = spec.joint(URDF_PREFIX + name)
        lo, hi = joint.actfrcrange
        if not joint.actfrclimited or hi <= 0.0:
            raise ModelError(f"{robot.desc.urdf}: joint '{name}' has no effort limit; give mujoco.arm.force in the "
                             f"robot YAML")
        out.append(float(max(-lo, hi)))
    return out


def _add_primitive(mj: Any, world: Any, prim: Any) -> None:
    """One scene primitive as a world geom named ``scene/<name>`` (box half sizes; cylinder radius, half height)."""
    if isinstance(prim, Box):
        half_yaw = prim.yaw / 2
        world.add_geom(name=f"scene/{prim.name}", type=mj.mjtGeom.mjGEOM_BOX, pos=list(prim.center),
                       size=[s / 2 for s in prim.size], quat=[math.cos(half_yaw), 0.0, 0.0, math.sin(half_yaw)],
                       contype=0, conaffinity=1, group=SCENE_GROUP)
    else:
        world.add_geom(name=f"scene/{prim.name}", type=mj.mjtGeom.mjGEOM_CYLINDER, pos=list(prim.center),
                       size=[prim.radius, prim.height / 2, 0.0], contype=0, conaffinity=1, group=SCENE_GROUP)


class PhysicsSimulator(Simulator):
    """The simulator of :mod:`wbqp.sim.simulator` whose integration (item 7) is MuJoCo (module doc).

    Same interface: ``step(qd_cmd)``, ``reset(q0)``, ``q_true``, ``q_odom``, ``qd_true``, ``tick``, ``t``.
    ``engine`` is the :class:`Engine` it steps (the scanner and the ground truth read the same one).
    """

    def __init__(self, robot: Any, scene: Scene | None, config: SimConfig | None = None,
                 q0: np.ndarray | None = None):
        config = config if config is not None else SimConfig(backend="mujoco")
        self.engine = Engine(robot, scene, config.dt)
        self._ctrl = np.zeros(robot.nq)
        self._above, self._below, self._moving = (np.zeros(robot.n_arm, dtype=bool) for _ in range(3))
        super().__init__(robot.q_lower, robot.q_upper, robot.v_max, config,
                         q0 if q0 is not None else robot.neutral())

    def reset(self, q0: np.ndarray) -> None:
        """Restart at ``q0`` (truth = odometry), actuators and engine at rest, slip generator re-seeded."""
        super().reset(q0)
        self.engine.set_q(self._q)

    def _integrate(self, vx: float, vy: float, wz: float, ox: float, oy: float, ow: float) -> None:
        eng, q, dt = self.engine, self._q, self.config.dt
        mj, m, d = eng.mj, eng.model, eng.data
        x0, y0, yaw0 = float(q[0]), float(q[1]), float(q[2])
        c, s = math.cos(yaw0), math.sin(yaw0)
        ctrl = self._ctrl
        ctrl[0], ctrl[1], ctrl[2] = c * vx - s * vy, s * vx + c * vy, wz
        ctrl[3:] = self._arm_qd
        np.put(d.ctrl, eng.actuator_idx, ctrl)
        for _ in range(eng.substeps):
            mj.mj_step(m, d)
        np.take(d.qpos, eng.qpos_idx, out=q)
        np.take(d.qvel, eng.dof_idx, out=self._qd)
        if self._hard_stops(q):
            np.put(d.qpos, eng.qpos_idx, q)
            np.put(d.qvel, eng.dof_idx, self._qd)
        mj.mj_forward(m, d)  # contacts and distances at the state the next tick reads
        if self.config.odometry == "measured":
            dx, dy = q[0] - x0, q[1] - y0
            ox = (c * dx + s * dy) / dt - (vx - ox)
            oy = (c * dy - s * dx) / dt - (vy - oy)
            ow = (q[2] - yaw0) / dt - (wz - ow)
        integrate_base(self._q_odom, ox, oy, ow, dt)


    def _hard_stops(self, q: np.ndarray) -> bool:
        """Mechanical stops: an arm joint past a position limit is put back on it, its velocity into the limit
        zeroed (MuJoCo's joint limits are soft: the servo overshot them by up to 2e-4 rad, a limit violation
        for the metrics and a start outside the controllers' limit rows). Returns whether any joint was stopped."""
        arm, qd = self._arm_q, self._arm_qd
        np.greater(arm, self._arm_hi, out=self._above)
        np.less(arm, self._arm_lo, out=self._below)
        if not (self._above.any() or self._below.any()):
            return False
        np.copyto(arm, self._arm_hi, where=self._above)
        np.copyto(arm, self._arm_lo, where=self._below)
        np.greater(qd, 0.0, out=self._moving)
        self._moving &= self._above
        np.copyto(qd, 0.0, where=self._moving)
        np.less(qd, 0.0, out=self._moving)
        self._moving &= self._below
        np.copyto(qd, 0.0, where=self._moving)
        return True


class PhysicsScanner(Scanner):
    """:class:`~wbqp.sim.scanner.Scanner` whose rays are cast by ``mj_multiRay`` against the engine's scene geoms
    (same spec, noise, range window, dropout and :class:`~wbqp.sim.scanner.Scan` output)."""

    def __init__(self, engine: Engine, spec: ScannerSpec, height: float, *, seed: int = 0,
                 rng: np.random.Generator | None = None):
        super().__init__(spec, Scene(), height, seed=seed, rng=rng)
        self.engine = engine
        n = spec.beams
        self._pnt = np.array([0.0, 0.0, self.height])
        self._vec = np.zeros((n, 3))
        self._geomid = np.zeros(n, dtype=np.int32)
        self._groups = np.zeros(6, dtype=np.uint8)
        self._groups[SCENE_GROUP] = 1

    def _cast(self, x: float, y: float, ranges: np.ndarray) -> None:
        eng = self.engine
        self._pnt[0], self._pnt[1] = x, y
        self._vec[:, 0] = self._dx
        self._vec[:, 1] = self._dy
        eng.mj.mj_multiRay(eng.model, eng.data, self._pnt, self._vec.reshape(-1), self._groups, 1, -1,
                           self._geomid, ranges, None, self.spec.beams, DIST_MAX)
        np.copyto(ranges, np.inf, where=self._geomid < 0)


class PhysicsTruth:
    """Ground truth from the engine, evaluated each tick on the engine's current state (module doc).

    ``__call__(q_true) -> (base clearance, arm clearance)`` [m] (the loop's ``clearance`` callback; ``q_true``
    must be the engine's state) and records the contacts of that tick into ``contact_count``, ``contact_depth``
    [m] (deepest penetration, 0 without contact) and ``contact_force`` [N] (largest normal force), preallocated for
    ``ticks`` ticks.
    """

    def __init__(self, engine: Engine, ticks: int):
        self.engine = engine
        self.contact_count = np.zeros(ticks, dtype=np.int32)
        self.contact_depth = np.zeros(ticks)
        self.contact_force = np.zeros(ticks)
        self.k = 0
        self._force = np.zeros(6)
        self._fromto = np.zeros(6)
        self._pairs = [(g, s, bool(a)) for g, a in zip(engine.robot_geoms, engine.arm_geom)
                       for s in engine.scene_geoms]

    def __call__(self, q_true: np.ndarray) -> tuple[float, float]:
        eng = self.engine
        mj, m, d = eng.mj, eng.model, eng.data
        k = min(self.k, self.contact_count.shape[0] - 1)
        n, depth, force = 0, 0.0, 0.0
        for i in range(d.ncon):
            con = d.contact[i]
            if con.exclude or con.dist >= 0.0:
                continue
            n += 1
            depth = max(depth, -float(con.dist))
            mj.mj_contactForce(m, d, i, self._force)
            force = max(force, float(self._force[0]))
        self.contact_count[k], self.contact_depth[k], self.contact_force[k] = n, depth, force
        self.k += 1
        base = arm = math.inf
        for g, s, is_arm in self._pairs:
            dist = mj.mj_geomDistance(m, d, g, s, DIST_MAX, self._fromto)
            if is_arm:
                arm = min(arm, dist)
            else:
                base = min(base, dist)
        return base, arm

    def arrays(self) -> dict[str, np.ndarray]:
        """The contact records of the ticks evaluated so far."""
        n = min(self.k, self.contact_count.shape[0])
        return {"contact_count": self.contact_count[:n], "contact_depth": self.contact_depth[:n],
                "contact_force": self.contact_force[:n]}
