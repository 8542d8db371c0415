"""Robot models: the interface and the built-in arms."""

from .base import RobotModel
from .planar import PAPER_TABLE2, Payload, PlanarArm, PlanarLink, PlanarRR
from .urdf import URDFRobot, example_robot, example_robot_urdf

__all__ = ["RobotModel", "PlanarArm", "PlanarLink", "PlanarRR", "Payload", "PAPER_TABLE2",
           "URDFRobot", "example_robot", "example_robot_urdf"]
