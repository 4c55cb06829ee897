"""``wbqp robot info`` and ``wbqp robot fk``."""

from __future__ import annotations

import argparse

from wbqp.cli import add_json_flag, emit


def register(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser("robot", help="robot models: joints, limits, frames, forward kinematics")
    rs = p.add_subparsers(dest="robot_command", metavar="ROBOT_COMMAND", required=True)
    info = rs.add_parser("info", help="joints, limits, frames, footprint and scanner of a robot")
    info.add_argument("robot", help="youbot, hsr, tiago or a robot YAML path")
    add_json_flag(info)
    info.set_defaults(func=_info)
    fk = rs.add_parser("fk", help="world pose of a frame for a full configuration q = [x, y, yaw, arm...]")
    fk.add_argument("robot", help="youbot, hsr, tiago or a robot YAML path")
    fk.add_argument("--q", nargs="+", required=True, metavar="Q",
                    help="full configuration (x y yaw arm...) or a configuration name such as home")
    fk.add_argument("--frame", default=None, help="frame name (default: the tool frame)")
    add_json_flag(fk)
    fk.set_defaults(func=_fk)


def _info(args: argparse.Namespace) -> int:
    from wbqp.robots import load_robot

    robot = load_robot(args.robot)
    d = robot.info()
    units = joint_units(robot)
    for j, unit in zip(d["joints"], units, strict=True):
        j["unit"] = unit
    b = d["base"]
    vx, vy, wz = b["velocity_limits"]
    lines = [f"robot {d['name']}  ({d['urdf']})",
             (f"  base: {b['type']}, base_link {b['height']} m above the floor, velocity limits |vx| {vx:.4g} m/s, "
              f"|vy| {vy:.4g} m/s, |yaw rate| {wz:.4g} rad/s (base_link axes; 0 = locked)"),
             f"  arm mount on the base: mount (x, y, yaw) {b['mount']} [m, m, rad]",
             "  joints (public q order): position limits, velocity limit"]
    for k, (j, unit) in enumerate(zip(d["joints"], units, strict=True)):
        speed = "locked (v_max 0)" if j["velocity"] == 0.0 else f"v_max {j['velocity']:.4g} {unit}/s"
        if k < 3:  # the planar base: x, y, yaw have no position limit; their velocity limit is the base's above
            lines.append(f"    {j['name']:<24} unbounded ({unit})  {speed}")
        else:
            lines.append(f"    {j['name']:<24} [{_fmt(j['lower'])}, {_fmt(j['upper'])}] {unit}  {speed}")
    lines.append(f"  tool frame: {d['tool_frame']}" + (f", tcp frame: {d['tcp_frame']}" if d["tcp_frame"] else ""))
    fp = d["footprint"]
    lines.append("  footprint: " + (f"rectangle {fp['size'][0]:.4g} x {fp['size'][1]:.4g} m" if fp["type"] == "rectangle"
                                    else f"circle of radius {fp['radius']:.4g} m")
                 + f", centre (x, y) {fp.get('center', [0.0, 0.0])} m in base_link")
    sc = d["scanner"]
    lines.append("  scanner: none" if sc is None else
                 (f"  scanner: {sc['frame']}, angles {sc['angle_min']:.4g} .. {sc['angle_max']:.4g} rad, "
                  f"{sc['beams']} beams, range {sc['range_min']:.4g} .. {sc['range_max']:.4g} m, noise "
                  f"{sc['noise']:.4g} m, dropout {sc['dropout']:.4g}"))
    lines.append(f"  configurations: {', '.join(d['configurations'])}")
    lines.append(f"  frames: {len(d['frames'])} ({', '.join(d['frames'][:12])}{'...' if len(d['frames']) > 12 else ''})")
    emit(args, d, "\n".join(lines))
    return 0


def joint_units(robot) -> list[str]:
    """Unit of each public coordinate: x, y "m", yaw "rad", arm joints "m" (prismatic) or "rad" (revolute)."""
    model = robot.pin_model
    arm = []
    for name in robot.joint_names[3:]:
        kind = model.joints[model.getJointId(name)].shortname().removeprefix("JointModel")
        arm.append("m" if kind.startswith("P") else "rad")
    return ["m", "m", "rad", *arm]


def _fk(args: argparse.Namespace) -> int:
    import pinocchio as pin

    from wbqp.robots import load_robot

    robot = load_robot(args.robot)
    q = _configuration(robot, args.q)
    frame = args.frame or robot.tool_frame
    robot.frame_id(frame)
    M = robot.frame_placement(q, frame)
    quat = pin.Quaternion(M.rotation).coeffs()
    d = {"frame": frame, "q": q.tolist(), "position": M.translation.tolist(), "quaternion": quat.tolist()}
    p, qt = d["position"], d["quaternion"]
    emit(args, d, f"{frame}: position [{p[0]:.6f}, {p[1]:.6f}, {p[2]:.6f}] m, "
                  f"quaternion (x y z w) [{qt[0]:.6f}, {qt[1]:.6f}, {qt[2]:.6f}, {qt[3]:.6f}]")
    return 0


def _configuration(robot, values: list[str]):
    """``--q``: nq numbers, or one configuration name of the robot (``home``, ``candle``: the base at 0, 0, 0)."""
    from wbqp.errors import InputError

    if len(values) == 1 and values[0] in robot.configurations:
        return robot.named_configuration(values[0])
    try:
        numbers = [float(v) for v in values]
    except ValueError:
        names = ", ".join(sorted(robot.configurations)) or "none"
        raise InputError(f"--q: expected {robot.nq} numbers ({', '.join(robot.joint_names)}) or a configuration "
                         f"name of robot {robot.name} ({names}), got {' '.join(values)!r}") from None
    return robot.check_q(numbers, "--q")


def _fmt(x: float | None) -> str:
    return "unbounded" if x is None else f"{x:.5g}"
