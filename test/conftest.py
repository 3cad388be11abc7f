"""Shared test setup: environment defaults for ROS, and the ROS fixtures (lazy imports).

The ROS-free tests never import rclpy: the fixtures below import the harness
only when a test asks for them.
"""

import os
import sys
import tempfile

import pytest

# ament_index (and xacro's $(find)) need AMENT_PREFIX_PATH; rclpy needs a log directory.
os.environ.setdefault("AMENT_PREFIX_PATH", sys.prefix)
os.environ.setdefault("ROS_LOG_DIR", os.path.join(tempfile.gettempdir(),
                                                  f"blind_search_ik_test_logs_{os.getuid()}"))
# Keep test traffic on this machine.
os.environ.setdefault("ROS_AUTOMATIC_DISCOVERY_RANGE", "LOCALHOST")


@pytest.fixture(scope="module")
def ros(request):
    """An rclpy Context and executor for one test module, on its own ROS domain id."""
    from ros_harness import RosHarness, domain_id_for

    harness = RosHarness(domain_id_for(request.module.__name__))
    yield harness
    harness.close()


@pytest.fixture
def rig(ros):
    """Factory: ``rig(**parameters)`` starts a node plus a client in a fresh namespace.

    Unless the test sets a timeout (or ``untimed=False`` to keep every default), the node's
    ``timeout`` is ``core_helpers.UNTIMED``: its solves are bounded by iterations, so a loaded
    machine cannot change their outcome. ``max_joint_displacement`` is 0 (no bound) unless
    the test sets it.
    """
    from core_helpers import UNTIMED

    made = []

    def start(namespace=None, untimed=True, **parameters):
        if untimed and not {"timeout", "kinematics_solver_timeout"} & set(parameters):
            parameters["timeout"] = UNTIMED
        if untimed:  # most tests start from mid-limits and move far: no displacement bound
            parameters.setdefault("max_joint_displacement", 0.0)  # (test_hardware_commands)
        made.append(ros.start(namespace, **parameters))
        return made[-1]

    yield start
    for r in made:
        r.close()
    for r in made:
        r.assert_setpoints_ok()
