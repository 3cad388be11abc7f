"""Controller-ready commands: command_out_type, command_out_topic, command_joints, and the
velocity caps on every command of every type (the harness checks each one it sees)."""

import numpy as np
import pytest
from rclpy.parameter import Parameter

from blind_search_ik.core.kinematics import make_transform
from blind_search_ik.core.robots import TOOL_DOWN
from blind_search_ik.ros.node import BlindSearchIkNode
from setpoint_checks import assert_reaches

UR5 = ("shoulder_pan_joint", "shoulder_lift_joint", "elbow_joint", "wrist_1_joint",
       "wrist_2_joint", "wrist_3_joint")
HOME = [0.0, -1.57, 1.57, -1.57, -1.57, 0.0]
ETOL, OTOL = 2e-5, 1e-4


def reached(r, chain, T):
    """True once the newest command's tip is within the position tolerance of ``T``."""
    return bool(r.setpoints) and bool(np.linalg.norm(
        chain.fk(np.array(r.setpoints[-1].position))[:3, 3] - T[:3, 3]) <= ETOL)


def test_direct_trajectory_is_one_point_whose_time_covers_the_move(rig, ros):
    """In direct mode a far solution goes out as one JointTrajectory on command_out_topic: stamp
    zero, the chain's joint names, one point at rest whose time_from_start is 1.5 x the slowest
    joint's time at velocity_limit_scale x its URDF velocity (the cubic peak stays at the cap)."""
    r = rig(command_out_type="trajectory", command_out_topic="arm_controller/joint_trajectory",
            velocity_limit_scale=0.5)
    chain = ros.chains[UR5]
    T = make_transform(TOOL_DOWN, [0.45, 0.1, 0.35])
    out = r.solve(T)
    assert out.flag is False and len(out.setpoints) == 1
    cmd = out.setpoints[0]
    msg = cmd.msg
    assert (msg.header.stamp.sec, msg.header.stamp.nanosec) == (0, 0)
    assert tuple(msg.joint_names) == UR5 and len(msg.points) == 1
    assert list(msg.points[0].velocities) == [0.0] * 6
    expected = 1.5 * np.max(np.abs(np.array(cmd.position) - chain.mid) / (chain.velocity * 0.5))
    assert expected > 0.1 and cmd.time_from_start == pytest.approx(expected, abs=1e-9)
    assert_reaches(chain, cmd.position, T, ETOL, OTOL)
    T2 = make_transform(TOOL_DOWN, [0.45, 0.1, 0.349])  # a 1 mm move: at least one period
    out = r.solve(T2)
    assert out.flag is False and len(out.setpoints) == 1
    assert out.setpoints[0].time_from_start >= 1.0 / 50.0 - 1e-9


def test_servo_trajectory_points_carry_the_step_velocity(rig, ros):
    """In servo mode each command is one trajectory point one control period ahead, with the
    step's velocity (zero on the last), all within the caps; the last reaches the target."""
    r = rig(mode="servo", command_out_type="trajectory", velocity_limit_scale=0.1,
            initial_positions=HOME)
    chain = ros.chains[UR5]
    T = make_transform(TOOL_DOWN, chain.fk(np.array(HOME))[:3, 3] + [0.0, -0.04, -0.02])
    assert r.solve(T).flag is False
    assert r.spin_until(lambda: reached(r, chain, T))
    cmds = r.setpoints
    assert len(cmds) >= 5
    prev = np.array(HOME)
    for i, cmd in enumerate(cmds):
        q = np.array(cmd.position)
        assert cmd.time_from_start == pytest.approx(0.02, abs=1e-9)
        expected = np.zeros(6) if i == len(cmds) - 1 else (q - prev) / 0.02
        assert np.allclose(cmd.velocity, expected, atol=1e-9), i
        prev = q
    assert_reaches(chain, cmds[-1].position, T, ETOL, OTOL)


def test_multi_array_in_command_joints_order(rig, ros):
    """multi_array sends Float64MultiArray positions in command_joints order (here reversed), in
    capped steps for a far target; the last one, put back in chain order, reaches the target."""
    order = list(reversed(UR5))
    r = rig(command_out_type="multi_array", command_out_topic="forward_position_controller/"
            "commands", command_joints=order)
    chain = ros.chains[UR5]
    T = make_transform(TOOL_DOWN, [0.45, 0.1, 0.35])
    out = r.solve(T)
    assert out.flag is False
    assert len(out.setpoints) > 2  # far from mid-limits: several capped steps
    last = out.setpoints[-1]
    assert list(last.msg.data) == list(reversed(last.position))
    assert_reaches(chain, last.position, T, ETOL, OTOL)


@pytest.mark.parametrize("kind", ["joint_state", "trajectory", "multi_array"])
def test_caps_off_sends_one_command_per_direct_target(rig, ros, kind):
    """velocity_limit_scale 0 turns the caps off: a far direct solution is one command of any
    type (trajectory: one period ahead)."""
    r = rig(command_out_type=kind, velocity_limit_scale=0.0)
    T = make_transform(TOOL_DOWN, [0.45, 0.1, 0.35])
    out = r.solve(T)
    assert out.flag is False and len(out.setpoints) == 1
    if kind == "trajectory":
        assert out.setpoints[0].time_from_start == pytest.approx(0.02, abs=1e-9)
    assert_reaches(ros.chains[UR5], out.setpoints[0].position, T, ETOL, OTOL)


@pytest.mark.parametrize("names, words", [
    (list(UR5[:5]), ["missing joints", "wrist_3_joint"]),
    (list(UR5) + ["gripper_joint"], ["unknown joints", "gripper_joint"]),
    (list(UR5[:5]) + [UR5[0]], ["missing joints", "repeated joints"]),
])
def test_bad_command_joints_are_rejected_when_set(rig, ros, names, words):
    """command_joints with a missing, unknown or repeated name is refused at set time with the
    reason; the old order stays and the node still solves."""
    r = rig(command_out_type="multi_array")
    results = r.set_params(command_joints=names)
    assert len(results) == 1 and results[0].successful is False
    for word in words:
        assert word in results[0].reason, results[0].reason
    assert r.solve(make_transform(TOOL_DOWN, [0.45, 0.1, 0.35])).flag is False
    with pytest.raises(ValueError, match=words[0]):
        BlindSearchIkNode(context=ros.context, namespace=ros.namespace(),
                          parameter_overrides=[Parameter("robot", value="ur5"),
                                               Parameter("command_joints", value=names)])


def test_command_out_type_and_topic_are_read_only(rig, ros):
    """command_out_type and command_out_topic are fixed at startup (as in moveit_servo): a
    change is refused with the reason, and the commands keep their type."""
    r = rig(velocity_limit_scale=0.0)
    for name, value in (("command_out_type", "trajectory"), ("command_out_topic", "other")):
        results = r.set_params(**{name: value})
        assert results[0].successful is False and "read-only" in results[0].reason
    out = r.solve(make_transform(TOOL_DOWN, [0.45, 0.1, 0.35]))
    assert out.flag is False and type(out.setpoints[-1].msg).__name__ == "JointState"
