"""In-process ROS harness: one rclpy Context per test module, a node plus a client per test.

Every setpoint a client sees is checked with ``setpoint_checks.setpoint_problems``
(finite, within limits, and in servo mode with the cap on, within velocity * dt
of the previous one); the ``rig`` fixture fails the test on any problem.

A rig's node is spun by the module's SingleThreadedExecutor (deterministic), or
with ``threaded=True`` by its own MultiThreadedExecutor in a background thread,
as ``blind_search_ik_node`` runs it.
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
from geometry_msgs.msg import PoseStamped
from rclpy.context import Context
from rclpy.executors import MultiThreadedExecutor, SingleThreadedExecutor
from rclpy.node import Node
from rclpy.parameter import Parameter
from rclpy.parameter_client import AsyncParameterClient
from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy
from sensor_msgs.msg import JointState
from std_msgs.msg import Bool, String

from blind_search_ik.ros.conversions import diagnostic_values, pose_stamped, stamp_text
from blind_search_ik.ros.node import EXECUTOR_THREADS, BlindSearchIkNode
from blind_search_ik.ros.service import load_interfaces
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

    def start(self, namespace=None, threaded=False, **parameters) -> "Rig":
        """Start a BlindSearchIkNode with ``parameters`` and a connected client."""
        return Rig(self, namespace or self.namespace(), parameters, threaded)

    def close(self) -> None:
        self.executor.shutdown()
        rclpy.shutdown(context=self.context)


class Rig:
    """The node under test plus a client that publishes targets and records outputs."""

    def __init__(self, harness: RosHarness, namespace: str, parameters: dict,
                 threaded: bool = False):
        self.h, self.ns = harness, namespace
        self.node = BlindSearchIkNode(context=harness.context, namespace=namespace,
                                      parameter_overrides=[Parameter(k, value=v)
                                                           for k, v in parameters.items()])
        self.client = Node("client", namespace=namespace, context=harness.context)
        self.setpoints, self.flags, self.diags, self.problems = [], [], {}, []
        self.results = []  # IkResult messages, when the interface package imports
        self.target_pub = self.client.create_publisher(PoseStamped, "target_pose", 10)
        self.joint_pub = self.client.create_publisher(JointState, "joint_states", 10)
        self.description_pub = self.client.create_publisher(String, "robot_description", LATCHED)
        self.subs = [
            self.client.create_subscription(JointState, "joint_setpoints", self._on_setpoint, 100),
            self.client.create_subscription(Bool, "ik_error", lambda m: self.flags.append(m.data),
                                            100),
            self.client.create_subscription(DiagnosticArray, "/diagnostics", self._on_diag, 100)]
        self.result_type, self.srv_type = load_interfaces()
        self.ik_client = None
        if self.result_type is not None:
            self.subs.append(self.client.create_subscription(
                self.result_type, "ik_result", self.results.append, 100))
            self.ik_client = self.client.create_client(self.srv_type, "compute_ik")
        self.params = AsyncParameterClient(self.client, f"{namespace}/blind_search_ik")
        self.node_executor = self.node_thread = None
        if threaded:
            self.node_executor = MultiThreadedExecutor(num_threads=EXECUTOR_THREADS,
                                                       context=harness.context)
            self.node_executor.add_node(self.node)
            self.node_thread = threading.Thread(target=self.node_executor.spin, daemon=True)
            self.node_thread.start()
        else:
            harness.executor.add_node(self.node)
        harness.executor.add_node(self.client)
        results = getattr(self.node, "_results", None)  # the node skips ik_result unheard
        assert harness.spin_until(lambda: self.target_pub.get_subscription_count() > 0 and all(
            s.get_publisher_count() > 0 for s in self.subs) and (
            results is None or results.get_subscription_count() > 0)), "client did not connect"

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

    def assert_setpoints_ok(self) -> None:
        assert not self.problems, self.problems

    # ------------------------------------------------------------ actions
    def spin_until(self, predicate, timeout: float = TIMEOUT) -> bool:
        """Spin until ``predicate()``; stops early (False) on a setpoint problem."""
        ok = self.h.spin_until(lambda: bool(self.problems) or predicate(), timeout)
        self.assert_setpoints_ok()
        return ok

    def send(self, T=None, frame_id: str = "", msg: PoseStamped = None,
             stamp=None) -> str:
        """Publish a target (a (4, 4) pose or a ready message); returns its stamp text.

        The stamp is ``stamp`` if given, else the client's clock now."""
        if msg is None:
            msg = pose_stamped(np.asarray(T, float), frame_id)
        msg.header.stamp = self.client.get_clock().now().to_msg() if stamp is None else stamp
        self.target_pub.publish(msg)
        return stamp_text(msg.header.stamp)

    def ask_async(self, T=None, frame_id: str = "", seed=None, timeout: float = 0.0,
                  msg: PoseStamped = None):
        """Call compute_ik (a (4, 4) pose or a ready PoseStamped); returns the future.

        ``seed`` is None (empty) or ``(names, positions)``."""
        assert self.ik_client is not None, "blind_search_ik_interfaces does not import"
        assert self.ik_client.wait_for_service(timeout_sec=TIMEOUT), "no compute_ik service"
        req = self.srv_type.Request()
        req.target = msg if msg is not None else pose_stamped(np.asarray(T, float), frame_id)
        if seed is not None:
            req.seed.name = list(seed[0])
            req.seed.position = [float(v) for v in seed[1]]
        req.timeout = float(timeout)
        return self.ik_client.call_async(req)

    def ask(self, *args, **kwargs):
        """Call compute_ik and wait for the response (see :meth:`ask_async`)."""
        future = self.ask_async(*args, **kwargs)
        assert self.spin_until(future.done), "compute_ik did not answer"
        return future.result()

    def solve(self, T=None, frame_id: str = "", msg: PoseStamped = None) -> Outcome:
        """Send one target and wait for its flag, diagnostics, ik_result (when the interface
        package imports) and (if solved) a setpoint."""
        n_flags, n_sp = len(self.flags), len(self.setpoints)
        stamp = self.send(T, frame_id, msg)
        assert self.spin_until(lambda: len(self.flags) > n_flags and stamp in self.diags), \
            "no ik_error and diagnostics within the timeout"
        flag = self.flags[n_flags]
        if self.result_type is not None:
            assert self.spin_until(lambda: any(stamp_text(m.header.stamp) == stamp
                                               for m in self.results)), "no ik_result"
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
        if self.node_executor is not None:
            self.node_executor.shutdown()
            self.node_thread.join(timeout=TIMEOUT)
        else:
            self.h.executor.remove_node(self.node)
        self.h.executor.remove_node(self.client)
        for node in (self.node, self.client):
            node.destroy_node()
