"""Blind Search inverse kinematics (Cubero) for serial chains loaded from URDF.

Layout (each layer imports only the ones above it):

* :mod:`.core`: chain model, URDF / D-H loading, FK, error terms, settings,
  bundled robots; :mod:`.core.search`: the search and its kernel backend.
* :mod:`.app`: the node's logic without ROS (targets, frames, robot set-up,
  servo motion, checked commands), configured by :class:`.app.NodeSettings`.
* :mod:`.ros`: the rclpy node, its parameters and message conversions: the
  only place that imports rclpy and message packages (with :mod:`.tools`).
* :mod:`.tools`: the ``blind-search-ik`` command line (solve, demo, echo, load).
"""

from .core import (DEFAULT_ROBOT, ROBOTS, Chain, RobotModel, SearchConfig, SearchResult,
                   URDFError, chain_from_dh, dh_to_urdf, load_chain, load_robot)
from .core.search import BlindSearchSolver, Tracker, combination_table

__all__ = ["Chain", "SearchConfig", "BlindSearchSolver", "SearchResult", "Tracker",
           "RobotModel", "URDFError", "ROBOTS", "DEFAULT_ROBOT", "load_robot", "load_chain",
           "chain_from_dh", "dh_to_urdf", "combination_table"]
