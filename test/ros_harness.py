"""The in-process ROS harness, now shipped as ``blind_search_ik.testing`` (re-exported here for
the test modules that import it by this name)."""

from blind_search_ik.testing.actions import TIMEOUT, Outcome  # noqa: F401
from blind_search_ik.testing.harness import (LATCHED, MODEL_PARAMS, Command, RosHarness,  # noqa: F401
                                             Rig, domain_id_for, pose_msg)
