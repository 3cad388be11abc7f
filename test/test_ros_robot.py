"""Robot model sources: the latched robot_description topic, parameters, bundled robots."""

import os

import numpy as np
import pytest
from std_msgs.msg import String

from blind_search_ik.ros.node import BlindSearchIkNode
from blind_search_ik.core.robots import robot_path, robot_urdf
from blind_search_ik.core.urdf import RobotModel
from ros_harness import LATCHED
from setpoint_checks import assert_reaches

HERE = os.path.dirname(os.path.abspath(__file__))
LEG = ("theta1", "theta2", "theta3")


def chain_names(rig):
    setup = rig.node.ik.setup
    return () if setup is None else tuple(setup.chain.joint_names)


def solve_known(rig, chain, q, frame_id=""):
    """Solve the FK pose of ``q`` and check the setpoint reaches it."""
    T = chain.fk(np.asarray(q, float))
    out = rig.solve(T, frame_id=frame_id)
    assert out.flag is False, out.diag
    assert tuple(out.setpoints[-1].name) == tuple(chain.joint_names)
    assert_reaches(chain, out.setpoints[-1].position, T, 2e-5, 1e-4)
    return out


def test_robot_description_topic_builds_and_replaces_the_chain(rig, ros):
    """A latched robot_description published before the node starts is used, and a different robot
    replaces it."""
    ns = ros.namespace()
    pub_node = ros.plain_node("description_publisher", ns)
    pub = pub_node.create_publisher(String, "robot_description", LATCHED)
    pub.publish(String(data=robot_urdf("paper_leg")))
    r = rig(namespace=ns, robot="")  # no robot configured: takes the topic's robot
    assert r.spin_until(lambda: chain_names(r) == LEG), chain_names(r)
    leg = ros.chains[LEG]
    assert r.node.ik.setup.chain.tip_link == "foot"  # the URDF root and the last link
    solve_known(r, leg, [0.2, -0.3, -0.9])
    solve_known(r, leg, [0.1, 0.1, -0.2], frame_id="leg_base")
    pub.publish(String(data=robot_urdf("gantry")))
    gantry = ros.chains[tuple(RobotModel.load(robot_path("gantry")).chain(
        "gantry_base", "tool").joint_names)]
    assert r.spin_until(lambda: chain_names(r) == tuple(gantry.joint_names))
    solve_known(r, gantry, gantry.mid + 0.1)
    out = r.solve(leg.fk(np.array([0.2, -0.3, -0.9])), frame_id="leg_base")
    assert out.flag is True and "unknown frame" in out.diag["reason"]  # the old robot is gone
    pub_node.destroy_node()


def test_bad_robot_description_message_is_ignored(rig, ros):
    """A malformed robot_description message is logged with its reason and ignored; the current
    robot keeps working, and a good message after the bad ones is still taken."""
    ns = ros.namespace()
    r = rig(namespace=ns, robot="")
    r.description_pub.publish(String(data=robot_urdf("paper_leg")))
    assert r.spin_until(lambda: r.node.ik.setup is not None)
    kept = "robot_description message ignored, keeping robot paper_leg (leg_base -> foot): "
    for xml, words in (("<robot name='broken'><link name='a'>", [kept, "malformed URDF XML"]),
                       ("<robot name='empty'><link name='only'/></robot>",
                        [kept, "base_link and tip_link are both 'only'"])):
        start = len(r.logs)
        r.description_pub.publish(String(data=xml))
        r.wait_for_log(*words, start=start)  # the barrier: the node has handled this message
    assert chain_names(r) == LEG
    solve_known(r, ros.chains[LEG], [0.2, -0.3, -0.9])
    r.description_pub.publish(String(data=robot_urdf("ur5")))
    assert r.spin_until(lambda: chain_names(r)[0] == "shoulder_pan_joint")


def test_robot_parameter_picks_a_bundled_robot(rig, ros):
    """robot=panda loads the bundled Panda-like arm and solves for its hand."""
    r = rig(robot="panda")
    panda = ros.chains[chain_names(r)]
    assert r.node.ik.setup.chain.tip_link == "panda_hand_tcp"
    solve_known(r, panda, panda.mid + 0.2)


def test_robot_description_parameter_with_chain_ends(rig, ros):
    """The robot_description parameter (URDF XML) with base_link and tip_link cuts that chain."""
    r = rig(robot_description=robot_urdf("ur5"), base_link="base_link", tip_link="wrist_3_link")
    chain = RobotModel.load(robot_path("ur5")).chain("base_link", "wrist_3_link")
    assert r.node.ik.setup.chain.tip_link == "wrist_3_link"
    T = chain.fk(np.array([0.3, -1.2, 1.4, -1.8, -1.57, 0.2]))
    out = r.solve(T)
    assert out.flag is False
    assert_reaches(chain, out.setpoints[-1].position, T, 2e-5, 1e-4)


def test_urdf_path_parameter(rig, ros):
    """urdf_path loads a URDF file; empty chain ends default to the root and the last link before a
    branch."""
    r = rig(urdf_path=robot_path("paper_leg"))
    assert chain_names(r) == LEG
    solve_known(r, ros.chains[LEG], [-0.2, 0.4, -1.2])


@pytest.mark.parametrize("overrides, words", [
    ({"robot": "r2d2"}, ["robot", "r2d2"]),
    ({"robot": "ur5", "tip_link": "no_such_link"}, ["no_such_link"]),
    ({"urdf_path": "/no/such/file.urdf"}, ["not found"]),
    ({"mode": "teleport"}, ["mode"]),
    ({"metric": "bogus"}, ["metric"]),
    ({"robot": "ur5", "initial_positions": [0.0, 0.0]}, ["initial_positions"]),
    ({"robot": "ur5", "command_out_type": "twist"}, ["command_out_type", "trajectory"]),
    ({"robot": "ur5", "command_out_topic": "1bad topic"}, ["command_out_topic", "not a topic"]),
    ({"robot": "ur5", "command_out_topic": ""}, ["command_out_topic"]),
])
def test_bad_startup_configuration_raises_a_clear_error(ros, overrides, words):
    """A bad configuration at startup raises ValueError whose message names the problem."""
    from rclpy.parameter import Parameter

    with pytest.raises(ValueError) as err:
        BlindSearchIkNode(context=ros.context, namespace=ros.namespace(),
                          parameter_overrides=[Parameter(k, value=v)
                                               for k, v in overrides.items()])
    for word in words:
        assert word in str(err.value)
