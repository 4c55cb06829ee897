"""Robot YAML -> :class:`RobotModel`. The built-in robots (youbot, hsr, tiago) use the same format.

Format (paths relative to the YAML file)::

    name: my_robot
    urdf: my_robot.urdf                 # or {package: example-robot-data, path: robots/.../x.urdf}
    package_dirs: [meshes_root]         # optional, for package:// mesh URIs
    base:
      type: planar                      # planar: wbqp adds x, y, yaw | joints: the URDF has them | fixed
      joints: [x_joint, y_joint, yaw_joint]   # only for type: joints (prismatic x, prismatic y, revolute z)
      height: 0.0815                    # base_link above the floor [m] (planar and fixed)
      mount: [0.0, 0.0, 0.0]            # optional (planar and fixed): x, y [m], yaw [rad] of the URDF's root link
                                        # on the base, e.g. an arm URDF mounted off the base's centre
      velocity_limits: [0.475, 0.475, 1.23]   # |vx|, |vy| [m/s] in base_link axes, |yawdot| [rad/s]; 0 locks an
                                        # axis (vy 0: a differential drive), as a URDF joint's velocity="0" locks
                                        # that joint, for every controller and simulator
    tool_frame: gripper_palm_link
    tcp_frame: gripper_tcp              # optional second tool frame
    arm_joints: [j1, j2, ...]           # every other joint is locked at its neutral value
    footprint: {type: rectangle, size: [sx, sy]}   # or {type: circle, radius: r}; optional center: [x, y]
    scanner: {frame: laser, angle_min: -1.57, angle_max: 1.57, beams: 150, range_min: 0.05, range_max: 5.6,
              noise: 0.0, dropout: 0.0}                       # optional
    frames:                             # optional fixed frames to add
      - {name: laser, parent: base_link, xyz: [0.2, 0, 0.1], rpy: [0, 0, 0]}
    configurations: {home: [...arm joint values...]}        # optional named arm configurations
    mujoco:                             # optional: velocity actuators of the MuJoCo backend (PhysicsSpec)
      timestep: 0.002                   # engine step [s]
      gravity_compensation: true
      base: {kv: [5000, 5000, 150], force: [2000, 2000, 500]}   # x, y [N s/m, N], yaw [N m s/rad, N m]
      arm: {kv: 20, force: [...], armature: 0.05}   # kv: one gain or one per arm joint; force per arm joint
                                        # [N or N m] (default: the URDF's effort limits); armature: reflected
                                        # rotor inertia [kg or kg m^2]
"""

from __future__ import annotations

import math
import sys
from pathlib import Path

import numpy as np

from wbqp.config import Node, load_yaml
from wbqp.errors import ConfigError
from wbqp.robots.model import ExtraFrame, RobotDescription, RobotModel
from wbqp.robots.spec import Footprint, PhysicsSpec, ScannerSpec

DATA_DIR = Path(__file__).resolve().parent / "data"
BUILTIN = {"youbot": DATA_DIR / "youbot.yaml", "hsr": DATA_DIR / "hsr.yaml", "tiago": DATA_DIR / "tiago.yaml"}

#: the most beams a base laser may have (a 0.1 degree scanner over a full turn has 3600)
MAX_BEAMS = 100_000

_ROBOT_KEYS = ("name", "urdf", "package_dirs", "base", "tool_frame", "tcp_frame", "arm_joints", "footprint",
               "scanner", "frames", "configurations", "mujoco")


def robot_yaml_path(name_or_path: str | Path) -> Path:
    """The YAML of a built-in robot name, or the given path."""
    key = str(name_or_path)
    if key in BUILTIN:
        return BUILTIN[key]
    p = Path(key)
    if p.suffix.lower() not in (".yaml", ".yml") and not p.exists():
        raise ConfigError(p, None, f"unknown robot: expected one of {sorted(BUILTIN)} or a robot YAML file")
    return p


def load_robot(name_or_path: str | Path) -> RobotModel:
    """Load a built-in robot (``youbot``, ``hsr``, ``tiago``) or a robot YAML file."""
    return RobotModel(read_description(robot_yaml_path(name_or_path)))


def _package_share_dirs(package: str) -> list[Path]:
    """Folders that hold ``share/<package>`` in this Python environment (cmeel wheels and plain installs)."""
    out: list[Path] = []
    for entry in [*sys.path, sys.prefix]:
        for sub in ("cmeel.prefix/share", "share"):
            d = Path(entry) / sub
            if (d / package).is_dir() and d not in out:
                out.append(d)
    return out


def _resolve_urdf(node: Node) -> tuple[Path, list[Path]]:
    value = node.raw("urdf")
    if isinstance(value, dict):
        u = node.child("urdf")
        u.check_keys(["package", "path"])
        package, rel = u.string("package"), u.string("path")
        shares = _package_share_dirs(package)
        for share in shares:
            if (share / package / rel).is_file():
                return share / package / rel, [share]
        raise u.error("package", f"cannot find '{rel}' in an installed package '{package}' "
                                 f"(is it installed? pip install {package})")
    path = node.path_value("urdf")
    if not path.is_file():
        raise node.error("urdf", f"URDF file not found: {path}")
    return path, []


def read_description(path: str | Path) -> RobotDescription:
    """Parse a robot YAML into a :class:`RobotDescription` (every error names the file and the key)."""
    node = load_yaml(path)
    node.check_keys(_ROBOT_KEYS)
    urdf, pkg = _resolve_urdf(node)
    pkg += [node.file.parent / p for p in node.strings("package_dirs", [])]

    base = node.child("base", {})
    base.check_keys(["type", "joints", "height", "velocity_limits", "mount"])
    base_type = base.string("type", "planar", choices=("planar", "joints", "fixed"))
    base_joints = None
    if base_type == "joints":
        names = base.strings("joints")
        if len(names) != 3:
            raise base.error("joints", f"expected 3 joint names (x, y, yaw), got {len(names)}")
        base_joints = (names[0], names[1], names[2])
    height = base.number("height", 0.0, quantity="robot_length")
    mount = base.vector("mount", 3, [0.0, 0.0, 0.0], quantity=("robot_length", "robot_length", "angle"))
    if base_type == "joints" and "mount" in base:
        raise base.error("mount", "no mount with type: joints (the URDF's own base joints place the robot)")
    vlim = base.vector("velocity_limits", 3, [0.5, 0.5, 1.0], quantity=("speed", "speed", "angular_speed"))

    fp = node.child("footprint")
    fp.check_keys(["type", "size", "radius", "center"])
    kind = fp.string("type", choices=("rectangle", "circle"))
    center = tuple(fp.vector("center", 2, [0.0, 0.0], quantity="robot_length"))
    if kind == "rectangle":
        size = fp.vector("size", 2, quantity="robot_length")
        if np.any(size <= 0):
            raise fp.error("size", f"expected two positive lengths [m], got {size.tolist()}")
        footprint = Footprint("rectangle", size=(float(size[0]), float(size[1])), center=center)
    else:
        footprint = Footprint("circle", radius=fp.number("radius", min=0.0, strict_min=True, quantity="robot_length"),
                              center=center)

    scanner = None
    if "scanner" in node:
        sc = node.child("scanner")
        sc.check_keys(["frame", "angle_min", "angle_max", "beams", "range_min", "range_max", "noise", "dropout"])
        scanner = ScannerSpec(
            frame=sc.string("frame"), angle_min=sc.number("angle_min", quantity="angle"),
            angle_max=sc.number("angle_max", quantity="angle"), beams=sc.integer("beams", min=1, max=MAX_BEAMS),
            range_min=sc.number("range_min", 0.0, quantity="length"),
            range_max=sc.number("range_max", min=0.0, strict_min=True, quantity="length"),
            noise=sc.number("noise", 0.0, quantity="length"), dropout=sc.number("dropout", 0.0, quantity="ratio"))
        if scanner.angle_max < scanner.angle_min:
            raise sc.error("angle_max", "expected angle_max >= angle_min")
        if scanner.angle_max - scanner.angle_min > 2 * math.pi + 1e-9:
            raise sc.error("angle_max", f"expected a field of view angle_max - angle_min <= 2 pi (one turn), got "
                                        f"{scanner.angle_max - scanner.angle_min:g} rad")
        if scanner.range_max <= scanner.range_min:
            raise sc.error("range_max", "expected range_max > range_min")

    extra = []
    for f in node.children("frames", []):
        f.check_keys(["name", "parent", "xyz", "rpy"])
        extra.append(ExtraFrame(f.string("name"), f.string("parent"), tuple(f.vector("xyz", 3, quantity="robot_length")),
                                tuple(f.vector("rpy", 3, [0.0, 0.0, 0.0], quantity="angle"))))

    arm = node.strings("arm_joints")
    if not arm:
        raise node.error("arm_joints", "expected at least one arm joint name")
    if len(set(arm)) != len(arm):
        raise node.error("arm_joints", "expected distinct joint names")
    configs = {}
    cfg = node.child("configurations", {})
    for cname in cfg:
        configs[str(cname)] = cfg.vector(cname, len(arm), quantity="joint_position")

    physics = _physics(node, len(arm))
    desc = RobotDescription(
        name=node.string("name", Path(path).stem), urdf=urdf, package_dirs=pkg, base_type=base_type,
        base_joints=base_joints, base_height=height, base_velocity_limits=vlim, tool_frame=node.string("tool_frame"),
        tcp_frame=node.string("tcp_frame", None) if "tcp_frame" in node else None, arm_joints=arm,
        footprint=footprint, scanner=scanner, configurations=configs, extra_frames=extra, source=node.file,
        physics=physics, base_mount=(float(mount[0]), float(mount[1]), float(mount[2])))
    return desc



def _physics(node: Node, n_arm: int) -> PhysicsSpec:
    """The ``mujoco:`` section (:class:`~wbqp.robots.spec.PhysicsSpec`; every key optional, defaults there)."""
    d = PhysicsSpec()
    given = node.raw("mujoco", None) is not None
    mj = node.child("mujoco", {})
    mj.check_keys(["timestep", "gravity_compensation", "base", "arm"])
    base, arm = mj.child("base", {}), mj.child("arm", {})
    base.check_keys(["kv", "force"])
    arm.check_keys(["kv", "force", "armature"])
    vectors = {}
    for sec, key, default in ((base, "kv", d.base_kv), (base, "force", d.base_force)):
        vec = sec.vector(key, 3, list(default), quantity="servo_gain" if key == "kv" else "force")
        if np.any(vec <= 0):
            raise sec.error(key, f"expected 3 positive numbers, got {vec.tolist()}")
        vectors[key] = tuple(float(v) for v in vec)
    arm_kv: float | tuple[float, ...] = d.arm_kv
    if isinstance(arm.raw("kv", None), list):
        kv = arm.vector("kv", n_arm, quantity="servo_gain")
        if np.any(kv <= 0):
            raise arm.error("kv", f"expected {n_arm} positive gains (one per arm joint), got {kv.tolist()}")
        arm_kv = tuple(float(v) for v in kv)
    elif "kv" in arm:
        arm_kv = arm.number("kv", min=0.0, strict_min=True, quantity="servo_gain")
    arm_force = None
    if "force" in arm:
        vec = arm.vector("force", n_arm, quantity="force")
        if np.any(vec <= 0):
            raise arm.error("force", f"expected {n_arm} positive numbers (one per arm joint), got {vec.tolist()}")
        arm_force = tuple(float(v) for v in vec)
    return PhysicsSpec(base_kv=vectors["kv"], base_force=vectors["force"],
                       arm_kv=arm_kv, arm_force=arm_force,
                       arm_armature=arm.number("armature", d.arm_armature, quantity="armature"),
                       timestep=mj.number("timestep", d.timestep, min=0.0, strict_min=True, quantity="time_step"),
                       gravity_compensation=mj.boolean("gravity_compensation", d.gravity_compensation), given=given)
