"""Blind Search inverse kinematics (Cubero) for serial chains loaded from URDF.

Only ``node``, ``node_params``, ``conversions`` and the tools ``demo``,
``echo`` and ``load`` import ROS; everything else (the core, and the node's
logic in ``controller``, ``motion`` and ``frames``) imports no ROS module.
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
