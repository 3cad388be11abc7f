"""Controller-ready commands over ROS: the node in process against the mock controllers
(``ros.mock_controller``: Jazzy's acceptance rules, executed as the controller samples them),
command_out_type, command_joints, the limits that can never be silently off, the latched
stop, and the target queue (the harness checks every message it sees, see ros_harness)."""

import numpy as np
import pytest
from rclpy.parameter import Parameter

from blind_search_ik import load_robot
from blind_search_ik.core.kinematics import make_transform
from blind_search_ik.core.robots import TOOL_DOWN, robot_urdf
from blind_search_ik.ros.mock_controller import MockControllerNode
from blind_search_ik.ros.node import BlindSearchIkNode
from core_helpers import ETOL, UR5_HOME, UR5_JOINTS

UR5 = UR5_JOINTS
HOME = list(UR5_HOME)
TOPICS = {"trajectory": "joint_trajectory_controller/joint_trajectory",
          "multi_array": "forward_position_controller/commands"}


def with_controller(rig, ros, kind, joints=UR5, q0=HOME, **params):
    """The node driving a mock controller of ``kind`` (the test kit's ``controller=``), once
    the node has the controller's joint_states."""
    params.setdefault("initial_positions", list(q0))
    # these tests are about the controller's rules: a mock controller starved for over 1 s
    # on a loaded machine would make joint_states stale and pause the motion (that rule has
    # tests of its own in test_ros_joint_states.py)
    params.setdefault("joint_states_timeout", 30.0)
    if tuple(joints) != tuple(load_robot(params.get("robot", "ur5"))[0].joint_names):
        params["command_joints"] = list(joints)
    r = rig(controller=kind, **params)
    return r, r.controller


@pytest.mark.parametrize("mode", ["direct", "servo"])
@pytest.mark.parametrize("robot, q0", [("ur5", HOME), ("panda", None)])
def test_jtc_with_jazzy_defaults_takes_every_message(rig, ros, mode, robot, q0):
    """A 6- and a 7-joint arm, direct and servo: the mock JTC (Jazzy's defaults) rejects
    nothing, and the arm ends at rest, FK-true, at each of two targets."""
    chain = load_robot(robot)[0]
    q0 = list(chain.mid if q0 is None else q0)
    r, controller = with_controller(rig, ros, "trajectory", chain.joint_names, q0, robot=robot,
                                    mode=mode, velocity_limit_scale=0.5)
    rng = np.random.default_rng(3)
    for _ in range(2):
        T = chain.fk(chain.clamp(np.array(q0) + rng.uniform(-0.3, 0.3, chain.n)))
        assert r.solve(T).flag is False
        assert r.settle(T)
    assert controller.rejections == [] and len(controller.accepted) > 0
    r.assert_setpoints_ok()


def test_forward_position_controller_gets_its_joints_in_its_order(rig, ros):
    """multi_array: Float64MultiArray in command_joints order (reversed here), one period's
    cap apart; the mock forward_position_controller rejects nothing and the arm ends FK-true."""
    order = tuple(reversed(UR5))
    r, controller = with_controller(rig, ros, "multi_array", order, HOME)
    chain = ros.chains[UR5]
    T = make_transform(TOOL_DOWN, [0.45, 0.1, 0.35])
    assert r.solve(T).flag is False
    assert r.settle(T)
    assert controller.rejections == []
    last = r.setpoints[-1]
    assert list(last.msg.data) == list(reversed(last.position))


def test_pure_ik_publishes_no_commands(rig, ros):
    """command_out_type none: answers on ik_error (and ik_result), no command topic at all."""
    r = rig(command_out_type="none")
    out = r.solve(make_transform(TOOL_DOWN, [0.45, 0.1, 0.35]))
    assert out.flag is False and out.setpoints == [] and r.commands_sent == 0
    names = dict(r.client.get_topic_names_and_types())
    assert r.ns + "/joint_setpoints" not in names


@pytest.mark.parametrize("names, words", [
    (list(UR5[:5]), ["missing joints", "wrist_3_joint"]),
    (list(UR5) + ["gripper_joint"], ["unknown joints", "gripper_joint"]),
    (list(UR5[:5]) + [UR5[0]], ["missing joints", "repeated joints"]),
])
def test_bad_command_joints_are_rejected_when_set(rig, ros, names, words):
    """command_joints with a missing, unknown or repeated name is refused at set time with the
    reason; the old order stays and the node still solves."""
    r = rig(command_out_type="multi_array", use_joint_states=False)
    results = r.set_params(command_joints=names)
    assert len(results) == 1 and results[0].successful is False
    for word in words:
        assert word in results[0].reason, results[0].reason
    assert r.solve(make_transform(TOOL_DOWN, [0.45, 0.1, 0.35])).flag is False
    with pytest.raises(ValueError, match=words[0]):
        BlindSearchIkNode(context=ros.context, namespace=ros.namespace(),
                          parameter_overrides=[Parameter("robot", value="ur5"),
                                               Parameter("command_joints", value=names)])


def test_command_out_type_and_topic_are_read_only_and_caps_cannot_be_turned_off(rig, ros):
    """command_out_type and command_out_topic are fixed at startup; velocity_limit_scale 0 is
    refused at run time and at start."""
    r = rig()
    for name, value in (("command_out_type", "trajectory"), ("command_out_topic", "other")):
        results = r.set_params(**{name: value})
        assert results[0].successful is False and "read-only" in results[0].reason
    results = r.set_params(velocity_limit_scale=0.0)
    assert results[0].successful is False and "(0, 1]" in results[0].reason
    out = r.solve(make_transform(TOOL_DOWN, [0.45, 0.1, 0.35]))
    assert out.flag is False and type(out.setpoints[-1].msg).__name__ == "JointState"
    with pytest.raises(ValueError, match=r"velocity_limit_scale must be in \(0, 1\]"):
        BlindSearchIkNode(context=ros.context, namespace=ros.namespace(),
                          parameter_overrides=[Parameter("robot", value="ur5"),
                                               Parameter("velocity_limit_scale", value=0.0)])


def test_a_joint_without_a_velocity_limit_is_refused_until_one_is_set(rig, ros):
    """A URDF joint with velocity="0" has no cap: every target is refused, naming the joint,
    until default_velocity_limit gives it one; then targets are solved within it."""
    xml = robot_urdf("ur5").replace('velocity="3.2"', 'velocity="0"', 1)
    assert xml != robot_urdf("ur5")
    r = rig(robot="", robot_description=xml, base_link="base_link", tip_link="tool0")
    out = r.solve(make_transform(TOOL_DOWN, [0.45, 0.1, 0.35]))
    assert out.flag is True and "have no velocity limit in the URDF" in out.diag["reason"]
    assert out.setpoints == []
    assert r.set_params(default_velocity_limit=1.0)[0].successful
    assert r.solve(make_transform(TOOL_DOWN, [0.45, 0.1, 0.34])).flag is False


def test_stop_latches_until_start(rig, ros):
    """~/stop latches: the next target is refused ("stopped"), with its flag; ~/start takes
    targets again."""
    r = rig(initial_positions=HOME)
    assert r.stop().endswith("targets are refused until ~/start")
    out = r.solve(make_transform(TOOL_DOWN, [0.45, 0.1, 0.35]))
    assert out.flag is True and out.diag["reason"].startswith("stopped")
    assert r.start_targets() == "targets are taken again"
    assert r.solve(make_transform(TOOL_DOWN, [0.45, 0.1, 0.35])).flag is False


def test_a_burst_of_100_targets_gets_100_results(rig, ros):
    """target_pose is reliable and 100 deep: 100 targets published at once get 100 ik_result
    messages (the newest solved, the others PREEMPTED), none lost."""
    from core_helpers import require_interfaces
    require_interfaces()
    r = rig(command_out_type="none", initial_positions=HOME)
    stamps = [r.send(make_transform(TOOL_DOWN, [0.45, 0.1, 0.35 - 0.0005 * i]))
              for i in range(100)]
    assert r.spin_until(lambda: len(r.results) >= 100)
    from blind_search_ik.ros.conversions import stamp_text
    got = sorted(stamp_text(m.header.stamp) for m in r.results)
    assert got == sorted(stamps)


def test_qos_of_target_pose_is_one_standard_override_away(rig, ros):
    """rclpy's QoS overrides reach the target_pose subscription (best effort on request)."""
    from rclpy.qos import ReliabilityPolicy
    ns = ros.namespace()
    key = f"qos_overrides.{ns}/target_pose.subscription.reliability"
    r = rig(namespace=ns, **{key: "best_effort"})
    assert r.node._target_sub.qos_profile.reliability == ReliabilityPolicy.BEST_EFFORT
    plain = rig()
    assert plain.node._target_sub.qos_profile.reliability == ReliabilityPolicy.RELIABLE
    assert plain.node._target_sub.qos_profile.depth == 100
