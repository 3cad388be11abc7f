"""In-process ROS harness: one rclpy Context per test module, a node plus a client per test.

Every setpoint a client sees is checked with ``setpoint_checks.setpoint_problems``
(finite, within limits, and in servo mode with the cap on, within velocity * dt
of the previous one); the ``rig`` fixture fails the test on any problem.
"""

import itertools
import os
import time
import zlib
from dataclasses import dataclass

import numpy as np
import rclpy
from diagnostic_msgs.msg import DiagnosticArray
from geometry_msgs.msg import PoseStamped
from rclpy.context import Context
from rclpy.executors import SingleThreadedExecutor
from rclpy.node import Node
from rclpy.parameter import Parameter
from rclpy.parameter_client import AsyncParameterClient
from rcl_interfaces.msg import Log
from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy
from sensor_msgs.msg import JointState
from std_msgs.msg import Bool, String

from blind_search_ik.ros.conversions import diagnostic_values, pose_stamped, stamp_text
from blind_search_ik.ros.node import BlindSearchIkNode
from setpoint_checks import bundled_chains, setpoint_problems

TIMEOUT = 10.0  # [s] for every wait; nothing asserts a duration
LATCHED = QoSProfile(depth=1, durability=DurabilityPolicy.TRANSIENT_LOCAL,
                     reliability=ReliabilityPolicy.RELIABLE)


def domain_id_for(name: str) -> int:
    """A ROS domain id in [10, 99] from the process id, the xdist worker and ``name``."""
    worker = os.environ.get("PYTEST_XDIST_WORKER", "main")
    return 10 + (os.getpid() + zlib.crc32(f"{worker}/{name}".encode())) % 90


@dataclass
class Outcome:
    """What came back for one target: the error flag, its diagnostics, new setpoints."""

    flag: bool
    diag: dict
    setpoints: list


class RosHarness:
    """A Context on its own domain id and a SingleThreadedExecutor spinning all nodes."""

    def __init__(self, domain_id: int):
        self.domain_id = domain_id
        self.context = Context()
        rclpy.init(context=self.context, domain_id=domain_id)
        self.executor = SingleThreadedExecutor(context=self.context)
        self.chains = bundled_chains()
        self._ids = itertools.count()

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

    def start(self, namespace=None, **parameters) -> "Rig":
        """Start a BlindSearchIkNode with ``parameters`` and a connected client."""
        return Rig(self, namespace or self.namespace(), parameters)

    def close(self) -> None:
        self.executor.shutdown()
        rclpy.shutdown(context=self.context)


class Rig:
    """The node under test plus a client that publishes targets and records outputs."""

    def __init__(self, harness: RosHarness, namespace: str, parameters: dict):
        self.h, self.ns = harness, namespace
        self.node = BlindSearchIkNode(context=harness.context, namespace=namespace,
                                      parameter_overrides=[Parameter(k, value=v)
                                                           for k, v in parameters.items()])
        self.client = Node("client", namespace=namespace, context=harness.context)
        self.setpoints, self.flags, self.diags, self.problems = [], [], {}, []
        self.logs = []  # (level, text, stamp [s]) of the node's log lines, from /rosout
        self.logger_name = self.node.get_logger().name
        self.target_pub = self.client.create_publisher(PoseStamped, "target_pose", 10)
        self.joint_pub = self.client.create_publisher(JointState, "joint_states", 10)
        self.description_pub = self.client.create_publisher(String, "robot_description", LATCHED)
        self.subs = [
            self.client.create_subscription(JointState, "joint_setpoints", self._on_setpoint, 100),
            self.client.create_subscription(Bool, "ik_error", lambda m: self.flags.append(m.data),
                                            100),
            self.client.create_subscription(DiagnosticArray, "/diagnostics", self._on_diag, 100),
            self.client.create_subscription(Log, "/rosout", self._on_log, 1000)]
        self.params = AsyncParameterClient(self.client, f"{namespace}/blind_search_ik")
        harness.executor.add_node(self.node)
        harness.executor.add_node(self.client)
        assert harness.spin_until(lambda: self.target_pub.get_subscription_count() > 0 and all(
            s.get_publisher_count() > 0 for s in self.subs)), "client did not connect"

    # ------------------------------------------------------------ recording
    def _on_setpoint(self, msg: JointState) -> None:
        names = tuple(msg.name)
        chain = self.h.chains.get(names)
        if chain is None:
            self.problems.append(f"setpoint with unknown joint names {names}")
        else:
            prev = self.setpoints[-1] if self.setpoints else None
            prev = prev if prev is not None and tuple(prev.name) == names else None
            caps = self.servo_caps(chain)
            self.problems += setpoint_problems(chain, msg.position,
                                               None if prev is None else prev.position, caps)
        if msg.header.stamp.sec == 0 and msg.header.stamp.nanosec == 0:
            self.problems.append("setpoint without a header stamp")
        self.setpoints.append(msg)

    def servo_caps(self, chain):
        """velocity * scale / control_rate when the node is in servo mode with the cap on."""
        get = lambda name: self.node.get_parameter(name).value  # noqa: E731
        if get("mode") != "servo" or get("velocity_limit_scale") <= 0:
            return None
        return np.asarray(chain.velocity) * get("velocity_limit_scale") / get("control_rate")

    def _on_diag(self, msg: DiagnosticArray) -> None:
        for status in msg.status:
            if status.name == f"{self.ns}/blind_search_ik: ik":
                values = diagnostic_values(status)
                values["level"], values["message"] = status.level, status.message
                self.diags[values["target_stamp"]] = values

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

    def assert_setpoints_ok(self) -> None:
        assert not self.problems, self.problems

    # ------------------------------------------------------------ actions
    def spin_until(self, predicate, timeout: float = TIMEOUT) -> bool:
        """Spin until ``predicate()``; stops early (False) on a setpoint problem."""
        ok = self.h.spin_until(lambda: bool(self.problems) or predicate(), timeout)
        self.assert_setpoints_ok()
        return ok

    def send(self, T=None, frame_id: str = "", msg: PoseStamped = None) -> str:
        """Publish a target (a (4, 4) pose or a ready message); returns its stamp text."""
        if msg is None:
            msg = pose_stamped(np.asarray(T, float), frame_id)
        msg.header.stamp = self.client.get_clock().now().to_msg()
        self.target_pub.publish(msg)
        return stamp_text(msg.header.stamp)

    def solve(self, T=None, frame_id: str = "", msg: PoseStamped = None) -> Outcome:
        """Send one target and wait for its flag, diagnostics and (if solved) a setpoint."""
        n_flags, n_sp = len(self.flags), len(self.setpoints)
        stamp = self.send(T, frame_id, msg)
        assert self.spin_until(lambda: len(self.flags) > n_flags and stamp in self.diags), \
            "no ik_error and diagnostics within the timeout"
        flag = self.flags[n_flags]
        if not flag:
            assert self.spin_until(lambda: len(self.setpoints) > n_sp), "solved but no setpoint"
        else:
            self.h.spin_briefly()
        return Outcome(flag, self.diags[stamp], self.setpoints[n_sp:])

    def set_params(self, **values) -> list:
        """Set parameters through the node's ROS service; returns SetParametersResults."""
        assert self.params.wait_for_services(timeout_sec=TIMEOUT)
        future = self.params.set_parameters([Parameter(k, value=v) for k, v in values.items()])
        assert self.spin_until(future.done), "set_parameters did not answer"
        return list(future.result().results)

    def publish_joints(self, names, positions) -> None:
        msg = JointState(name=list(names), position=[float(v) for v in positions])
        msg.header.stamp = self.client.get_clock().now().to_msg()
        self.joint_pub.publish(msg)

    def close(self) -> None:
        for node in (self.node, self.client):
            self.h.executor.remove_node(node)
            node.destroy_node()
