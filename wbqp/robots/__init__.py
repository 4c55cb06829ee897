"""Robot models: the public configuration layout q = [x, y, yaw, arm joints...] over pinocchio."""

from wbqp.robots.loader import BUILTIN, load_robot, read_description, robot_yaml_path
from wbqp.robots.model import RobotDescription, RobotModel
from wbqp.robots.spec import Footprint, ScannerSpec

__all__ = ["BUILTIN", "Footprint", "RobotDescription", "RobotModel", "ScannerSpec", "load_robot",
           "read_description", "robot_yaml_path"]
