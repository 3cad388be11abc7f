"""Reach studies (ROS-free): which targets on a workpiece a chain reaches, how well, and
where its base should go.

* :mod:`.targets`: targets from a mesh, a file of poses or a grid;
* :mod:`.evaluators`: the scores, one evaluator each (:mod:`.clearance`: the spec of
  the clearance evaluator);
* :mod:`.chunks` and :mod:`.study`: :class:`ReachStudy`, chunked over ``solve_batch``,
  on local threads or a Dask cluster;
* :mod:`.results`: :class:`ReachResult`, the results file and the summary;
* :mod:`.placement`: the base placement search; :mod:`.heatmap`: the PNG.
"""

from .clearance import ClearanceSpec, clearance_spec
from .evaluators import DEFAULT_WEIGHTS, EVALUATORS
from .results import ReachResult, summary
from .study import ReachStudy, study_config
from .targets import Targets, from_grid, from_mesh, planar_pose, tool_frames

__all__ = ["ReachStudy", "ReachResult", "Targets", "from_mesh", "from_grid", "tool_frames",
           "planar_pose", "summary", "study_config", "EVALUATORS", "DEFAULT_WEIGHTS",
           "ClearanceSpec", "clearance_spec"]
