"""A stand-in for a ros2_control controller plus perfect hardware, on real ROS topics.

:class:`MockControllerNode` subscribes where the stock Jazzy controller would,
applies that controller's acceptance rules and execution (the ROS-free models of
:mod:`..app.jtc`), and publishes the resulting ``joint_states`` at
``update_rate``, as joint_state_broadcaster would on hardware that follows its
command exactly:

* ``trajectory``: joint_trajectory_controller, ``<controller_name>/joint_trajectory``
  (trajectory_msgs/JointTrajectory);
* ``multi_array``: forward_command_controller, ``<controller_name>/commands``
  (std_msgs/Float64MultiArray);
* ``joint_state``: position setpoints by name on ``joint_setpoints``
  (sensor_msgs/JointState).

Every rejection is logged with the controller's own wording (ERROR; WARN for
forward_command_controller's non-finite drop), kept in :attr:`rejections` and
published on ``~/rejections`` (std_msgs/String, reliable, depth 100). The node
is named ``controller_name``, so ``~/`` is the controller's own namespace, as in
ros2_control.
"""

from __future__ import annotations

from rclpy.node import Node
from rclpy.qos import QoSProfile, ReliabilityPolicy
from sensor_msgs.msg import JointState
from std_msgs.msg import Float64MultiArray, String
from trajectory_msgs.msg import JointTrajectory as JointTrajectoryMsg

from ..app.jtc import (ForwardCommandModel, JointStateModel, JointTrajectory, JtcModel,
                       JtcRules, TrajectoryPoint)

KINDS = ("trajectory", "multi_array", "joint_state")
DEFAULT_NAMES = {"trajectory": "joint_trajectory_controller",
                 "multi_array": "forward_position_controller", "joint_state": "mock_controller"}
WARN_TEXTS = ("Non-finite value received. Dropping message",)


def seconds(stamp) -> float:
    """A builtin_interfaces Time or Duration in [s]."""
    return stamp.sec + stamp.nanosec * 1e-9


def trajectory_of(msg: JointTrajectoryMsg) -> JointTrajectory:
    """A trajectory_msgs/JointTrajectory as the model's :class:`JointTrajectory`."""
    points = tuple(TrajectoryPoint(tuple(p.positions), tuple(p.velocities),
                                   tuple(p.accelerations), tuple(p.effort),
                                   seconds(p.time_from_start)) for p in msg.points)
    return JointTrajectory(tuple(msg.joint_names), points, seconds(msg.header.stamp))


class MockControllerNode(Node):
    """One controller of ``type`` on ``joints``, with perfect hardware behind it.

    Args:
        type: ``trajectory``, ``multi_array`` or ``joint_state``.
        joints: the controller's joints, in order (``n`` names).
        initial_positions: ``(n,)`` [rad or m] (default zeros).
        update_rate: the controller's update and joint_states rate [Hz].
        controller_name: the node's name and topic prefix (default by type:
            :data:`DEFAULT_NAMES`).
        allow_partial_joints_goal, allow_nonzero_velocity_at_trajectory_end: JTC's
            parameters (Jazzy defaults False).
        has_velocity_state: the hardware reports velocities (if False, JTC starts
            each message from zero velocity and joint_states carry none).
        angle_wraparound: ``(n,)`` True for continuous joints (JTC reads it from the
            URDF), or None.
        **node_kwargs: passed to ``rclpy.node.Node`` (``namespace``, ``context``, ...).

    Attributes:
        rejections: the text of every rejected message, in order.
        accepted: ``(receipt time [s], message)`` of every accepted message.
        model: the ROS-free model (:class:`JtcModel`, :class:`ForwardCommandModel`
            or :class:`JointStateModel`).
    """

    def __init__(self, type: str = "trajectory", joints=(), initial_positions=None,
                 update_rate: float = 100.0, controller_name: str = "",
                 allow_partial_joints_goal: bool = False,
                 allow_nonzero_velocity_at_trajectory_end: bool = False,
                 has_velocity_state: bool = True, angle_wraparound=None, **node_kwargs):
        if type not in KINDS:
            raise ValueError(f"type must be one of {', '.join(KINDS)}, got {type!r}")
        if not joints:
            raise ValueError("joints must name at least one joint")
        if not update_rate > 0.0:
            raise ValueError(f"update_rate must be > 0 Hz, got {update_rate}")
        super().__init__(controller_name or DEFAULT_NAMES[type], **node_kwargs)
        self.kind, self.joints = type, tuple(joints)
        self.has_velocity_state = bool(has_velocity_state)
        q0 = [0.0] * len(self.joints) if initial_positions is None else list(initial_positions)
        self.model = self._make_model(q0, update_rate, allow_partial_joints_goal,
                                      allow_nonzero_velocity_at_trajectory_end, angle_wraparound)
        self.rejections, self.accepted = [], []
        self._seen_rejections = self._seen_accepted = 0
        self._stored = None  # (receipt time, message) the model stored last
        self._rejection_pub = self.create_publisher(
            String, "~/rejections", QoSProfile(depth=100, reliability=ReliabilityPolicy.RELIABLE))
        self._state_pub = self.create_publisher(JointState, "joint_states", 10)
        self.command_topic = self._subscribe()
        self._timer = self.create_timer(1.0 / update_rate, self._tick)

    def _make_model(self, q0, rate, partial, nonzero_end, wrap):
        if self.kind == "trajectory":
            rules = JtcRules(self.joints, allow_partial_joints_goal=partial,
                             allow_nonzero_velocity_at_trajectory_end=nonzero_end)
            return JtcModel(rules, q0, update_rate=rate,
                            has_velocity_state=self.has_velocity_state, angle_wraparound=wrap)
        if self.kind == "multi_array":
            return ForwardCommandModel(self.joints, q0)
        return JointStateModel(self.joints, q0)

    def _subscribe(self) -> str:
        """Subscribe the command topic of this type (reliable, depth 10); returns its name."""
        qos = QoSProfile(depth=10, reliability=ReliabilityPolicy.RELIABLE)
        name = self.get_name()
        topic, msg_type = {"trajectory": (f"{name}/joint_trajectory", JointTrajectoryMsg),
                           "multi_array": (f"{name}/commands", Float64MultiArray),
                           "joint_state": ("joint_setpoints", JointState)}[self.kind]
        self._command_sub = self.create_subscription(msg_type, topic, self._on_command, qos)
        return self._command_sub.topic_name

    def clock_seconds(self) -> float:
        """The node clock [s]."""
        return self.get_clock().now().nanoseconds * 1e-9

    def _on_command(self, msg) -> None:
        t = self.clock_seconds()
        if self.kind == "trajectory":
            error = self.model.receive(trajectory_of(msg), t)
        elif self.kind == "multi_array":
            error = self.model.receive(list(msg.data), t)
        else:
            error = self.model.receive(list(msg.name), list(msg.position), t)
        if not error:
            self._stored = (t, msg)
        self._sync()

    def _tick(self) -> None:
        """One controller update, then joint_states of the state now."""
        t = self.get_clock().now()
        self.model.update(t.nanoseconds * 1e-9)
        self._sync()
        q, v, _ = self.model.state(t.nanoseconds * 1e-9)
        msg = JointState(name=list(self.joints), position=[float(x) for x in q])
        if self.has_velocity_state:
            msg.velocity = [float(x) for x in v]
        msg.header.stamp = t.to_msg()
        self._state_pub.publish(msg)

    def _sync(self) -> None:
        """Log and publish the model's new rejections; record its new acceptances."""
        for text in self.model.rejections[self._seen_rejections:]:
            log = self.get_logger().warning if text in WARN_TEXTS else self.get_logger().error
            log(text)
            self.rejections.append(text)
            self._rejection_pub.publish(String(data=text))
        self._seen_rejections = len(self.model.rejections)
        if self.model.accepted > self._seen_accepted and self._stored is not None:
            self.accepted.append(self._stored)
        self._seen_accepted = self.model.accepted
