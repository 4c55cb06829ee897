"""RobotModel: a mobile manipulator over pinocchio, with one public configuration layout.

Public layout, everywhere in wbqp's API::

    q  = [x, y, yaw, arm joints in ``arm_joints`` order]        (nq = 3 + n_arm)
    qd = [xdot, ydot, yawdot, arm joint rates]                   (nv = nq)

The base velocity is expressed in **world** axes (``xdot``, ``ydot`` are world-frame rates of the base origin).
Inside, a planar base is a pinocchio composite root joint PX * PY * RZ, whose configuration is exactly
(x, y, yaw) and whose velocity is exactly (xdot, ydot, yawdot) in world axes, so the public Jacobian is
pinocchio's world-aligned Jacobian with its columns permuted. Joints not in ``arm_joints`` are locked at the
neutral configuration (``pin.buildReducedModel``). The world floor is z = 0; ``base_link`` sits ``base.height``
above it (the root joint is placed there).
"""

from __future__ import annotations

import contextlib
import functools
import math
import os
import sys
import tempfile
from collections.abc import Callable, Iterator
from dataclasses import dataclass, field
from pathlib import Path
from xml.etree import ElementTree

import numpy as np
import pinocchio as pin

from wbqp.errors import ConfigError, InputError, ModelError
from wbqp.ranges import RANGES
from wbqp.robots.frames import yaw_matrix
from wbqp.robots.spec import Footprint, PhysicsSpec, ScannerSpec

BASE_NAMES = ("base_x", "base_y", "base_yaw")


@dataclass(frozen=True)
class ExtraFrame:
    """A fixed frame added to the model: ``name`` attached to the link ``parent`` at (xyz [m], rpy [rad])."""

    name: str
    parent: str
    xyz: tuple[float, float, float]
    rpy: tuple[float, float, float]


@dataclass
class RobotDescription:
    """Everything a robot YAML says (see ``wbqp.robots.loader``); the built-in robots use the same format."""

    name: str
    urdf: Path
    package_dirs: list[Path]
    base_type: str  # "planar" | "joints" | "fixed"
    base_joints: tuple[str, str, str] | None
    base_height: float
    base_velocity_limits: np.ndarray  # (3,) |vx|, |vy| [m/s] in base_link axes, |yawdot| [rad/s]
    tool_frame: str
    tcp_frame: str | None
    arm_joints: list[str]
    footprint: Footprint
    scanner: ScannerSpec | None
    configurations: dict[str, np.ndarray] = field(default_factory=dict)
    extra_frames: list[ExtraFrame] = field(default_factory=list)
    source: Path | None = None
    physics: PhysicsSpec = field(default_factory=PhysicsSpec)
    #: (x [m], y [m], yaw [rad]) of the URDF's root link on the planar base, in base_link axes (``base.mount``)
    base_mount: tuple[float, float, float] = (0.0, 0.0, 0.0)


def _composite_planar_root() -> pin.JointModelComposite:
    root = pin.JointModelComposite()
    root.addJoint(pin.JointModelPX())
    root.addJoint(pin.JointModelPY())
    root.addJoint(pin.JointModelRZ())
    return root


@contextlib.contextmanager
def captured_stderr() -> Iterator[list[str]]:
    """Capture file descriptor 2 meanwhile: urdfdom prints its own multi-line console messages there. Yields a list
    that holds, after the block, the captured text as one line (empty if nothing was printed)."""
    out: list[str] = []
    sys.stderr.flush()
    saved = os.dup(2)
    with tempfile.TemporaryFile() as buf:
        os.dup2(buf.fileno(), 2)
        try:
            yield out
        finally:
            os.dup2(saved, 2)
            os.close(saved)
            buf.seek(0)
            text = " ".join(buf.read().decode("utf-8", "replace").split())
            if text:
                out.append(text)


def check_urdf(path: Path) -> None:
    """What pinocchio accepts without a word but wbqp cannot use: ConfigError naming the URDF and the element for
    a mass < 0 (or not finite), a joint limit with lower > upper, and any number outside the sane range of its
    quantity (:data:`wbqp.ranges.RANGES`: masses, inertias, joint limits, velocity and effort limits, origins, the
    sizes of boxes, cylinders and spheres (> 0), joint axes (not zero) and colours (0 to 1)).
    A zero mass and inertia is accepted here: the kinematic simulator uses no inertia, and the MuJoCo backend says
    which link it cannot move (:func:`wbqp.sim.physics.build_spec`)."""
    try:
        root = ElementTree.parse(path).getroot()
    except (OSError, ElementTree.ParseError) as exc:
        raise ConfigError(path, None, f"a readable URDF (XML) file ({exc})") from None
    for link in root.iter("link"):
        where = f"link '{link.get('name')}' inertial"
        for mass in link.findall("inertial/mass"):
            text = mass.get("value", "0")
            value = _urdf_float(text)
            if not (math.isfinite(value) and value >= 0):
                raise ConfigError(path, f"{where} mass",
                                  f"a finite mass >= 0 [kg], got {text} (a negative or invalid mass)")
            _urdf_range(path, f"{where} mass", value, "mass")
        for inertia in link.findall("inertial/inertia"):
            for attr in ("ixx", "ixy", "ixz", "iyy", "iyz", "izz"):
                _urdf_range(path, f"{where} inertia {attr}", _urdf_float(inertia.get(attr, "0")), "inertia")
    for element in root.iter("origin"):
        for attr, quantity in (("xyz", "robot_length"), ("rpy", "angle")):
            for text in (element.get(attr) or "").split():
                _urdf_range(path, f"origin {attr} '{element.get(attr)}'", _urdf_float(text), quantity)
    for shape, attrs in (("box", ("size",)), ("cylinder", ("radius", "length")), ("sphere", ("radius",))):
        for element in root.iter(shape):
            for attr in attrs:
                for text in (element.get(attr) or "").split():
                    value = _urdf_float(text)
                    if not value > 0:
                        raise ConfigError(path, f"{shape} {attr} '{element.get(attr)}'",
                                          f"a size > 0 [m], got {text}")
                    _urdf_range(path, f"{shape} {attr} '{element.get(attr)}'", value, "robot_length")
    for element in root.iter("color"):
        for text in (element.get("rgba") or "").split():
            _urdf_range(path, f"color rgba '{element.get('rgba')}'", _urdf_float(text), "ratio")
    for joint in root.iter("joint"):
        axis = joint.find("axis")  # a fixed joint's axis means nothing (URDFs often write "0 0 0" there)
        if axis is not None and axis.get("xyz") is not None and joint.get("type") in ("revolute", "prismatic",
                                                                                      "continuous"):
            where = f"joint '{joint.get('name')}' axis xyz '{axis.get('xyz')}'"
            values = [_urdf_float(t) for t in axis.get("xyz").split()]
            for value in values:
                _urdf_range(path, where, value, "axis")
            if len(values) != 3 or not math.hypot(*values) > 0:
                raise ConfigError(path, where, "three numbers, not all zero (the joint's axis direction)")
        limit = joint.find("limit")
        if limit is None or joint.get("type") not in ("revolute", "prismatic", "continuous"):
            continue
        where = f"joint '{joint.get('name')}' limit"
        for attr, quantity in (("velocity", "urdf_joint_speed"), ("effort", "force")):
            if attr in limit.attrib:
                _urdf_range(path, f"{where} {attr}", _urdf_float(limit.get(attr)), quantity)
        if joint.get("type") == "continuous":
            continue
        try:
            lower, upper = float(limit.get("lower", "0")), float(limit.get("upper", "0"))
        except ValueError:
            raise ConfigError(path, where, f"numbers lower and upper, got {limit.attrib}") from None
        if lower > upper:
            raise ConfigError(path, where, f"lower <= upper, got lower {lower:g} > upper {upper:g}")
        for attr, value in (("lower", lower), ("upper", upper)):
            _urdf_range(path, f"{where} {attr}", value, "joint_position")


def _urdf_float(text: str | None) -> float:
    """A URDF attribute as a float; NaN when it is not a number (the range check then names it)."""
    try:
        return float(text) if text is not None else math.nan
    except ValueError:
        return math.nan


def _urdf_range(path: Path, where: str, value: float, quantity: str) -> None:
    """ConfigError naming the URDF element ``where`` unless ``value`` is within the sane range of ``quantity``."""
    why = RANGES[quantity].violation(value) if math.isfinite(value) else f"expected a finite number, got {value}"
    if why:
        raise ConfigError(path, where, why)


def _mount_on_root(model: pin.Model, geoms: tuple[pin.GeometryModel, ...], root_id: int,
                   mount: tuple[float, float, float]) -> None:
    """Move everything the root joint carries (child joints, frames other than the joint's own, body inertia,
    collision and visual shapes) by the mount (x [m], y [m], yaw [rad]) in the root joint's frame: the URDF then
    sits at that offset on the planar base, whose pose stays q[:3]."""
    T = pin.SE3(pin.rpy.rpyToMatrix(0.0, 0.0, mount[2]), np.array([mount[0], mount[1], 0.0]))
    for j in range(1, model.njoints):
        if model.parents[j] == root_id:
            model.jointPlacements[j] = T * model.jointPlacements[j]
    for i in range(model.nframes):
        frame = model.frames[i]
        if frame.parentJoint == root_id and frame.type != pin.FrameType.JOINT:
            frame.placement = T * frame.placement
            model.frames[i] = frame
    model.inertias[root_id] = model.inertias[root_id].se3Action(T)
    for gm in geoms:
        for obj in gm.geometryObjects:
            if obj.parentJoint == root_id:
                obj.placement = T * obj.placement


class RobotModel:
    """A mobile manipulator with the public layout q = [x, y, yaw, arm...] (see the module docstring)."""

    def __init__(self, desc: RobotDescription):
        self.desc = desc
        self.name = desc.name
        self.tool_frame = desc.tool_frame
        self.tcp_frame = desc.tcp_frame
        self.arm_joints = list(desc.arm_joints)
        self.n_arm = len(self.arm_joints)
        self.footprint = desc.footprint
        self.scanner = desc.scanner
        self.base_height = desc.base_height
        self.physics = desc.physics
        self.base_locked = desc.base_type == "fixed"
        self._build(desc)

    # ------------------------------------------------------------------------------------------ building
    def _build(self, desc: RobotDescription) -> None:
        src = desc.source or desc.urdf
        pkg = [str(p) for p in desc.package_dirs]
        check_urdf(desc.urdf)
        try:
            with captured_stderr() as said:
                if desc.base_type == "joints":
                    full = pin.buildModelFromUrdf(str(desc.urdf))
                else:
                    full = pin.buildModelFromUrdf(str(desc.urdf), _composite_planar_root())
        except (RuntimeError, ValueError) as exc:
            why = said[0].split(" at line ")[0].removeprefix("Error: ").strip() if said else str(exc)
            raise ModelError(f"{desc.urdf}: pinocchio cannot read the URDF ({why})") from None
        try:
            with captured_stderr() as said:
                geom = pin.buildGeomFromUrdf(full, str(desc.urdf), pin.GeometryType.COLLISION, package_dirs=pkg)
                vis = pin.buildGeomFromUrdf(full, str(desc.urdf), pin.GeometryType.VISUAL, package_dirs=pkg)
        except (RuntimeError, ValueError) as exc:
            why = said[0].split(" at line ")[0].removeprefix("Error: ").strip() if said else str(exc)
            raise ModelError(f"{desc.urdf}: cannot load its geometry ({why}); set package_dirs") from None

        if desc.base_type == "joints":
            base_names = list(desc.base_joints or ())
        else:
            base_names = ["root_joint"]
            root_id = full.getJointId("root_joint")
            full.jointPlacements[root_id] = pin.SE3(np.eye(3), np.array([0.0, 0.0, desc.base_height]))
            if any(desc.base_mount):
                _mount_on_root(full, (geom, vis), root_id, desc.base_mount)
        for jn in list(base_names) + self.arm_joints:
            if not full.existJointName(jn):
                raise ModelError(f"{src}: joint '{jn}' is not in the URDF {desc.urdf.name} "
                                 f"(joints: {', '.join(list(full.names)[1:])})")
        for jn in self.arm_joints:
            j = full.joints[full.getJointId(jn)]
            if j.nv != 1:
                raise ModelError(f"{src}: arm joint '{jn}' has {j.nv} dofs; arm joints must have one")
        keep = set(base_names) | set(self.arm_joints)
        lock = [full.getJointId(n) for n in list(full.names)[1:] if n not in keep]
        q_neutral = pin.neutral(full)
        if lock:
            model, (geom, vis) = pin.buildReducedModel(full, [geom, vis], lock, q_neutral)
        else:
            model = full
        for fr in desc.extra_frames:
            if not model.existFrame(fr.parent):
                raise ModelError(f"{src}: frames: parent '{fr.parent}' of '{fr.name}' is not a frame of the model")
            pf = model.frames[model.getFrameId(fr.parent)]
            placement = pf.placement * pin.SE3(pin.rpy.rpyToMatrix(*fr.rpy), np.array(fr.xyz, dtype=float))
            model.addFrame(pin.Frame(fr.name, pf.parentJoint, model.getFrameId(fr.parent), placement,
                                     pin.FrameType.OP_FRAME))
        for key, fname in (("tool_frame", desc.tool_frame), ("tcp_frame", desc.tcp_frame),
                           ("scanner.frame", desc.scanner.frame if desc.scanner else None)):
            if fname is not None and not model.existFrame(fname):
                raise ModelError(f"{src}: {key} '{fname}' is not a frame of {desc.urdf.name}")

        self.pin_model = model
        self.pin_data = model.createData()
        self.collision_model = geom
        self.visual_model = vis
        self.collision_data = pin.GeometryData(geom)

        # public <-> pinocchio index maps
        if desc.base_type == "joints":
            base_ids = [model.getJointId(n) for n in base_names]
            base_q = [model.joints[i].idx_q for i in base_ids]
            base_v = [model.joints[i].idx_v for i in base_ids]
            for n, i in zip(base_names, base_ids):
                if model.joints[i].nq != 1:
                    raise ModelError(f"{src}: base joint '{n}' must have one dof")
        else:
            rj = model.joints[model.getJointId("root_joint")]
            base_q = [rj.idx_q + k for k in range(3)]
            base_v = [rj.idx_v + k for k in range(3)]
        arm_ids = [model.getJointId(n) for n in self.arm_joints]
        self._unbounded = [k for k, i in enumerate(arm_ids) if model.joints[i].nq == 2]
        self._pin_q_idx = np.array(base_q + [model.joints[i].idx_q for i in arm_ids], dtype=int)
        self._pin_v_idx = np.array(base_v + [model.joints[i].idx_v for i in arm_ids], dtype=int)
        if model.nv != 3 + self.n_arm:
            extra = [n for n in list(model.names)[1:] if n not in keep]
            raise ModelError(f"{src}: the reduced model has {model.nv} dofs, expected {3 + self.n_arm} "
                             f"(unexpected joints: {extra})")
        self.nq = self.nv = 3 + self.n_arm
        self.joint_names = list(desc.base_joints if desc.base_type == "joints" else BASE_NAMES) + self.arm_joints
        self._identity_q = (not self._unbounded and model.nq == self.nq
                            and np.array_equal(self._pin_q_idx, np.arange(self.nq)))
        self._identity_v = np.array_equal(self._pin_v_idx, np.arange(self.nv))
        self._q_pin = pin.neutral(model)

        # limits in the public layout
        lo = np.full(self.nq, -np.inf)
        hi = np.full(self.nq, np.inf)
        vmax = np.zeros(self.nv)
        for k, i in enumerate(arm_ids):
            j = model.joints[i]
            if j.nq == 1:
                lo[3 + k] = model.lowerPositionLimit[j.idx_q]
                hi[3 + k] = model.upperPositionLimit[j.idx_q]
            vmax[3 + k] = model.velocityLimit[j.idx_v]
        if desc.base_type == "joints":
            for k, qi in enumerate(base_q):
                lo[k], hi[k] = model.lowerPositionLimit[qi], model.upperPositionLimit[qi]
        lo[lo < -1e300] = -np.inf
        hi[hi > 1e300] = np.inf
        vmax[:3] = 0.0 if self.base_locked else desc.base_velocity_limits
        self.q_lower = lo
        self.q_upper = hi
        self.v_max = vmax

        self.configurations: dict[str, np.ndarray] = {}
        for cname, arm in desc.configurations.items():
            if arm.shape != (self.n_arm,):
                raise ModelError(f"{src}: configurations.{cname}: expected {self.n_arm} arm joint values, "
                                 f"got {arm.shape[0]}")
            self.configurations[cname] = np.concatenate([np.zeros(3), arm])
        self._frame_ids: dict[str, int] = {}

    # ------------------------------------------------------------------------------------- configuration
    def neutral(self) -> np.ndarray:
        """The ``home`` configuration if the robot names one, else the zero pose clipped into the limits."""
        if "home" in self.configurations:
            return self.configurations["home"].copy()
        return np.clip(np.zeros(self.nq), self.q_lower, self.q_upper)

    def named_configuration(self, name: str, base: tuple[float, float, float] = (0.0, 0.0, 0.0)) -> np.ndarray:
        """A named configuration (``home``, ``candle``...) with the base at ``base`` = (x, y, yaw)."""
        if name not in self.configurations:
            raise InputError(f"robot {self.name}: no configuration named '{name}' "
                             f"(known: {', '.join(sorted(self.configurations))})")
        q = self.configurations[name].copy()
        q[:3] = base
        return q

    def random_configuration(self, rng: np.random.Generator, base_box: float = 1.0, margin: float = 0.0
                             ) -> np.ndarray:
        """A uniform random configuration within the joint limits (shrunk by ``margin`` rad or m at both ends; a
        joint whose range is not wider than 2 ``margin`` by a quarter of its range instead, e.g. TIAGo's 0.35 m
        torso at margin 0.2; a negative margin widens the limits), the base uniform in [-base_box, base_box]^2 x [-pi, pi)."""
        q = np.empty(self.nq)
        q[:2] = rng.uniform(-base_box, base_box, 2)
        q[2] = rng.uniform(-np.pi, np.pi)
        has_lo, has_hi = np.isfinite(self.q_lower[3:]), np.isfinite(self.q_upper[3:])
        lo = np.where(has_lo, self.q_lower[3:], -np.pi)
        hi = np.where(has_hi, self.q_upper[3:], np.pi)
        shrink = np.where(has_lo & has_hi & (hi - lo <= 2 * margin), (hi - lo) / 4, margin)
        q[3:] = rng.uniform(lo + np.where(has_lo, shrink, 0.0), hi - np.where(has_hi, shrink, 0.0))
        return q

    def check_q(self, q: np.ndarray, what: str = "q") -> np.ndarray:
        """Validate a public configuration: length nq, finite, every entry within the sane range of a position
        (:data:`wbqp.ranges.RANGES`: the base's x and y, its yaw and the joints within +-1000 m or rad). Returns it
        as a float array."""
        arr = np.asarray(q, dtype=float)
        if arr.shape != (self.nq,):
            raise InputError(f"{what}: expected {self.nq} values for robot {self.name} "
                             f"({', '.join(self.joint_names)}), got {arr.size}")
        if not np.all(np.isfinite(arr)):
            raise InputError(f"{what}: expected finite values, got NaN or infinity in {arr.tolist()}")
        for name, value in zip(self.joint_names, arr):
            why = RANGES["joint_position"].violation(float(value))
            if why:
                raise InputError(f"{what}: {name}: {why}")
        return arr

    def to_pin(self, q: np.ndarray) -> np.ndarray:
        """Public q -> pinocchio configuration (a view into a buffer reused by the next call)."""
        if self._identity_q:
            return q
        qp = self._q_pin
        if not self._unbounded:
            qp[self._pin_q_idx] = q
            return qp
        for k in range(self.nq):
            qp[self._pin_q_idx[k]] = q[k]
        for k in self._unbounded:
            i = self._pin_q_idx[3 + k]
            qp[i], qp[i + 1] = np.cos(q[3 + k]), np.sin(q[3 + k])
        return qp

    def from_pin_v(self, v_pin: np.ndarray) -> np.ndarray:
        """Pinocchio velocity -> public qd."""
        return v_pin if self._identity_v else v_pin[self._pin_v_idx]

    def to_pin_v(self, qd: np.ndarray) -> np.ndarray:
        """Public qd -> pinocchio velocity."""
        if self._identity_v:
            return qd
        v = np.zeros(self.pin_model.nv)
        v[self._pin_v_idx] = qd
        return v

    @staticmethod
    def base_pose(q: np.ndarray) -> tuple[float, float, float]:
        """(x, y, yaw) of ``base_link`` in world."""
        return float(q[0]), float(q[1]), float(q[2])

    # ---------------------------------------------------------------------------------------- kinematics
    def frame_id(self, frame: str) -> int:
        fid = self._frame_ids.get(frame)
        if fid is None:
            if not self.pin_model.existFrame(frame):
                raise InputError(f"robot {self.name}: unknown frame '{frame}'")
            fid = self._frame_ids[frame] = self.pin_model.getFrameId(frame)
        return fid

    def update(self, q: np.ndarray) -> None:
        """Forward kinematics and joint Jacobians for ``q`` into ``pin_data`` (then use the ``*_cached`` calls).
        The joints' placements (``oMi``) are updated, the frames' (``oMf``) only as they are asked for
        (:meth:`frame_placement_cached`): a tick reads one or two of the model's tens of frames."""
        pin.computeJointJacobians(self.pin_model, self.pin_data, q if self._identity_q else self.to_pin(q))

    def frame_placement_cached(self, frame: str | int) -> pin.SE3:
        """World placement of ``frame`` after :meth:`update` (its parent joint's placement times the frame's)."""
        fid = frame if isinstance(frame, int) else self.frame_id(frame)
        return pin.updateFramePlacement(self.pin_model, self.pin_data, fid)

    def frame_jacobian_cached(self, frame: str | int) -> np.ndarray:
        """World-aligned 6 x nv Jacobian [v; w] of ``frame`` after :meth:`update` (public column order)."""
        fid = frame if isinstance(frame, int) else self.frame_id(frame)
        J = pin.getFrameJacobian(self.pin_model, self.pin_data, fid, pin.LOCAL_WORLD_ALIGNED)
        return J if self._identity_v else J[:, self._pin_v_idx]

    def frame_jacobian_reader(self, frame: str | int) -> Callable[[], np.ndarray]:
        """A call without arguments that returns :meth:`frame_jacobian_cached` of ``frame`` (for a term that reads it
        every tick: pinocchio's own call when the column orders agree, no Python frame between)."""
        fid = frame if isinstance(frame, int) else self.frame_id(frame)
        if self._identity_v:
            return functools.partial(pin.getFrameJacobian, self.pin_model, self.pin_data, fid, pin.LOCAL_WORLD_ALIGNED)
        return functools.partial(self.frame_jacobian_cached, fid)

    def joint_jacobian_cached(self, joint_id: int) -> np.ndarray:
        """World-aligned 6 x nv Jacobian [v; w] at the origin of pinocchio joint ``joint_id`` after :meth:`update`
        (public column order)."""
        J = pin.getJointJacobian(self.pin_model, self.pin_data, joint_id, pin.LOCAL_WORLD_ALIGNED)
        return J if self._identity_v else J[:, self._pin_v_idx]

    def frame_placement(self, q: np.ndarray, frame: str) -> pin.SE3:
        """World placement of ``frame`` at ``q``."""
        fid = self.frame_id(frame)
        pin.framesForwardKinematics(self.pin_model, self.pin_data, self.to_pin(q))
        return self.pin_data.oMf[fid]

    def frame_pose(self, q: np.ndarray, frame: str | None = None) -> tuple[np.ndarray, np.ndarray]:
        """(position (3,), rotation (3, 3)) of ``frame`` (default: the tool frame) in world."""
        M = self.frame_placement(q, frame or self.tool_frame)
        return M.translation.copy(), M.rotation.copy()

    def frame_pose_in_base(self, q: np.ndarray, frame: str | None = None) -> tuple[np.ndarray, np.ndarray]:
        """(position, rotation) of ``frame`` in ``base_link`` (independent of the base pose)."""
        M = self.frame_placement(q, frame or self.tool_frame)
        B = self.base_placement(q)
        rel = B.actInv(M)
        return rel.translation.copy(), rel.rotation.copy()

    def base_placement(self, q: np.ndarray) -> pin.SE3:
        """World placement of ``base_link``: (x, y, base height) and yaw."""
        return pin.SE3(yaw_matrix(q[2]), np.array([q[0], q[1], self.base_height]))

    def frame_jacobian(self, q: np.ndarray, frame: str | None = None) -> np.ndarray:
        """World-aligned 6 x nv Jacobian [v; w] of ``frame`` (default: tool frame), columns in the public order."""
        fid = self.frame_id(frame or self.tool_frame)
        J = pin.computeFrameJacobian(self.pin_model, self.pin_data, self.to_pin(q), fid, pin.LOCAL_WORLD_ALIGNED)
        return J if self._identity_v else J[:, self._pin_v_idx]

    def arm_jacobian(self, q: np.ndarray, frame: str | None = None) -> np.ndarray:
        """6 x n_arm world-aligned Jacobian of the arm joints alone (base held still)."""
        return self.frame_jacobian(q, frame)[:, 3:]

    def singular_values(self, q: np.ndarray, frame: str | None = None, rows: slice | np.ndarray = slice(0, 3),
                        arm_only: bool = True) -> np.ndarray:
        """Singular values (descending) of the arm (or whole-body) Jacobian restricted to ``rows``
        (default: the position rows 0..2)."""
        J = self.arm_jacobian(q, frame) if arm_only else self.frame_jacobian(q, frame)
        return np.linalg.svd(J[rows], compute_uv=False)

    # -------------------------------------------------------------------------------------------- info
    def info(self) -> dict:
        """A JSON-ready description: joints, limits, frames, footprint, scanner."""
        fp = self.footprint
        sc = self.scanner
        return {
            "name": self.name,
            "urdf": str(self.desc.urdf),
            "nq": self.nq,
            "base": {"type": self.desc.base_type, "height": self.base_height,
                     "mount": [float(v) for v in self.desc.base_mount],
                     "velocity_limits": self.v_max[:3].tolist()},
            "joints": [{"name": n, "lower": _num(self.q_lower[k]), "upper": _num(self.q_upper[k]),
                        "velocity": float(self.v_max[k])} for k, n in enumerate(self.joint_names)],
            "tool_frame": self.tool_frame,
            "tcp_frame": self.tcp_frame,
            "frames": [f.name for f in self.pin_model.frames][1:],
            "footprint": ({"type": "rectangle", "size": list(fp.size)} if fp.kind == "rectangle"
                          else {"type": "circle", "radius": fp.radius}) | {"center": [float(c) for c in fp.center]},
            "scanner": None if sc is None else {
                "frame": sc.frame, "angle_min": sc.angle_min, "angle_max": sc.angle_max, "beams": sc.beams,
                "range_min": sc.range_min, "range_max": sc.range_max, "noise": sc.noise, "dropout": sc.dropout},
            "configurations": {k: v[3:].tolist() for k, v in self.configurations.items()},
        }


def _num(x: float) -> float | None:
    return float(x) if np.isfinite(x) else None
