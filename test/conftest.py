"""Shared test setup: environment defaults for ROS, and this suite's ROS fixtures on top of
the test kit's (``blind_search_ik.testing.plugin``, which pytest loads as the installed
package's ``pytest11`` entry point).

The ROS-free tests never import rclpy: the fixtures import the harness only when a test
asks for them.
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
def ros(ik_ros):
    """The test kit's ``ik_ros`` (``blind_search_ik.testing.plugin``): an rclpy Context and
    executor for one test module, on its own ROS domain id."""
    return ik_ros


@pytest.fixture
def rig(ros, ik_rig):
    """Factory: ``rig(**parameters)`` starts a node plus a client in a fresh namespace (the
    test kit's ``ik_rig``, with this suite's defaults; ``controller="trajectory"`` adds a mock
    controller).

    Unless the test sets a timeout (or ``untimed=False`` to keep every default), the node's
    ``timeout`` is ``core_helpers.UNTIMED``: its solves are bounded by iterations, so a loaded
    machine cannot change their outcome. ``max_joint_displacement`` and ``max_target_age`` are
    0 (no bound) unless the test sets them; their own tests are in test_app_hardware_commands.
    """
    from core_helpers import UNTIMED

    def start(namespace=None, untimed=True, **parameters):
        if untimed and not {"timeout", "kinematics_solver_timeout"} & set(parameters):
            parameters["timeout"] = UNTIMED
        if untimed:  # most tests start from mid-limits and move far: no displacement bound
            parameters.setdefault("max_joint_displacement", 0.0)  # (test_app_hardware_commands)
            # and many pair results with synthetic stamps (sec=1000...): no age bound
            parameters.setdefault("max_target_age", 0.0)  # (test_app_hardware_commands)
        return ik_rig(namespace, **parameters)

    yield start
