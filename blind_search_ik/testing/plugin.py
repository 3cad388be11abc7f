"""pytest fixtures for launch-free tests of the blind_search_ik node, in process.

Registered as the pytest plugin ``blind_search_ik`` (entry point ``pytest11``), so any
pytest run in an environment where the package is installed has them; nothing here
imports rclpy until a test asks for a fixture.

* ``ik_ros`` (module scope): an rclpy Context on a ROS domain id of its own
  (:func:`.harness.domain_id_for`) and a SingleThreadedExecutor, closed after the module.
* ``ik_rig``: a factory, ``ik_rig(controller=None, namespace=None, threaded=False,
  **parameters)``, that starts a node with ``parameters`` (``robot="ur5"`` unless a robot
  is given) plus a client recording every command, flag, ik_result and log line, in a
  fresh namespace. ``controller="trajectory"`` or ``"multi_array"`` also starts a mock
  controller (:class:`~blind_search_ik.ros.mock_controller.MockControllerNode`: the stock
  controller's acceptance rules, executed as it samples them) in that namespace, wires the
  node's ``command_out_type``/``command_out_topic`` to it and waits for its joint_states.
  Every command the client sees is checked against the limits and caps; the fixture fails
  the test on any problem, and on any message the mock controller rejected.
"""

from __future__ import annotations

import os
import sys
import tempfile

import pytest

CONTROLLER_TOPICS = {"trajectory": "joint_trajectory_controller/joint_trajectory",
                     "multi_array": "forward_position_controller/commands"}


def pytest_configure(config) -> None:
    """ROS needs a log directory and ament_index a prefix; keep test traffic on this host."""
    os.environ.setdefault("AMENT_PREFIX_PATH", sys.prefix)
    os.environ.setdefault("ROS_LOG_DIR", os.path.join(
        tempfile.gettempdir(), f"blind_search_ik_test_logs_{os.getuid()}"))
    os.environ.setdefault("ROS_AUTOMATIC_DISCOVERY_RANGE", "LOCALHOST")


@pytest.fixture(scope="module")
def ik_ros(request):
    """An rclpy Context and executor for one test module, on its own ROS domain id."""
    from .harness import RosHarness, domain_id_for

    harness = RosHarness(domain_id_for(request.module.__name__))
    yield harness
    harness.close()


def start_rig(ros, namespace=None, controller=None, threaded=False, **parameters):
    """A :class:`~.harness.Rig` on ``ros``; with ``controller``, wired to a mock controller
    of that type whose joints start at ``initial_positions`` (else mid-limits)."""
    if controller is None:
        return ros.start(namespace, threaded=threaded, **parameters)
    from ..app.robot_setup import load_robot_setup
    from ..ros.mock_controller import MockControllerNode

    setup = load_robot_setup(**{k: parameters.get(k, "") for k in (
        "robot", "robot_description", "urdf_path", "base_link", "tip_link")} if any(
        parameters.get(k) for k in ("robot", "robot_description", "urdf_path")) else
        {"robot": "ur5"})
    chain = setup.chain
    joints = tuple(parameters.get("command_joints") or chain.joint_names)
    q0 = dict(zip(chain.joint_names, parameters.get("initial_positions") or chain.mid))
    namespace = namespace or ros.namespace()
    node = MockControllerNode(controller, joints, [float(q0[n]) for n in joints],
                              update_rate=250.0, context=ros.context, namespace=namespace)
    ros.executor.add_node(node)
    parameters = dict(parameters, command_out_type=controller,
                      command_out_topic=CONTROLLER_TOPICS[controller])
    rig = ros.start(namespace, threaded=threaded, **parameters)
    rig.controller = node
    assert rig.spin_until(lambda: rig.node.ik.measured is not None), \
        "the node got no joint_states from the mock controller"
    return rig


@pytest.fixture
def ik_rig(ik_ros):
    """Factory: ``ik_rig(controller=None, **parameters)`` starts a node (and a mock
    controller) plus a client in a fresh namespace (see the module's notes)."""
    made = []

    def start(namespace=None, controller=None, threaded=False, **parameters):
        made.append(start_rig(ik_ros, namespace, controller, threaded, **parameters))
        return made[-1]

    yield start
    for r in made:
        r.close()
    for r in made:
        r.assert_setpoints_ok()
        node = getattr(r, "controller", None)
        assert node is None or node.rejections == [], node.rejections


__all__ = ["ik_ros", "ik_rig", "start_rig", "CONTROLLER_TOPICS"]
