"""The node's logic without ROS: targets and frames, robot set-up, servo motion,
checked commands, and the controller that ties them, configured by
:class:`NodeSettings`. Nothing here imports rclpy or a message package."""

from .controller import IkController
from .robot_setup import RobotSetup, load_robot_setup
from .settings import NodeSettings

__all__ = ["IkController", "NodeSettings", "RobotSetup", "load_robot_setup"]
