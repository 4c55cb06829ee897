"""Simulation: scenes, the 2D base laser scanner, the kinematic simulator and ground-truth distances (docs/sim.md)."""

from wbqp.sim.distances import BASE_BAND, Clearance, CollisionDistances, FootprintClearance, GroupDistance
from wbqp.sim.scanner import RobotScanner, Scan, Scanner, pose_from_transform
from wbqp.sim.scene import TABLE_TOP_THICKNESS, Box, CrossSection, Cylinder, Scene, Table
from wbqp.sim.simulator import PseudoVelocity, SimConfig, Simulator, Slip

__all__ = ["BASE_BAND", "TABLE_TOP_THICKNESS", "Box", "Clearance", "CollisionDistances", "CrossSection", "Cylinder",
           "FootprintClearance", "GroupDistance", "PseudoVelocity", "RobotScanner", "Scan", "Scanner", "Scene",
           "SimConfig", "Simulator", "Slip", "Table", "pose_from_transform"]
