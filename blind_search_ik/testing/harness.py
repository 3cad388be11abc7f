"""In-process ROS harness: one rclpy Context per test module, a node plus a client per test
(the pytest fixtures on top: :mod:`.plugin`).

Every command a client sees, of whichever ``command_out_type``, is checked with
``checks.command_problems`` / ``checks.trajectory_problems`` (finite, within limits, and with the cap
on, no joint faster than velocity_limit_scale x its URDF velocity, in every
mode); the ``rig`` fixture fails the test on any problem. Each target's
outcome (reason, errors, iterations, counters) is recorded from the
controller's outcome sink, in process: the node publishes no per-target
diagnostics.

A rig's node is spun by the module's SingleThreadedExecutor (deterministic), or
with ``threaded=True`` by its own executor in a background thread, as
``blind_search_ik_node`` runs it (``ros.node.make_executor``: solves on worker threads).
"""

import itertools
import os
import threading
import time
import zlib
from dataclasses import dataclass

import numpy as np
import rclpy
from diagnostic_msgs.msg import DiagnosticArray
from geometry_msgs.msg import PointStamped, PoseStamped
from rclpy.context import Context
from rclpy.executors import SingleThreadedExecutor
from rclpy.node import Node
from rclpy.parameter import Parameter
from rclpy.parameter_client import AsyncParameterClient
from rcl_interfaces.msg import Log
from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy
from sensor_msgs.msg import JointState
from std_msgs.msg import Bool, Float64MultiArray, String
from std_srvs.srv import Trigger
from trajectory_msgs.msg import JointTrajectory

from blind_search_ik.ros.conversions import diagnostic_values, pose_stamped, stamp_text
from blind_search_ik.ros.node import BlindSearchIkNode, make_executor
from blind_search_ik.ros.service import load_interfaces
from .actions import TIMEOUT, Outcome, RigActions
from .checks import bundled_chains, command_problems, trajectory_problems

MODEL_PARAMS = ("robot", "robot_description", "urdf_path")

LATCHED = QoSProfile(depth=1, durability=DurabilityPolicy.TRANSIENT_LOCAL,
                     reliability=ReliabilityPolicy.RELIABLE)


def pose_msg(x: float, y: float, z: float, quat_xyzw) -> PoseStamped:
    """A PoseStamped with exactly these numbers (none checked or normalised), empty header."""
    msg = PoseStamped()
    msg.pose.position.x, msg.pose.position.y, msg.pose.position.z = x, y, z
    o = msg.pose.orientation
    o.x, o.y, o.z, o.w = quat_xyzw
    return msg


def domain_id_for(name: str) -> int:
    """A ROS domain id in [10, 99] from the process id, the xdist worker and ``name``."""
    worker = os.environ.get("PYTEST_XDIST_WORKER", "main")
    return 10 + (os.getpid() + zlib.crc32(f"{worker}/{name}".encode())) % 90


@dataclass
class Command:
    """One command of any type, in chain order (``name``, ``position`` as a JointState's)."""

    name: tuple
    position: list
    velocity: list | None
    time_from_start: float | None
    msg: object


class RosHarness:
    """A Context on its own domain id and a SingleThreadedExecutor spinning all nodes."""

    def __init__(self, domain_id: int):
        self.domain_id = domain_id
        self.context = Context()
        rclpy.init(context=self.context, domain_id=domain_id)
        self.executor = SingleThreadedExecutor(context=self.context)
        self.chains = bundled_chains()
        self._ids = itertools.count()

    def chain_for(self, names):
        """The registered chain whose joints are ``names`` in any order, or None."""
        for key, chain in self.chains.items():
            if set(key) == set(names) and len(key) == len(names):
                return chain
        return None

    def namespace(self) -> str:
        """A namespace no other test of this process uses."""
        return f"/t{os.getpid()}_{next(self._ids)}"

    def plain_node(self, name: str, namespace: str) -> Node:
        """A bare node in this context, spun by the executor."""
        node = Node(name, namespace=namespace, context=self.context)
        self.executor.add_node(node)
        return node

    def spin_until(self, predicate, timeout: float = TIMEOUT) -> bool:
        """Spin until ``predicate()`` is true; False after ``timeout`` [s]."""
        deadline = time.monotonic() + timeout
        while not predicate():
            if time.monotonic() > deadline:
                return False
            self.executor.spin_once(timeout_sec=0.05)
        return True

    def spin_briefly(self, cycles: int = 6) -> None:
        """Give already-sent messages a few executor cycles to be processed."""
        for _ in range(cycles):
            self.executor.spin_once(timeout_sec=0.05)

    def start(self, namespace=None, threaded=False, **parameters) -> "Rig":
        """Start a BlindSearchIkNode with ``parameters`` and a connected client.

        ``robot="ur5"`` is passed unless a robot source is given (the node
        itself has no default robot); pass ``robot=""`` for none.
        """
        if not any(k in parameters for k in MODEL_PARAMS):
            parameters = dict(parameters, robot="ur5")
        return Rig(self, namespace or self.namespace(), parameters, threaded)

    def close(self) -> None:
        self.executor.shutdown()
        rclpy.shutdown(context=self.context)


class Rig(RigActions):
    """The node under test plus a client that publishes targets and records outputs (its
    actions: :class:`.actions.RigActions`)."""

    def __init__(self, harness: RosHarness, namespace: str, parameters: dict,
                 threaded: bool = False):
        self.h, self.ns = harness, namespace
        self.node = BlindSearchIkNode(context=harness.context, namespace=namespace,
                                      parameter_overrides=[Parameter(k, value=v)
                                                           for k, v in parameters.items()])
        self.client = Node("client", namespace=namespace, context=harness.context)
        self.setpoints, self.flags, self.diags, self.problems = [], [], {}, []
        self.statuses, self._last = [], {}
        self.results = []  # IkResult messages, when the interface package imports
        emit = self.node.ik._emit_outcome

        self.flag_index = {}  # target stamp -> index in self.flags of the flag its outcome sends

        order = threading.Lock()

        def record(ok, rejected, reason, values):  # the outcome sink, seen in process
            stamp = values.get("target_stamp")
            # outcomes come from more than one thread (targets, the control timer): the index
            # and the publish under one lock, so flags arrive in the order of their indices
            with order:
                self.flag_index[stamp] = self._flags_sent
                self._flags_sent += 1  # emit publishes exactly one ik_error per call
                self.diags[stamp] = dict(values, message=reason)
                emit(ok, rejected, reason, values)

        self._flags_sent = 0
        send_command = self.node.ik._emit_setpoint

        def count(command):  # the command sink, seen in process
            self.commands_sent += 1
            send_command(command)

        self.commands_sent = 0
        self.node.ik._emit_setpoint = count
        self._watch_measured()

        self.node.ik._emit_outcome = record
        self.logs = []  # (level, text, stamp [s]) of the node's log lines, from /rosout
        self.logger_name = self.node.get_logger().name
        self.target_pub = self.client.create_publisher(PoseStamped, "target_pose", 100)
        self.point_pub = self.client.create_publisher(PointStamped, "target_point", 100)
        self.joint_pub = self.client.create_publisher(JointState, "joint_states", 10)
        self.description_pub = self.client.create_publisher(String, "robot_description", LATCHED)
        get = lambda name: self.node.get_parameter_or(name).value  # noqa: E731
        kind = self.kind = get("command_out_type")
        msg_type = {"joint_state": JointState, "trajectory": JointTrajectory,
                    "multi_array": Float64MultiArray}.get(kind)
        self.subs = [] if msg_type is None else [  # command_out_type none: no commands
            self.client.create_subscription(msg_type, get("command_out_topic"),
                                            lambda m: self._on_command(kind, m), 1000)]
        self.subs += [
            self.client.create_subscription(Bool, "ik_error", lambda m: self.flags.append(m.data),
                                            100),
            self.client.create_subscription(DiagnosticArray, "/diagnostics", self._on_diag, 100),
            self.client.create_subscription(Log, "/rosout", self._on_log, 1000)]
        self.result_type, self.srv_type = load_interfaces()
        self.ik_client = None
        if self.result_type is not None:
            self.subs.append(self.client.create_subscription(
                self.result_type, "ik_result", self.results.append, 1000))
            self.ik_client = self.client.create_client(self.srv_type,
                                                       "blind_search_ik/compute_ik")
        self.params = AsyncParameterClient(self.client, f"{namespace}/blind_search_ik")
        self.stop_client = self.client.create_client(Trigger, "blind_search_ik/stop")
        self.start_client = self.client.create_client(Trigger, "blind_search_ik/start")
        self.node_executor = self.node_thread = None
        if threaded:
            self.node_executor = make_executor(self.node, context=harness.context)
            self.node_thread = threading.Thread(target=self.node_executor.spin, daemon=True)
            self.node_thread.start()
        else:
            harness.executor.add_node(self.node)
        harness.executor.add_node(self.client)
        results = getattr(self.node, "_results", None)  # the node skips ik_result unheard
        assert harness.spin_until(lambda: self.target_pub.get_subscription_count() > 0 and
                                  self.point_pub.get_subscription_count() > 0 and all(
            s.get_publisher_count() > 0 for s in self.subs) and (
            results is None or results.get_subscription_count() > 0)), "client did not connect"

    def _watch_measured(self) -> None:
        """Record every measured joint set the node takes (``set_measured``), so a command is
        checked against each place the arm was reported at since the previous command, not
        only the one it is reported at when the command arrives here (a newer joint state may
        have been taken in between, on another thread)."""
        ik, lock = self.node.ik, threading.Lock()
        self._measured_seen, set_measured = [], ik.set_measured

        def recording(positions, *args, **kwargs):
            set_measured(positions, *args, **kwargs)
            if positions is not None and ik.measured is positions:  # taken, not ignored
                with lock:
                    self._measured_seen.append(dict(positions))

        def since_last_command() -> list:
            with lock:
                seen, self._measured_seen = self._measured_seen, self._measured_seen[-1:]
            return seen
        ik.set_measured, self._measured_since_last_command = recording, since_last_command

    # ------------------------------------------------------------ recording
    def _on_command(self, kind: str, msg) -> None:
        """Check one command of any type against the limits and caps, and record it."""
        get = lambda name: self.node.get_parameter_or(name).value  # noqa: E731
        velocity = tfs = None
        stamp = None
        if kind == "joint_state":
            names, positions, stamp = tuple(msg.name), list(msg.position), msg.header.stamp
            if stamp.sec == 0 and stamp.nanosec == 0:
                self.problems.append("setpoint without a header stamp")
        elif kind == "trajectory":
            names = tuple(msg.joint_names)
            if msg.header.stamp.sec or msg.header.stamp.nanosec:
                self.problems.append("trajectory header stamp is not zero")
            self.problems += trajectory_problems(msg, self.h.chain_for(names),
                                                 get("velocity_limit_scale"),
                                                 get("acceleration_time"))
            if not msg.points:
                return
            point = msg.points[-1]  # where this message brings the arm to rest
            positions, velocity = list(point.positions), list(point.velocities)
            tfs = point.time_from_start.sec + point.time_from_start.nanosec * 1e-9
        else:
            names = tuple(get("command_joints") or self.node.ik.setup.chain.joint_names)
            positions = list(msg.data)
        chain = self.h.chain_for(names)
        if chain is None:
            self.problems.append(f"command with unknown joint names {names}")
            return
        if len(positions) != len(names) or (velocity is not None and len(velocity) != len(names)):
            self.problems.append(f"command lengths differ: {names} {positions} {velocity}")
            return
        index = [names.index(n) for n in chain.joint_names]
        q = [positions[i] for i in index]
        v = None if velocity is None else [velocity[i] for i in index]
        scale = get("velocity_limit_scale")
        vcaps = np.asarray(chain.velocity) * scale
        key = tuple(chain.joint_names)
        prev = self._last.get(key)
        if prev is None and self.node.ik.measured is None:  # the start: initial or mid
            prev = (np.array(get("initial_positions") or chain.mid), np.zeros(chain.n))
        seen = self._measured_since_last_command()
        if kind != "trajectory":  # a trajectory's checks are trajectory_problems
            period = 1.0 / get("control_rate")
            problems = command_problems(chain, q, prev, vcaps, period)
            # a motion starts where the arm is measured: any place reported since the last
            # command (or still current) is a start the step may be measured from
            measured = self.node.ik.measured
            starts = seen + ([measured] if measured is not None else [])
            if problems and starts and prev is not None:
                for where in starts:
                    here = (chain.clamp(np.array([where.get(n, np.nan)
                                                  for n in chain.joint_names])), None)
                    if not command_problems(chain, q, here, vcaps, period):
                        problems = []
                        break
            self.problems += problems
        self._last[key] = (np.array(q), np.zeros(chain.n) if v is None else np.array(v))
        self.setpoints.append(Command(key, q, v, tfs, msg))

    def _on_diag(self, msg: DiagnosticArray) -> None:
        for status in msg.status:
            if status.name == f"{self.ns}/blind_search_ik: inverse kinematics":
                values = diagnostic_values(status)
                values["level"], values["message"] = status.level, status.message
                values["hardware_id"] = status.hardware_id
                self.statuses.append(values)

    def _on_log(self, msg: Log) -> None:
        if msg.name == self.logger_name:
            self.logs.append((msg.level, msg.msg, msg.stamp.sec + 1e-9 * msg.stamp.nanosec))

    def wait_for_log_entry(self, *words, start: int = 0, timeout: float = TIMEOUT) -> tuple:
        """Spin until a log line after ``logs[start]`` holds all ``words``; returns its
        ``(level, text, stamp)``; the stamp is the node's clock when it logged."""
        def found():
            return next((entry for entry in self.logs[start:]
                         if all(w in entry[1] for w in words)), None)
        assert self.spin_until(lambda: found() is not None, timeout), (words, self.logs[start:])
        return found()

    def wait_for_log(self, *words, start: int = 0, timeout: float = TIMEOUT) -> str:
        """Spin until a log line after ``logs[start]`` holds all ``words``; returns its text."""
        return self.wait_for_log_entry(*words, start=start, timeout=timeout)[1]

    def close(self) -> None:
        if self.node_executor is not None:
            self.node_executor.shutdown()
            self.node_thread.join(timeout=TIMEOUT)
            self.node_executor.join_workers()
        else:
            self.h.executor.remove_node(self.node)
        self.h.executor.remove_node(self.client)
        for node in (self.node, self.client):
            node.destroy_node()
