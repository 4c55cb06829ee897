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
    fk.add_argument("--q", nargs="+", type=float, required=True, metavar="Q", help="full configuration")
    fk.add_argument("--frame", default=None, help="frame name (default: the tool frame)")
    add_json_flag(fk)
    fk.set_defaults(func=_fk)


def _info(args: argparse.Namespace) -> int:
    from wbqp.robots import load_robot

    robot = load_robot(args.robot)
    d = robot.info()
    lines = [f"robot {d['name']}  ({d['urdf']})", (f"  base: {d['base']['type']}, height {d['base']['height']} m, "
             f"mount (x, y, yaw) {d['base']['mount']}, velocity limits {d['base']['velocity_limits']}"),
             "  joints (public q order):"]
    for j in d["joints"]:
        lines.append(f"    {j['name']:<24} [{_fmt(j['lower'])}, {_fmt(j['upper'])}]  v_max {j['velocity']:.4g}")
    lines.append(f"  tool frame: {d['tool_frame']}" + (f", tcp frame: {d['tcp_frame']}" if d["tcp_frame"] else ""))
    lines.append(f"  footprint: {d['footprint']}")
    lines.append(f"  scanner: {d['scanner']}")
    lines.append(f"  configurations: {', '.join(d['configurations'])}")
    lines.append(f"  frames: {len(d['frames'])} ({', '.join(d['frames'][:12])}{'...' if len(d['frames']) > 12 else ''})")
    emit(args, d, "\n".join(lines))
    return 0


def _fk(args: argparse.Namespace) -> int:
    import pinocchio as pin

    from wbqp.robots import load_robot

    robot = load_robot(args.robot)
    q = robot.check_q(args.q, "--q")
    frame = args.frame or robot.tool_frame
    robot.frame_id(frame)
    M = robot.frame_placement(q, frame)
    quat = pin.Quaternion(M.rotation).coeffs()
    d = {"frame": frame, "position": M.translation.tolist(), "quaternion": quat.tolist()}
    p, qt = d["position"], d["quaternion"]
    emit(args, d, f"{frame}: position [{p[0]:.6f}, {p[1]:.6f}, {p[2]:.6f}] m, "
                  f"quaternion (x y z w) [{qt[0]:.6f}, {qt[1]:.6f}, {qt[2]:.6f}, {qt[3]:.6f}]")
    return 0


def _fmt(x: float | None) -> str:
    return "-inf/inf" if x is None else f"{x:.5g}"
