"""The mock controller node on real topics (in process, one Context and domain for the module),
and the ``mock-controller`` tool (its --help, and one run as a process)."""

import os
import signal
import subprocess
import sys
import time

import numpy as np
import pytest
from builtin_interfaces.msg import Duration
from rclpy.qos import QoSProfile, ReliabilityPolicy
from sensor_msgs.msg import JointState
from std_msgs.msg import Float64MultiArray, String
from trajectory_msgs.msg import JointTrajectory, JointTrajectoryPoint

from blind_search_ik.core.robots import load_robot
from blind_search_ik.ros.mock_controller import MockControllerNode, seconds

from core_helpers import IMPORT_ROOT, package_env  # noqa: E402
JOINTS = ("j1", "j2", "j3")
RELIABLE = QoSProfile(depth=100, reliability=ReliabilityPolicy.RELIABLE)


def point(positions, tfs, velocities=()):
    return JointTrajectoryPoint(positions=[float(v) for v in positions],
                                velocities=[float(v) for v in velocities],
                                time_from_start=Duration(sec=int(tfs),
                                                         nanosec=int(round(tfs % 1 * 1e9))))


class Rig:
    """A MockControllerNode plus a client: the command publisher, joint_states, rejections."""

    def __init__(self, ros, msg_type, topic, **kwargs):
        self.ros, ns = ros, ros.namespace()
        self.node = MockControllerNode(joints=JOINTS, context=ros.context, namespace=ns,
                                       **kwargs)
        ros.executor.add_node(self.node)
        self.client = ros.plain_node("client", ns)
        self.states, self.rejections = [], []
        self.pub = self.client.create_publisher(msg_type, topic, 10)
        self.subs = [
            self.client.create_subscription(JointState, "joint_states", self.states.append, 1000),
            self.client.create_subscription(String, f"{self.node.get_name()}/rejections",
                                            lambda m: self.rejections.append(m.data), RELIABLE)]
        assert ros.spin_until(lambda: self.pub.get_subscription_count() > 0 and all(
            s.get_publisher_count() > 0 for s in self.subs)), "client did not connect"
        assert self.node.command_topic == f"{ns}/{topic}"

    def wait_for_state(self, q, start=0):
        """Spin until a joint_states message after ``states[start]`` has positions ``q``."""
        assert self.ros.spin_until(lambda: any(np.allclose(m.position, q, atol=1e-12)
                                               for m in self.states[start:])), (
            q, [list(m.position) for m in self.states[-3:]])

    def close(self):
        for node in (self.node, self.client):
            self.ros.executor.remove_node(node)
            node.destroy_node()


@pytest.fixture
def rig(ros):
    made = []

    def start(*args, **kwargs):
        made.append(Rig(ros, *args, **kwargs))
        return made[-1]

    yield start
    for r in made:
        r.close()


def test_trajectory_follows_the_accepted_and_rejects_a_moving_end(rig):
    """JTC's rules on the topic: a valid trajectory runs (joint_states are the model's samples
    at their stamps, pass between start and goal and end at the last point); a moving last
    point is rejected with JTC's text, logged, counted and published, and changes nothing."""
    r = rig(JointTrajectory, "joint_trajectory_controller/joint_trajectory",
            initial_positions=[0.0, 0.5, -0.5])
    goal = [0.4, 0.1, -0.2]
    n0 = len(r.states)
    r.pub.publish(JointTrajectory(joint_names=list(JOINTS), points=[point(goal, 1.0, [0, 0, 0])]))
    assert r.ros.spin_until(lambda: len(r.node.accepted) == 1)
    moving = JointTrajectory(joint_names=list(JOINTS),
                             points=[point([0.0, 0.0, 0.0], 1.0, [0.0, 0.25, 0.0])])
    r.pub.publish(moving)
    text = "Velocity of last trajectory point of joint j2 is not zero: 0.250000000000000"
    assert r.ros.spin_until(lambda: r.rejections == [text]), r.rejections
    assert r.node.rejections == [text] and len(r.node.accepted) == 1
    assert r.node.accepted[0][0] > 0.0 and list(r.node.accepted[0][1].points[0].positions) == goal
    r.wait_for_state(goal, n0)
    seen = [(np.asarray(m.position), np.asarray(m.velocity), m) for m in r.states[n0:]]
    lo, hi = np.minimum([0.0, 0.5, -0.5], goal), np.maximum([0.0, 0.5, -0.5], goal)
    assert all(m.name == list(JOINTS) and len(v) == 3 for _, v, m in seen)
    assert all(np.all(q >= lo - 1e-12) and np.all(q <= hi + 1e-12) for q, _, _ in seen)
    assert any(np.all(np.abs(q - lo) > 1e-6) and np.all(np.abs(q - hi) > 1e-6)
               for q, _, _ in seen), "no sample on the way"
    # each message is the model's state at its own stamp (to the model's float seconds: at
    # ~1.8e9 s a double resolves ~2.4e-7 s, which moves 0.4 rad/s by < 1e-7 rad)
    for q, v, m in seen:
        q_model, v_model, _ = r.node.model.state(seconds(m.header.stamp))
        assert np.allclose(q, q_model, atol=1e-6) and np.allclose(v, v_model, atol=1e-6)


def test_trajectory_without_velocity_state_publishes_no_velocities(rig):
    r = rig(JointTrajectory, "arm_controller/joint_trajectory", controller_name="arm_controller",
            has_velocity_state=False)
    assert r.ros.spin_until(lambda: len(r.states) > 0)
    assert len(r.states[-1].velocity) == 0 and np.all(np.asarray(r.states[-1].position) == 0.0)
    r.pub.publish(JointTrajectory(joint_names=["j1", "j2"], points=[point([1, 1], 1.0)]))
    text = "Joints on incoming trajectory don't match the controller joints."
    assert r.ros.spin_until(lambda: r.rejections == [text])


def test_multi_array_size_mismatch_is_rejected_and_a_right_size_command_is_the_state(rig):
    r = rig(Float64MultiArray, "forward_position_controller/commands", type="multi_array")
    r.pub.publish(Float64MultiArray(data=[1.0, 2.0]))
    text = "command size (2) does not match number of interfaces (3)"
    assert r.ros.spin_until(lambda: r.rejections == [text]), r.rejections
    assert r.node.rejections == [text] and r.node.accepted == []
    assert np.all(np.asarray(r.states[-1].position) == 0.0)
    n0 = len(r.states)
    r.pub.publish(Float64MultiArray(data=[0.3, -0.2, 0.1]))
    r.wait_for_state([0.3, -0.2, 0.1], n0)
    assert len(r.node.accepted) == 1 and r.rejections == [text]


def test_joint_state_type_follows_setpoints_by_name(rig):
    r = rig(JointState, "joint_setpoints", type="joint_state", initial_positions=[1, 2, 3])
    assert r.ros.spin_until(lambda: len(r.states) > 0)
    assert np.all(np.asarray(r.states[-1].position) == [1.0, 2.0, 3.0])
    n0 = len(r.states)
    r.pub.publish(JointState(name=["j3", "j1", "j2"], position=[0.3, 0.1, 0.2]))
    r.wait_for_state([0.1, 0.2, 0.3], n0)
    r.pub.publish(JointState(name=["j1", "j2", "x"], position=[0.0, 0.0, 0.0]))
    assert r.ros.spin_until(lambda: len(r.rejections) == 1)
    assert "unknown joints ['x']" in r.rejections[0] and len(r.node.accepted) == 1


def test_mock_controller_help_lists_its_options():
    proc = subprocess.run([sys.executable, "-m", "blind_search_ik.tools.cli", "mock-controller",
                           "--help"], cwd=IMPORT_ROOT, env=package_env(),
                          capture_output=True, text=True, timeout=60)
    assert proc.returncode == 0, proc.stderr
    for option in ("--type", "trajectory,multi_array,joint_state", "--robot", "--urdf", "--base",
                   "--tip", "--joints", "--initial-positions", "--rate", "--controller-name",
                   "--allow-partial-joints-goal", "--allow-nonzero-velocity-at-trajectory-end",
                   "--no-velocity-state"):
        assert option in proc.stdout, option


def test_the_tool_runs_a_bundled_robot_and_stops_cleanly_on_ctrl_c(ros):
    """As a process: the chain's joints at mid-limits on joint_states, a rejection counted on
    ~/rejections across processes, exit status 0 on SIGINT."""
    chain, _ = load_robot("paper_leg")
    ns = ros.namespace()
    env = package_env(ROS_DOMAIN_ID=str(ros.domain_id))
    proc = subprocess.Popen([sys.executable, "-m", "blind_search_ik.tools.cli", "mock-controller",
                             "--robot", "paper_leg", "--namespace", ns, "--rate", "50"],
                            cwd=IMPORT_ROOT, env=env, stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                            text=True)
    client = ros.plain_node("tool_client", ns)
    try:
        states, rejections = [], []
        client.create_subscription(JointState, "joint_states", states.append, 100)
        client.create_subscription(String, "joint_trajectory_controller/rejections",
                                   lambda m: rejections.append(m.data), RELIABLE)
        pub = client.create_publisher(JointTrajectory,
                                      "joint_trajectory_controller/joint_trajectory", 10)
        assert ros.spin_until(lambda: states and pub.get_subscription_count() > 0, 30.0), \
            proc.stderr.read() if proc.poll() is not None else "no joint_states"
        assert list(states[-1].name) == list(chain.joint_names)
        assert np.allclose(states[-1].position, chain.mid)
        pub.publish(JointTrajectory(joint_names=list(chain.joint_names)))
        assert ros.spin_until(lambda: rejections == ["Empty trajectory received."]), rejections
    finally:
        proc.send_signal(signal.SIGINT)
        out, err = proc.communicate(timeout=30)
        ros.executor.remove_node(client)
        client.destroy_node()
    assert proc.returncode == 0, err
    assert "mock-controller: trajectory" in out and "Empty trajectory received." in err
