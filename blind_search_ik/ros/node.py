"""The ``blind_search_ik`` node: PoseStamped targets in, controller commands, ik_error and
ik_result out, the ``compute_ik`` and ``~/stop`` services."""

from __future__ import annotations

import gc
import sys
import threading

import rclpy
from rclpy.serialization import deserialize_message
from geometry_msgs.msg import PoseStamped
from rcl_interfaces.msg import SetParametersResult
from rclpy.callback_groups import MutuallyExclusiveCallbackGroup
from rclpy.exceptions import InvalidHandle, ParameterException
from rclpy.executors import ExternalShutdownException
from rclpy.impl.implementation_singleton import rclpy_implementation as _rclpy
from rclpy.node import Node
from rclpy.parameter import Parameter
from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy, qos_profile_sensor_data
from sensor_msgs.msg import JointState
from std_msgs.msg import Bool, String
from std_srvs.srv import Trigger

from ..app.commands import command_order
from ..app.controller import NO_MODEL, IkController
from ..app.robot_setup import initial_joints, load_robot_setup
from ..core.text import cut
from ..core.urdf import MAX_URDF_CHARS
from . import conversions as conv
from . import params
from . import service
from .commands import MESSAGE_TYPES, command_message
from .diagnostics import DiagnosticsTask
from .executor import GroupExecutor

LATCHED = QoSProfile(depth=1, durability=DurabilityPolicy.TRANSIENT_LOCAL,
                     reliability=ReliabilityPolicy.RELIABLE)
# target_pose queue: deep enough that a burst is received whole, so that every
# message gets its ik_result (the newest still wins: older ones are superseded).
TARGET_DEPTH = 10
# Best effort accepts both best-effort and reliable publishers (teleop often uses best effort).
TARGET_QOS = QoSProfile(depth=TARGET_DEPTH, reliability=ReliabilityPolicy.BEST_EFFORT)
TOPIC_SOURCES = ("robot", "robot_description", "urdf_path")


class BlindSearchIkNode(Node):
    """Inverse kinematics by blind search for one serial chain (node ``blind_search_ik``).

    Robot model: the ``robot_description`` parameter (URDF XML), else
    ``urdf_path``, else the bundled robot ``robot``. With none of the three set
    there is no robot: the node subscribes to the ``robot_description`` topic
    (std_msgs/String, TRANSIENT_LOCAL, depth 1) and refuses every target
    (flag raised, reason "no robot model yet") until a URDF arrives; each
    different message replaces the robot (a bad one is logged and ignored).
    Setting any of the three parameters turns the topic off.

    Topics (relative names): ``target_pose`` in (geometry_msgs/PoseStamped,
    depth 10, best effort: reliable publishers connect too); the commands out
    on ``command_out_topic`` as ``command_out_type`` (``ros.commands``);
    ``ik_error`` out (std_msgs/Bool, one per finished target: True failed,
    rejected or stopped, False solved); ``ik_result`` out
    (blind_search_ik_interfaces/IkResult: exactly one per ``target_pose``
    message, in finishing order, with the target's header, an error code
    (``app.outcomes``), the solution and its errors); ``/diagnostics`` out (one
    status per second, ``ros.diagnostics``); ``joint_states`` in (best effort)
    when ``use_joint_states`` is true. Service ``~/stop`` (std_srvs/Trigger).

    Service ``compute_ik`` (blind_search_ik_interfaces/ComputeIK): answers an
    IK question with a solver of its own and moves nothing (no command, the
    node's joints unchanged). Without the interface package the node runs
    without ``compute_ik`` and ``ik_result`` and says so once in its log.

    Threads: four mutually exclusive callback groups (parameters,
    robot_description and the 1 Hz status; targets, joint_states and
    ``~/stop``; solves and control ticks; compute_ik), so a long solve in one
    never holds up the others on a multi-threaded executor (:func:`main`).
    Every callback that touches the controller takes its lock
    (``IkController.lock``) only for short sections: the solves run outside
    it, and compute_ik only takes a snapshot.

    Targets: the newest wins. A target waiting for the solver, or being
    approached, is dropped without a flag when a newer valid one arrives
    (``targets_dropped``; PREEMPTED on ``ik_result``). An invalid target (NaN, a zero quaternion, ``|norm
    - 1| > 1e-3``, an unknown frame) is rejected at once (flag True,
    throttled warning) and does not disturb the target in progress. A frame
    other than "" or the base link is resolved through the URDF at the
    current joints when the target arrives. No command asks a joint to move
    faster than ``velocity_limit_scale`` x its URDF limit (``app.commands``);
    every command is checked right before publishing and one that fails is
    dropped and flagged. Parameter changes are validated in the on-set
    callback and take effect before the next solve.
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
        for warning in params.alias_conflicts(values):
            self.get_logger().warning(warning)
        aliased = params.startup_aliases(values)
        values.update(aliased)
        params.check_node_values(values)
        self._values, self._candidate, self._topic_xml = values, None, None
        self._timer = self._rate = self._js_sub = self._rd_sub = None
        self._commands, self._command_kind = None, None
        self._timer_lock = threading.Lock()
        self._inputs = MutuallyExclusiveCallbackGroup()  # target_pose, joint_states, ~/stop
        self._motion = MutuallyExclusiveCallbackGroup()  # solves and control ticks
        self._questions = MutuallyExclusiveCallbackGroup()  # compute_ik
        self._flags = self.create_publisher(Bool, "ik_error", 10)
        result_type, srv_type = service.load_interfaces()
        self._results = None
        if result_type is not None:
            self._result_type = result_type
            self._results = self.create_publisher(result_type, "ik_result", 10)
        setup = load_robot_setup(**self._model_args(values))
        if setup is not None:
            command_order(setup.chain.joint_names, values["command_joints"])
        self._wake = self.create_guard_condition(self._work, callback_group=self._motion)
        self.ik = IkController(setup, params.node_settings(values), params.search_config(values),
                               self._emit_setpoint, self._emit_outcome, self._log,
                               self._emit_result if self._results is not None else None,
                               self._wake.trigger,
                               clock=lambda: self.get_clock().now().nanoseconds * 1e-9)
        if self._results is not None:
            self.ik.results_wanted = self._results_wanted
        self.compute_ik = None
        if result_type is not None:
            self.compute_ik = service.ComputeIkServer(self, self.ik, srv_type, self._questions)
        else:
            self.get_logger().warning(
                f"the interface package {service.INTERFACE_PACKAGE} does not import "
                f"({srv_type}): the compute_ik service and the ik_result topic are off")
        self._target_sub = self.create_subscription(PoseStamped, "target_pose",
                                                    self._on_target, TARGET_QOS,
                                                    callback_group=self._inputs)
        self.create_service(Trigger, "~/stop", self._on_stop, callback_group=self._inputs)
        self.diagnostics = DiagnosticsTask(self, self.ik, self._problem)
        self._apply(values)
        self.add_pre_set_parameters_callback(params.mirror_aliases)
        self.add_on_set_parameters_callback(self._on_set)
        self.add_post_set_parameters_callback(self._post_set)
        if aliased:
            self.set_parameters([Parameter(k, value=v) for k, v in aliased.items()])

    @property
    def worker_groups(self) -> tuple:
        """The callback groups that must run off the thread serving parameters and inputs:
        solves and control ticks, and compute_ik (:class:`executor.GroupExecutor`)."""
        return (self._motion, self._questions)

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
            candidate, setup = None, self.ik.setup
            if names & set(params.MODEL_PARAMS):
                setup = load_robot_setup(**self._model_args(values), topic_xml=self._topic_xml)
                candidate = (setup,)
            if setup is not None and "initial_positions" in names:
                initial_joints(setup.chain, values["initial_positions"])
            if setup is not None and (candidate or "command_joints" in names):
                command_order(setup.chain.joint_names, values["command_joints"])
        except ValueError as exc:
            self.get_logger().warning(f"parameter change refused: {exc}")
            return SetParametersResult(successful=False, reason=str(exc))
        self._candidate = candidate
        return SetParametersResult(successful=True)

    def _post_set(self, changed: list) -> None:
        candidate, self._candidate = self._candidate, None
        self._apply(dict(self._values, **{p.name: p.value for p in changed}))
        if candidate is not None:
            self.ik.install(candidate[0])

    def _apply(self, values: dict) -> None:
        """Take accepted parameter values: controller, timer and optional subscriptions."""
        self._values = values
        self.ik.configure(params.node_settings(values), params.search_config(values))
        if self._commands is None:  # command_out_type and _topic are read-only
            kind = (values["command_out_type"], values["command_out_topic"].strip())
            self._commands = self.create_publisher(MESSAGE_TYPES[kind[0]], kind[1], 10)
            self._command_kind = kind
        with self._timer_lock:
            if self._rate != values["control_rate"]:
                if self._timer is not None:
                    self.destroy_timer(self._timer)
                self._rate = values["control_rate"]
                self._timer = self.create_timer(1.0 / self._rate, self._tick,
                                                callback_group=self._motion)
                if self.ik.motion is None:
                    self._timer.cancel()
        self._js_sub = self._toggle(self._js_sub, values["use_joint_states"], JointState,
                                    "joint_states", self._on_joint_states, qos_profile_sensor_data,
                                    self._inputs)
        if self._js_sub is None:
            self.ik.set_measured(None)
        use_topic = not any(values[k].strip() for k in TOPIC_SOURCES)
        self._rd_sub = self._toggle(self._rd_sub, use_topic, String, "robot_description",
                                    self._on_description_bytes, LATCHED,
                                    raw=True)
        self._topic_xml = self._topic_xml if use_topic else None

    def _toggle(self, sub, wanted: bool, msg_type, topic: str, callback, qos, group=None,
                raw: bool = False):
        """Create or destroy an optional subscription; returns it (or None)."""
        if wanted and sub is None:
            return self.create_subscription(msg_type, topic, callback, qos,
                                            callback_group=group, raw=raw)
        if not wanted and sub is not None:
            self.destroy_subscription(sub)
            return None
        return sub

    # ------------------------------------------------------------ inputs
    def _results_wanted(self) -> bool:
        """True while someone subscribes to ik_result (False once the context is gone)."""
        return self._quietly(lambda: self._results.get_subscription_count() > 0, False)

    def _on_description_bytes(self, data: bytes) -> None:
        """A serialized robot_description: refuse a text too long to be a URDF before it is
        turned into a Python string (that alone takes most of a second for 50 MB)."""
        if len(data) > 4 * MAX_URDF_CHARS:  # UTF-8: at most 4 bytes per character
            keeping = self.ik.setup.label if self.ik.setup is not None else "none"
            self.get_logger().error(
                f"robot_description message ignored, keeping robot {keeping}: URDF is at "
                f"least {len(data) // 4} characters long ({len(data)} bytes); at most "
                f"{MAX_URDF_CHARS} are accepted")
            return
        self._on_description(deserialize_message(data, String))

    def _on_description(self, msg: String) -> None:
        if msg.data == self._topic_xml:
            return
        try:
            setup = load_robot_setup(**self._model_args(self._values), topic_xml=msg.data)
        except ValueError as exc:
            keeping = self.ik.setup.label if self.ik.setup is not None else "none"
            self.get_logger().error(f"robot_description message ignored, keeping robot "
                                    f"{keeping}: {exc}")
            return
        self._topic_xml = msg.data
        self.ik.install(setup)

    def _on_joint_states(self, msg: JointState) -> None:
        with self.ik.lock:  # the robot must not change between the check and the update
            if self.ik.setup is None:
                return
            positions, problem = conv.joint_positions(msg, self.ik.setup.chain.joint_names,
                                                      self.ik.setup.model.joints)
            if not problem:
                self.ik.set_measured(positions)
        if problem:
            self.get_logger().warning(f"joint_states message ignored: {problem}",
                                      throttle_duration_sec=2.0)

    def _on_target(self, msg: PoseStamped) -> None:
        """Take a target and those queued behind it, at most a queue's worth (a burst in one
        go: the newest is left pending, the others are superseded at once). The bound hands
        the thread back to the executor: targets that keep coming as fast as they are taken
        would otherwise hold up the parameter services and ``~/stop`` for as long as they
        come."""
        self._submit_target(msg)
        for _ in range(TARGET_DEPTH - 1):  # the controller wakes _work when it queues one
            msg = self._take_queued(self._target_sub)
            if msg is None:
                return
            self._submit_target(msg)

    def _submit_target(self, msg: PoseStamped) -> None:
        T, problem = conv.target_matrix(msg)
        info = {"frame_id": cut(msg.header.frame_id),  # a long one is cut in logs
                "target_stamp": conv.stamp_text(msg.header.stamp)}
        self.ik.submit(T, msg.header.frame_id, info, problem, tag=msg.header)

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
            self._cancel_timer_if_idle()

    def _cancel_timer_if_idle(self) -> None:
        with self._timer_lock, self.ik.lock:
            if self.ik.motion is None:
                self._timer.cancel()

    def _on_stop(self, request, response):
        """``~/stop``: end the motion (the last command holds), drop the pending target and
        a direct solve in progress (its answer is not published)."""
        response.message = self.ik.stop()
        response.success = True
        self._cancel_timer_if_idle()
        self.get_logger().info(f"~/stop: {response.message}")
        return response

    def _problem(self) -> str:
        """Why the node cannot work now (for the periodic status), or ``""``."""
        with self.ik.lock:
            if self.ik.setup is None:
                return f"{NO_MODEL}: waiting for robot_description"
            if self.ik.settings.use_joint_states and self.ik.measured is None:
                return ("no joint_states yet: targets are refused until a complete message "
                        "arrives")
            return self.ik.joint_states_problem()

    # ------------------------------------------------------------ outputs
    def _live(self) -> bool:
        """False once the context is shut down (SIGINT or SIGTERM during a callback)."""
        return self.context.ok()

    def _quietly(self, call, default=None):
        """``call()``, unless the context is down or goes down meanwhile (SIGINT or SIGTERM
        during a callback): then ``default``, instead of a traceback from a dead handle."""
        if not self._live():
            return default
        try:
            return call()
        except _rclpy.RCLError:
            if self._live():
                raise
            return default

    def _send(self, publisher, msg) -> None:
        """Publish, unless the context went down: then the message is dropped quietly (the
        process is ending)."""
        self._quietly(lambda: publisher.publish(msg))

    def _emit_setpoint(self, command) -> None:
        self._send(self._commands, command_message(self._command_kind[0], command,
                                                   self.get_clock().now().to_msg()))

    def _emit_outcome(self, ok: bool, rejected: bool, reason: str, values: dict) -> None:
        """Publish a finished target's error flag; log a failure with its reason."""
        if not self._live():
            return
        self._send(self._flags, Bool(data=not ok))
        if not ok:
            self.get_logger().warning(f"target in frame {values['frame_id']!r} "
                                      f"{values['outcome']}: {reason}", throttle_duration_sec=1.0)

    def _emit_result(self, header, outcome) -> None:
        """Publish a finished target's IkResult (its header verbatim)."""
        self._send(self._results, service.ik_result(self._result_type, header, outcome))

    def _log(self, level: str, text: str) -> None:
        if not self._live():
            return
        # One call site per severity: rclpy refuses a call site whose severity changes.
        logger = self.get_logger()
        if level == "error":
            logger.error(text)
        elif level == "warning":
            logger.warning(text)
        else:
            logger.info(text)


# [s] how long a Python thread keeps the GIL while another waits (CPython's default: 5 ms).
# A worker thread that has an answer ready would otherwise wait up to that long per hand-over
# behind the thread taking 1,000 targets per second.
SWITCH_INTERVAL = 0.0005


def tune_interpreter() -> None:
    """Shorter GIL hand-overs (:data:`SWITCH_INTERVAL`), and the objects made at start-up
    (modules, the robot, compiled kernels) moved out of the garbage collector's reach, so that
    its full collections stay short (they scan every tracked object)."""
    sys.setswitchinterval(SWITCH_INTERVAL)
    gc.collect()
    gc.freeze()


def make_executor(node: BlindSearchIkNode, context=None) -> GroupExecutor:
    """The node's executor: parameters, inputs, ``~/stop`` and the status on the spinning
    thread; solves and control ticks on one worker thread, compute_ik on another."""
    executor = GroupExecutor(node.worker_groups, context=context)
    executor.add_node(node)
    return executor


def main(args=None) -> int:
    """Run the node until Ctrl-C or SIGTERM (console script ``blind_search_ik_node``), solves
    on worker threads (:func:`make_executor`).

    Returns:
        0, or 1 for a configuration error (printed to stderr).
    """
    rclpy.init(args=args)
    node = executor = None
    try:
        node = BlindSearchIkNode()
        executor = make_executor(node)
        tune_interpreter()
        executor.spin()
    except (KeyboardInterrupt, ExternalShutdownException):
        pass
    except (ValueError, ParameterException) as exc:
        print(f"blind_search_ik_node: configuration error: {exc}", file=sys.stderr)
        return 1
    except _rclpy.RCLError:
        if rclpy.ok():  # a real failure; else SIGINT/SIGTERM came while the node was starting
            raise
    finally:
        # The executor's threads first (rclpy 7.1.6's Executor.shutdown does not wait for
        # callbacks still running on worker threads), then the node, then the context.
        if executor is not None:
            executor.join_workers()
            executor.shutdown()
        if node is not None:
            node.destroy_node()
        rclpy.try_shutdown()
    return 0


if __name__ == "__main__":
    sys.exit(main())
