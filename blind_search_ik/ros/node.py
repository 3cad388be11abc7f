"""The ``blind_search_ik`` node: PoseStamped targets in, controller commands, ik_error and
ik_result out, the ``compute_ik`` and ``~/stop`` services."""

from __future__ import annotations

import collections
import os
import sys
import threading

import rclpy
from rclpy.callback_groups import MutuallyExclusiveCallbackGroup
from rclpy.exceptions import ParameterException
from rclpy.executors import ExternalShutdownException
from rclpy.impl.implementation_singleton import rclpy_implementation as _rclpy
from rclpy.node import Node
from rclpy.parameter import Parameter
from rclpy.qos_overriding_options import QoSOverridingOptions
from std_msgs.msg import Bool
from std_srvs.srv import Trigger
from geometry_msgs.msg import PointStamped, PoseStamped

from ..app.commands import command_order
from ..app.goals import check_parameters
from ..app.controller import IkController
from ..app.robot_setup import load_robot_setup
from . import params
from . import service
from .diagnostics import DiagnosticsTask
from .executor import make_executor, tune_interpreter
from .long_solves import LongSolveWatch
from .node_collisions import NodeCollisions
from .node_inputs import TARGET_DEPTH, TARGET_QOS, NodeInputs, target_qos
from .node_outputs import NodeOutputs
from .node_params import LATCHED, OUTPUT_DEPTH, TOPIC_SOURCES, NodeParameters

__all__ = ["BlindSearchIkNode", "main", "make_executor", "LATCHED", "TARGET_DEPTH",
           "TARGET_QOS", "TOPIC_SOURCES"]


class BlindSearchIkNode(NodeParameters, NodeInputs, NodeOutputs, NodeCollisions, Node):
    """Inverse kinematics by blind search for one serial chain (node ``blind_search_ik``).

    Robot model: the ``robot_description`` parameter (URDF XML), else
    ``urdf_path``, else the bundled robot ``robot``. With none of the three set
    there is no robot: the node subscribes to the ``robot_description`` topic
    (std_msgs/String, TRANSIENT_LOCAL, depth 1) and refuses every target
    (flag raised, reason "no robot model yet") until a URDF arrives; each
    different message replaces the robot (a bad one is logged and ignored).
    Setting any of the three parameters turns the topic off.

    Topics (relative names): ``target_pose`` in (geometry_msgs/PoseStamped,
    reliable, depth 100; best effort through rclpy's QoS overrides); the commands
    out on ``command_out_topic`` as ``command_out_type`` (``ros.commands``; none for
    ``none``); ``ik_error`` out (std_msgs/Bool, one per finished target: True failed,
    rejected or stopped, False solved); ``ik_result`` out
    (blind_search_ik_interfaces/IkResult: exactly one per ``target_pose``
    message, in finishing order, with the target's header, an error code
    (``app.outcomes``), the solution and its errors); ``/diagnostics`` out (one
    status per second, ``ros.diagnostics``); ``joint_states`` in (sensor data QoS)
    unless ``use_joint_states`` is false; ``target_point`` in (geometry_msgs/PointStamped,
    as ``target_pose``: a position or look-at goal, ``target_point_goal``). The goal of a
    target is the ``goal`` parameters' (``app.goals``; default: the pose of the tip).
    Services ``~/stop`` (brake to rest and latch) and ``~/start`` (std_srvs/Trigger).

    Collisions (docs/collisions.md): with ``check_collisions`` on, every goal carries the
    clearance term and every answer and motion is checked exactly before it is commanded
    (GOAL_IN_COLLISION when not); ``robot_description_semantic`` in (std_msgs/String,
    TRANSIENT_LOCAL: the SRDF) and ``~/obstacles`` and ``collision_objects`` in
    (visualization_msgs/MarkerArray: live obstacles, ``ros.node_collisions``).

    Service ``~/compute_ik`` (blind_search_ik_interfaces/ComputeIK; ``/compute_ik``
    stays move_group's): answers an IK question with a solver of its own and moves
    nothing (no command, the node's joints unchanged). Without the interface package
    the node runs without ``compute_ik`` and ``ik_result`` and says so once in its
    log. The node reports ready (log line, status OK) once its solver is warm.

    Threads: four mutually exclusive callback groups (parameters,
    robot_description and the 1 Hz status; joint_states, ``~/stop`` and
    ``~/start``; targets, solves and control ticks; compute_ik). :func:`main`
    spins the first two on its thread and each of the last two on a thread of
    its own that waits for that group's work itself
    (:func:`executor.make_executor`): a target is taken, solved and answered on
    one thread, with no hand-over, and a long solve never holds up parameters or
    ``~/stop``. Every callback that touches the controller takes its lock
    (``IkController.lock``) only for short sections: the solves run outside
    it, and compute_ik only takes a snapshot.

    Targets: the newest wins when the node is behind. The target thread takes
    every target queued when it comes to take (up to the queue's depth). At most
    ``BACKLOG_SOLVED`` (4) of them are solved in order, as a machine's hiccup
    leaves them; more, and all but the newest are answered PREEMPTED at once (no
    flag, ``targets_dropped``) and the newest is solved. So a target is
    superseded only when more than 4 arrived before the thread was done with
    the one before them (or, in servo mode, any newer one). In servo mode the next valid target supersedes the motion
    in progress (PREEMPTED). An invalid target (NaN,
    a zero quaternion, ``|norm - 1| > 1e-3``, an unknown frame) is rejected at
    once (flag True, throttled warning) and does not disturb the target in
    progress. A frame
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
        self._inputs = MutuallyExclusiveCallbackGroup()  # joint_states, ~/stop, ~/start
        self._motion = MutuallyExclusiveCallbackGroup()  # target_pose, solves, control ticks
        self._questions = MutuallyExclusiveCallbackGroup()  # compute_ik
        self._flags = self.create_publisher(Bool, "ik_error", 10)
        result_type, srv_type = service.load_interfaces()
        self._results = None
        if result_type is not None:
            self._result_type = result_type
            self._results = self.create_publisher(result_type, "ik_result", OUTPUT_DEPTH)
        setup = load_robot_setup(**self._model_args(values))
        self._collision_state()
        checker = None
        if setup is not None:
            command_order(setup.chain.joint_names, values["command_joints"], setup.model.joints)
            check_parameters(params.node_settings(values), setup.chain)
            checker = self._checker_for(setup, values)
        self.ik = IkController(setup, params.node_settings(values), params.search_config(values),
                               self._emit_setpoint, self._emit_outcome, self._log,
                               self._emit_result if self._results is not None else None,
                               None,  # no wake-up: the target callback solves what it queued
                               clock=lambda: self.get_clock().now().nanoseconds * 1e-9)
        if self._results is not None:
            self.ik.results_wanted = self._results_wanted
        self.ik.set_checker(checker)
        self.ready = False
        self.warm_up()  # before target_pose and compute_ik exist: nothing waits in their queues
        self.compute_ik = None
        if result_type is not None:
            self.compute_ik = service.ComputeIkServer(self, self.ik, srv_type, self._questions,
                                                      name=service.SERVICE_NAME)
        else:
            self.get_logger().warning(
                f"the interface package {service.INTERFACE_PACKAGE} does not import "
                f"({srv_type}): the compute_ik service and the ik_result topic are off")
        self._target_sub = self.create_subscription(
            PoseStamped, "target_pose", self._on_target, target_qos(),
            callback_group=self._motion,
            qos_overriding_options=QoSOverridingOptions.with_default_policies())
        self._point_sub = self.create_subscription(
            PointStamped, "target_point", self._on_point, target_qos(),
            callback_group=self._motion,
            qos_overriding_options=QoSOverridingOptions.with_default_policies())
        self._collision_topics()
        self._watch = LongSolveWatch(self._take_batch)
        self._backlog = collections.deque()  # (submit, message): taken, not yet submitted
        self.create_service(Trigger, "~/stop", self._on_stop, callback_group=self._inputs)
        self.create_service(Trigger, "~/start", self._on_start, callback_group=self._inputs)
        self.diagnostics = DiagnosticsTask(self, self.ik, self._problem)
        self._apply(values)
        self._log_joint_state_use(values)
        self.add_pre_set_parameters_callback(params.mirror_aliases)
        self.add_on_set_parameters_callback(self._on_set)
        self.add_post_set_parameters_callback(self._post_set)
        if aliased:
            self.set_parameters([Parameter(k, value=v) for k, v in aliased.items()])

    def warm_up(self) -> None:
        """Warm the solver for the robot (kernels compiled or loaded from the cache), then
        report ready: the status turns OK and a log line gives the time it took."""
        self.ready = False
        if self.ik.setup is None:
            return
        seconds = self.ik.warm_up()
        self.ready = True
        self.get_logger().info(f"solver warmed up for robot {self.ik.setup.label} in "
                               f"{seconds:.2f} s: ready")

    def destroy_node(self) -> None:
        """End the long-solve watch, then destroy the node."""
        if getattr(self, "_watch", None) is not None:
            self._watch.stop()
        super().destroy_node()

    @property
    def worker_groups(self) -> tuple:
        """The callback groups that must run off the thread serving parameters and ``~/stop``,
        each on a thread of its own: targets, solves and control ticks; compute_ik
        (:class:`executor.GroupExecutor`)."""
        return (self._motion, self._questions)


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


def run() -> None:
    """The console script ``blind_search_ik_node``: :func:`main`, then a quick exit.

    Once :func:`main` has returned, the executor is stopped, the node destroyed and the
    context shut down; what is left is the interpreter's own finalisation, which unloads
    numba's compiled code: 0.3 s on an idle machine here, more than a second on a loaded
    one. ``os._exit`` skips it (stdout and stderr flushed first), so SIGTERM and SIGINT
    end the process within the 1 s a launch system expects. An exception from
    :func:`main` still propagates with its traceback and the normal exit.
    """
    code = main()
    sys.stdout.flush()
    sys.stderr.flush()
    os._exit(code)


if __name__ == "__main__":
    run()
