"""The ``blind_search_ik`` node: PoseStamped targets in, JointState setpoints, ik_error and
ik_result out, and the ``compute_ik`` service."""

from __future__ import annotations

import sys
import threading

import rclpy
from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus
from geometry_msgs.msg import PoseStamped
from rcl_interfaces.msg import SetParametersResult
from rclpy.callback_groups import MutuallyExclusiveCallbackGroup
from rclpy.exceptions import InvalidHandle, ParameterException
from rclpy.executors import ExternalShutdownException, MultiThreadedExecutor
from rclpy.node import Node
from rclpy.parameter import Parameter
from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy, qos_profile_sensor_data
from sensor_msgs.msg import JointState
from std_msgs.msg import Bool, String

from ..app.controller import IkController
from ..app.robot_setup import initial_joints, load_robot_setup
from . import conversions as conv
from . import params
from . import service

LATCHED = QoSProfile(depth=1, durability=DurabilityPolicy.TRANSIENT_LOCAL,
                     reliability=ReliabilityPolicy.RELIABLE)
TOPIC_SOURCES = ("robot", "robot_description", "urdf_path")
# target_pose queue: deep enough that a burst is received whole, so that every
# message gets its ik_result (the newest still wins: older ones are superseded).
TARGET_DEPTH = 10
# One thread per callback group (parameters, inputs, motion, compute_ik): more
# could not run at once.
EXECUTOR_THREADS = 4


class BlindSearchIkNode(Node):
    """Inverse kinematics by blind search for one serial chain (node ``blind_search_ik``).

    Robot model: the ``robot_description`` parameter (URDF XML), else
    ``urdf_path``, else the bundled robot ``robot``. With none of the three set
    the node starts on the bundled ``DEFAULT_ROBOT`` (ur5), so it is useful with
    no configuration, and subscribes to the ``robot_description`` topic
    (std_msgs/String, TRANSIENT_LOCAL, depth 1): each different message
    replaces the robot (a bad one is logged and ignored). Setting any of the
    three parameters turns the topic off.

    Topics (relative names): ``target_pose`` in (geometry_msgs/PoseStamped,
    depth 10); ``joint_setpoints`` out (sensor_msgs/JointState: chain joint
    names, positions, node-clock stamp); ``ik_error`` out (std_msgs/Bool, one
    per finished target: True failed or rejected, False solved);
    ``ik_result`` out (blind_search_ik_interfaces/IkResult: exactly one per
    ``target_pose`` message, in finishing order, with the target's header,
    an error code, the solution and its errors); ``/diagnostics`` out (one
    status per finished target); ``joint_states`` in (best effort) when
    ``use_joint_states`` is true.

    Service ``compute_ik`` (blind_search_ik_interfaces/ComputeIK): answers an
    IK question with a solver of its own and moves nothing (no setpoint, the
    node's joints unchanged). Without the interface package the node runs
    without ``compute_ik`` and ``ik_result`` and says so once in its log.

    Threads: four callback groups (parameters and robot_description; targets
    and joint_states; solves and servo ticks; compute_ik), so a long solve in
    one never holds up the others on a multi-threaded executor (:func:`main`).

    Targets: the newest wins. A target waiting for the solver, or being
    approached in servo mode, is dropped without a flag when a newer valid one
    arrives (``targets_dropped`` in the diagnostics; PREEMPTED on
    ``ik_result``). An invalid target (NaN, a
    zero quaternion, ``|norm - 1| > 1e-3``, an unknown frame) is rejected at
    once (flag True, error diagnostics, throttled warning) and does not disturb
    the target in progress. A frame other than "" or the base link is resolved
    through the URDF at the current joints (measured with ``use_joint_states``,
    else the last setpoint) when the target arrives. ``mode: direct`` publishes
    only the final solution; ``mode: servo`` streams setpoints at
    ``control_rate`` from the last setpoint along a straight line
    (``motion.ServoRun``). Every setpoint is checked right before publishing
    (finite, within limits, and in servo mode within ``velocity_limit_scale *
    velocity / control_rate`` of the previous one); one that fails is dropped
    and flagged. Parameter changes are validated in the on-set callback and
    take effect before the next solve.
    """

    def __init__(self, **kwargs):
        """Declare the parameters, load the robot and connect the topics.

        Args:
            **kwargs: passed to ``rclpy.node.Node`` (``context``, ``namespace``,
                ``parameter_overrides``, ``cli_args``, ...).

        Raises:
            ValueError: for a bad configuration (the message names the parameter).
        """
        super().__init__("blind_search_ik", **kwargs)
        params.declare(self)
        values = params.current_values(self)
        aliased = params.startup_aliases(values)
        values.update(aliased)
        params.check_node_values(values)
        self._values, self._candidate, self._topic_xml = values, None, None
        self._timer = self._rate = self._js_sub = self._rd_sub = None
        self._timer_lock = threading.Lock()
        self._inputs = MutuallyExclusiveCallbackGroup()  # target_pose, joint_states
        self._motion = MutuallyExclusiveCallbackGroup()  # solves and servo ticks
        self._questions = MutuallyExclusiveCallbackGroup()  # compute_ik
        self._setpoints = self.create_publisher(JointState, "joint_setpoints", 10)
        self._flags = self.create_publisher(Bool, "ik_error", 10)
        self._diag = self.create_publisher(DiagnosticArray, "/diagnostics", 10)
        result_type, srv_type = service.load_interfaces()
        self._results = None
        if result_type is not None:
            self._result_type = result_type
            self._results = self.create_publisher(result_type, "ik_result", 10)
        self._wake = self.create_guard_condition(self._work, callback_group=self._motion)
        self.ik = IkController(load_robot_setup(**self._model_args(values)),
                               params.node_settings(values), params.search_config(values),
                               self._emit_setpoint, self._emit_outcome, self._log,
                               self._emit_result if self._results is not None else None,
                               self._wake.trigger)
        if self._results is not None:
            self.ik.results_wanted = lambda: self._results.get_subscription_count() > 0
        self.compute_ik = None
        if result_type is not None:
            self.compute_ik = service.ComputeIkServer(self, self.ik, srv_type, self._questions)
        else:
            self.get_logger().warning(
                f"the interface package {service.INTERFACE_PACKAGE} does not import "
                f"({srv_type}): the compute_ik service and the ik_result topic are off")
        self._target_sub = self.create_subscription(PoseStamped, "target_pose",
                                                    self._on_target, TARGET_DEPTH,
                                                    callback_group=self._inputs)
        self._apply(values)
        self.add_pre_set_parameters_callback(params.mirror_aliases)
        self.add_on_set_parameters_callback(self._on_set)
        self.add_post_set_parameters_callback(self._post_set)
        if aliased:
            self.set_parameters([Parameter(k, value=v) for k, v in aliased.items()])

    # ------------------------------------------------------------ parameters
    @staticmethod
    def _model_args(values: dict) -> dict:
        return {k: values[k] for k in params.MODEL_PARAMS}

    def _on_set(self, changed: list) -> SetParametersResult:
        """Validate a change; the reason of a rejection names the parameter."""
        values = dict(self._values, **{p.name: p.value for p in changed})
        names = {p.name for p in changed}
        try:
            params.check_node_values(values)
            params.search_config(values)
            params.node_settings(values)
            setup = None
            if names & set(params.MODEL_PARAMS):
                setup = load_robot_setup(**self._model_args(values), topic_xml=self._topic_xml)
            if "initial_positions" in names:
                initial_joints((setup or self.ik.setup).chain, values["initial_positions"])
        except ValueError as exc:
            self.get_logger().warning(f"parameter change refused: {exc}")
            return SetParametersResult(successful=False, reason=str(exc))
        self._candidate = setup
        return SetParametersResult(successful=True)

    def _post_set(self, changed: list) -> None:
        setup, self._candidate = self._candidate, None
        self._apply(dict(self._values, **{p.name: p.value for p in changed}))
        if setup is not None:
            self.ik.install(setup)

    def _apply(self, values: dict) -> None:
        """Take accepted parameter values: controller, timer and optional subscriptions."""
        self._values = values
        self.ik.configure(params.node_settings(values), params.search_config(values))
        with self._timer_lock:
            if self._rate != values["control_rate"]:
                if self._timer is not None:
                    self.destroy_timer(self._timer)
                self._rate = values["control_rate"]
                self._timer = self.create_timer(1.0 / self._rate, self._tick,
                                                callback_group=self._motion)
                if self.ik.servo is None:
                    self._timer.cancel()
        self._js_sub = self._toggle(self._js_sub, values["use_joint_states"], JointState,
                                    "joint_states", self._on_joint_states, qos_profile_sensor_data,
                                    self._inputs)
        if self._js_sub is None:
            self.ik.set_measured(None)
        use_topic = not any(values[k].strip() for k in TOPIC_SOURCES)
        self._rd_sub = self._toggle(self._rd_sub, use_topic, String, "robot_description",
                                    self._on_description, LATCHED)
        self._topic_xml = self._topic_xml if use_topic else None

    def _toggle(self, sub, wanted: bool, msg_type, topic: str, callback, qos, group=None):
        """Create or destroy an optional subscription; returns it (or None)."""
        if wanted and sub is None:
            return self.create_subscription(msg_type, topic, callback, qos,
                                            callback_group=group)
        if not wanted and sub is not None:
            self.destroy_subscription(sub)
            return None
        return sub

    # ------------------------------------------------------------ inputs
    def _on_description(self, msg: String) -> None:
        if msg.data == self._topic_xml:
            return
        try:
            setup = load_robot_setup(**self._model_args(self._values), topic_xml=msg.data)
        except ValueError as exc:
            self.get_logger().error(f"robot_description message ignored, keeping robot "
                                    f"{self.ik.setup.label}: {exc}")
            return
        self._topic_xml = msg.data
        self.ik.install(setup)

    def _on_joint_states(self, msg: JointState) -> None:
        positions, problem = conv.joint_positions(msg, self.ik.setup.chain.joint_names)
        if problem:
            self.get_logger().warning(f"joint_states message ignored: {problem}",
                                      throttle_duration_sec=2.0)
            return
        self.ik.set_measured(positions)

    def _on_target(self, msg: PoseStamped) -> None:
        """Take a target and every one queued behind it (a burst in one go: the newest is
        left pending, the others are superseded at once)."""
        while msg is not None:  # the controller wakes _work when it queues one
            T, problem = conv.target_matrix(msg)
            info = {"frame_id": msg.header.frame_id,
                    "target_stamp": conv.stamp_text(msg.header.stamp)}
            self.ik.submit(T, msg.header.frame_id, info, problem, tag=msg.header)
            msg = self._take_queued(self._target_sub)

    @staticmethod
    def _take_queued(sub):
        """The next message already waiting on ``sub``, or None (never blocks)."""
        try:
            with sub.handle:
                got = sub.handle.take_message(sub.msg_type, sub.raw)
        except InvalidHandle:
            return None
        return None if got is None else got[0]

    def _work(self) -> None:
        if self.ik.work():
            with self._timer_lock:
                self._timer.reset()

    def _tick(self) -> None:
        if not self.ik.tick():
            with self._timer_lock:
                if self.ik.servo is None:
                    self._timer.cancel()

    # ------------------------------------------------------------ outputs
    def _emit_setpoint(self, names, q) -> None:
        self._setpoints.publish(conv.joint_state(names, q, self.get_clock().now().to_msg()))

    def _emit_outcome(self, ok: bool, rejected: bool, reason: str, values: dict) -> None:
        """Publish a finished target's error flag and diagnostics; log a failure."""
        self._flags.publish(Bool(data=not ok))
        level = DiagnosticStatus.OK if ok else (
            DiagnosticStatus.ERROR if rejected else DiagnosticStatus.WARN)
        self._diag.publish(conv.diagnostics(
            self.get_clock().now().to_msg(), f"{self.get_fully_qualified_name()}: ik",
            self.ik.setup.label, level, reason, values))
        if not ok:
            self.get_logger().warning(f"target in frame {values['frame_id']!r} "
                                      f"{values['outcome']}: {reason}", throttle_duration_sec=1.0)

    def _emit_result(self, header, outcome) -> None:
        """Publish a finished target's IkResult (its header verbatim)."""
        self._results.publish(service.ik_result(self._result_type, header, outcome))

    def _log(self, level: str, text: str) -> None:
        getattr(self.get_logger(), level)(text)


def main(args=None) -> int:
    """Run the node on a multi-threaded executor until Ctrl-C (console script
    ``blind_search_ik_node``).

    Returns:
        0, or 1 for a configuration error (printed to stderr).
    """
    rclpy.init(args=args)
    node = executor = None
    try:
        node = BlindSearchIkNode()
        executor = MultiThreadedExecutor(num_threads=EXECUTOR_THREADS)
        executor.add_node(node)
        executor.spin()
    except (KeyboardInterrupt, ExternalShutdownException):
        pass
    except (ValueError, ParameterException) as exc:
        print(f"blind_search_ik_node: configuration error: {exc}", file=sys.stderr)
        return 1
    finally:
        if executor is not None:
            executor.shutdown()
        if node is not None:
            node.destroy_node()
        rclpy.try_shutdown()
    return 0


if __name__ == "__main__":
    sys.exit(main())
