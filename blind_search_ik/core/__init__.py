"""The ROS-free core: chain model, URDF and D-H loading, FK, error terms, target
checks, results, settings and bundled robots; the search lives in :mod:`.search`.

Nothing under ``core`` imports ROS (a test holds this).
"""

from .chain import ROTARY, SLIDING, Chain
from .config import SearchConfig
from .dh import chain_from_dh, dh_to_urdf
from .result import SearchResult
from .robots import DEFAULT_ROBOT, ROBOTS, load_robot
from .urdf import RobotModel, URDFError, load_chain

__all__ = ["Chain", "ROTARY", "SLIDING", "SearchConfig", "SearchResult", "chain_from_dh",
           "dh_to_urdf", "load_chain", "RobotModel", "URDFError", "ROBOTS", "DEFAULT_ROBOT",
           "load_robot"]
