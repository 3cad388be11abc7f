"""Blind Search inverse kinematics (Cubero) for serial chains loaded from URDF.

The core (this package minus ``node``, ``conversions`` and the ROS tools)
imports no ROS module.
"""

from .chain import Chain
from .config import SearchConfig
from .grid import combination_table
from .robots import DEFAULT_ROBOT, ROBOTS, load_robot
from .search import BlindSearchSolver, SearchResult
from .tracking import Tracker
from .urdf import RobotModel, URDFError

__all__ = ["Chain", "SearchConfig", "BlindSearchSolver", "SearchResult", "Tracker",
           "RobotModel", "URDFError", "ROBOTS", "DEFAULT_ROBOT", "load_robot",
           "combination_table"]
