"""What a test does with a :class:`~.harness.Rig`: send targets, ask compute_ik, wait for
outcomes, set parameters, stop and start (a mixin of the Rig, which records the outputs)."""

from __future__ import annotations

import time
from dataclasses import dataclass

import numpy as np
from geometry_msgs.msg import PointStamped, PoseStamped
from rclpy.parameter import Parameter
from sensor_msgs.msg import JointState
from std_srvs.srv import Trigger

from ..ros.conversions import pose_stamped, stamp_text

TIMEOUT = 10.0  # [s] for every wait; nothing asserts a duration


@dataclass
class Outcome:
    """What came back for one target: the error flag, its outcome values, new setpoints."""

    flag: bool
    diag: dict
    setpoints: list


class RigActions:
    """Actions of a :class:`~.harness.Rig` (which sets ``h``, ``client``, ``node``,
    ``target_pub``, ``point_pub``, ``joint_pub``, ``ik_client``, ``srv_type``, ``params``,
    ``stop_client``, ``start_client``, ``setpoints``, ``flags``, ``diags``, ``flag_index``, ``results``,
    ``result_type``, ``commands_sent``, ``kind``, ``problems``)."""

    def assert_setpoints_ok(self) -> None:
        """Fail on any problem the harness found in a command it saw."""
        assert not self.problems, self.problems

    def arm_joints(self) -> tuple:
        """``(q (n,), v (n,))`` of the mock controller now, in chain order (a rig started with
        ``controller=``)."""
        node = self.controller
        q, v, _ = node.model.state(node.get_clock().now().nanoseconds * 1e-9)
        names = self.node.ik.setup.chain.joint_names
        q, v = dict(zip(node.joints, q)), dict(zip(node.joints, v))
        return np.array([q[n] for n in names]), np.array([v[n] for n in names])

    def settle(self, T=None, tolerance: float | None = None, timeout: float = TIMEOUT) -> bool:
        """Spin until the mock controller's arm is at rest (and, with ``T``, its tip within
        ``tolerance`` [m] of it, default the node's ``etol``); False after ``timeout``."""
        chain = self.node.ik.setup.chain
        tol = self.node.ik.config.etol if tolerance is None else tolerance

        def settled():
            q, v = self.arm_joints()
            return not np.any(v) and (T is None or float(np.linalg.norm(
                chain.fk(q)[:3, 3] - np.asarray(T)[:3, 3])) <= tol * (1 + 1e-6))
        return self.spin_until(settled, timeout)

    # ------------------------------------------------------------ actions
    def spin_until(self, predicate, timeout: float = TIMEOUT) -> bool:
        """Spin until ``predicate()``; stops early (False) on a setpoint problem."""
        ok = self.h.spin_until(lambda: bool(self.problems) or predicate(), timeout)
        self.assert_setpoints_ok()
        return ok

    def send(self, T=None, frame_id: str = "", msg: PoseStamped = None,
             stamp=None) -> str:
        """Publish a target (a (4, 4) pose or a ready message: a PointStamped goes to
        target_point); returns its stamp text.

        The stamp is ``stamp`` if given, else the client's clock now."""
        if msg is None:
            msg = pose_stamped(np.asarray(T, float), frame_id)
        msg.header.stamp = self.client.get_clock().now().to_msg() if stamp is None else stamp
        (self.point_pub if isinstance(msg, PointStamped) else self.target_pub).publish(msg)
        return stamp_text(msg.header.stamp)

    def ask_async(self, T=None, frame_id: str = "", seed=None, timeout: float = 0.0,
                  msg: PoseStamped = None, terms=(), avoid_collisions: bool | None = None):
        """Call compute_ik (a (4, 4) pose or a ready PoseStamped, or GoalTerm ``terms``);
        returns the future.

        ``seed`` is None (empty) or ``(names, positions)``; ``avoid_collisions`` None leaves
        the request's default (true)."""
        assert self.ik_client is not None, "blind_search_ik_interfaces does not import"
        assert self.ik_client.wait_for_service(timeout_sec=TIMEOUT), "no compute_ik service"
        req = self.srv_type.Request()
        if msg is not None or T is not None:
            req.target = msg if msg is not None else pose_stamped(np.asarray(T, float), frame_id)
        req.terms = list(terms)
        if seed is not None:
            req.seed.name = list(seed[0])
            req.seed.position = [float(v) for v in seed[1]]
        req.timeout = float(timeout)
        if avoid_collisions is not None:
            req.avoid_collisions = bool(avoid_collisions)
        return self.ik_client.call_async(req)

    def ask(self, *args, **kwargs):
        """Call compute_ik and wait for the response (see :meth:`ask_async`)."""
        future = self.ask_async(*args, **kwargs)
        assert self.spin_until(future.done), "compute_ik did not answer"
        return future.result()

    def solve(self, T=None, frame_id: str = "", msg: PoseStamped = None) -> Outcome:
        """Send one target (a pose, or a ready PoseStamped or PointStamped) and wait for its
        flag, diagnostics, ik_result (when the interface package imports) and (if solved) a
        setpoint."""
        # commands of earlier targets still in flight belong before this one's
        assert self.spin_until(lambda: len(self.setpoints) >= self.commands_sent), \
            "commands sent in process did not arrive"
        n_sp = len(self.setpoints)
        stamp = self.send(T, frame_id, msg)
        # The outcome is seen in process at once; its own flag (not an earlier target's still
        # in flight) comes over the topic: wait for that one.
        assert self.spin_until(lambda: stamp in self.diags
                               and len(self.flags) > self.flag_index[stamp]), \
            "no ik_error and outcome within the timeout"
        flag = self.flags[self.flag_index[stamp]]
        # and every command sent so far has come in (they may trail the flag)
        assert self.spin_until(lambda: len(self.setpoints) >= self.commands_sent), \
            "commands sent in process did not arrive"
        if self.result_type is not None:
            assert self.spin_until(lambda: any(stamp_text(m.header.stamp) == stamp
                                               for m in self.results)), "no ik_result"
        if not flag and self.kind != "none":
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

    def stop(self) -> str:
        """Call ``~/stop``; returns the response's message (asserts success)."""
        assert self.stop_client.wait_for_service(timeout_sec=TIMEOUT)
        future = self.stop_client.call_async(Trigger.Request())
        assert self.spin_until(future.done), "~/stop did not answer"
        assert future.result().success
        return future.result().message

    def start_targets(self) -> str:
        """Call ``~/start`` (release a latched stop); returns the response's message."""
        assert self.start_client.wait_for_service(timeout_sec=TIMEOUT)
        future = self.start_client.call_async(Trigger.Request())
        assert self.spin_until(future.done), "~/start did not answer"
        assert future.result().success
        return future.result().message

    def publish_joints(self, names, positions) -> None:
        msg = JointState(name=list(names), position=[float(v) for v in positions])
        msg.header.stamp = self.client.get_clock().now().to_msg()
        self.joint_pub.publish(msg)



__all__ = ["TIMEOUT", "Outcome", "RigActions"]
