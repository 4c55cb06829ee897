"""Where the base laser sits on the robot: its pose in ``base_link``, read once from the robot model.

The scanner frame (``robot.scanner.frame``) must be rigidly attached to the base (moved by no arm joint) and
horizontal (its z axis the world's); then its pose in ``base_link`` is a planar offset (dx [m], dy [m], dyaw [rad])
at the height z [m] above the floor, the same for every arm configuration, and the scanner's pose in odom for the
base pose q[:3] is ``wbqp.scan.polar.compose(q[:3], offset)``. Everything that needs the laser's pose (the simulated
scanner, the loop's and the ROS core's hits, the base dampers, the arm dampers' map section) reads it here.
"""

from __future__ import annotations

from typing import NamedTuple

from wbqp.errors import InputError, ModelError
from wbqp.robots.frames import pose_from_transform


class ScannerMount(NamedTuple):
    """The base scanner's pose in ``base_link`` (module docstring)."""

    dx: float
    dy: float
    z: float
    dyaw: float

    @property
    def offset(self) -> tuple[float, float, float]:
        """(dx, dy, dyaw): the planar pose in ``base_link``."""
        return self.dx, self.dy, self.dyaw


def scanner_mount(robot, frame: str | None = None) -> ScannerMount:
    """The :class:`ScannerMount` of the robot's base scanner, or of a scanner at ``frame`` (a spec other than the
    robot's own, such as a benchmark's 360-degree laser at the same frame); the robot's own is computed on the first
    call and kept on the robot. Raises InputError without a scanner (and no ``frame``), ModelError when the frame
    moves with the arm or is not horizontal."""
    own = robot.scanner.frame if robot.scanner is not None else None
    frame = frame if frame is not None else own
    if frame is None:
        raise InputError(f"robot {robot.name} has no scanner")
    got = robot.__dict__.get("_scanner_mount") if frame == own else None
    if got is not None:
        return got
    model = robot.pin_model
    link = model.frames[robot.frame_id(frame)]
    arm_ids = {model.getJointId(n) for n in robot.arm_joints}
    if any(j in arm_ids for j in model.supports[link.parentJoint]):
        raise ModelError(f"robot {robot.name}: scanner frame '{frame}' moves with the arm; a base scanner "
                         "must be fixed to the base")
    q0 = robot.neutral()
    q0[:3] = 0.0
    p, R = robot.frame_pose(q0, frame)
    try:
        dx, dy, z, dyaw = pose_from_transform(p, R)
    except ValueError as exc:
        raise ModelError(f"robot {robot.name}: scanner frame '{frame}': {exc}") from None
    got = ScannerMount(dx, dy, z, dyaw)
    if frame == own:
        robot.__dict__["_scanner_mount"] = got
    return got


def scanner_offset(robot) -> tuple[float, float, float] | None:
    """(dx, dy, dyaw) of the robot's base scanner in ``base_link`` (:func:`scanner_mount`), None without a scanner."""
    return None if robot.scanner is None else scanner_mount(robot).offset
