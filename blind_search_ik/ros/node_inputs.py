"""The node's inputs: robot_description, joint_states, targets (taken and solved on the
target thread), control ticks and ``~/stop``. A mixin of :class:`~.node.BlindSearchIkNode`."""
from __future__ import annotations

import numpy as np
from geometry_msgs.msg import PointStamped, PoseStamped
from rclpy.exceptions import InvalidHandle
from rclpy.qos import QoSProfile, ReliabilityPolicy
from rclpy.serialization import deserialize_message
from sensor_msgs.msg import JointState
from std_msgs.msg import String

from ..app.controller import NO_MODEL
from ..app.robot_setup import load_robot_setup
from ..app.targets import pose_problem
from ..core.text import cut
from ..core.urdf import MAX_URDF_CHARS
from . import conversions as conv

# target_pose queue: reliable and deep enough that a burst of 100 targets published at once
# is received whole, so that every message gets its ik_result (the newest still wins: older
# ones are superseded). Best effort is one standard QoS override away
# (qos_overrides./target_pose.subscription.reliability, and .depth).
TARGET_DEPTH = 100
TARGET_QOS = QoSProfile(depth=TARGET_DEPTH, reliability=ReliabilityPolicy.RELIABLE)


def target_qos() -> QoSProfile:
    """A fresh copy of :data:`TARGET_QOS` (rclpy's QoS overrides change the profile they are
    given in place)."""
    return QoSProfile(depth=TARGET_QOS.depth, reliability=TARGET_QOS.reliability)
# At most this many queued targets are taken in one callback (a queue's worth: the loop ends
# even while targets keep coming as fast as they are taken).
TAKE_BATCH = TARGET_DEPTH
# A backlog of at most this many targets found queued together is solved in order, outside
# servo mode: a busy machine can hold the target thread up for a few periods of a stream it
# keeps up with (a tracking solve and its answer take well under a millisecond). A longer
# backlog means the node is behind the stream: all but the newest are superseded (PREEMPTED).
BACKLOG_SOLVED = 4


class NodeInputs:
    """Input callbacks of the node (which sets ``ik``, ``_values``, ``_topic_xml``,
    ``_target_sub``, ``_timer``, ``_timer_lock`` and has ``_model_args``)."""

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
            checker = self._checker_for(setup, self._values)
        except ValueError as exc:
            keeping = self.ik.setup.label if self.ik.setup is not None else "none"
            self.get_logger().error(f"robot_description message ignored, keeping robot "
                                    f"{keeping}: {exc}")
            return
        self._topic_xml = msg.data
        self.ik.install(setup, checker=checker)
        self.warm_up()

    def _on_joint_states(self, msg: JointState) -> None:
        with self.ik.lock:  # the robot must not change between the check and the update
            if self.ik.setup is None:
                return
            positions, problem = conv.joint_positions(msg, self.ik.setup.chain.joint_names,
                                                      self.ik.setup.model.joints)
            if not problem:
                self.ik.set_measured(positions, conv.joint_velocities(msg, positions),
                                     conv.stamp_seconds(msg.header.stamp))
        if problem:
            self.get_logger().warning(f"joint_states message ignored: {problem}",
                                      throttle_duration_sec=2.0)
        else:
            self._outside_joints(positions)

    def _on_target(self, msg: PoseStamped) -> None:
        """Take a target and every one queued behind it (at most :data:`TAKE_BATCH`). A
        backlog of at most :data:`BACKLOG_SOLVED` is solved in order (servo mode: only the
        newest); a longer one has all but the newest superseded (PREEMPTED) at once, and the
        newest solved. This runs on the target thread, not the one serving parameters and
        ``~/stop`` (``worker_groups``); during a long solve the watch takes the targets
        (``ros.long_solves``)."""
        self._take_and_work(msg, self._target_sub, self._submit_target)

    def _on_point(self, msg: PointStamped) -> None:
        """A target_point (its goal: ``target_point_goal``), and those queued behind it, as
        :meth:`_on_target` takes target_pose messages."""
        self._take_and_work(msg, self._point_sub, self._submit_point)

    def _take_and_work(self, msg, sub, submit) -> None:
        with self._watch.lock:
            self._backlog.append((submit, msg))
            for _ in range(TAKE_BATCH - 1):
                queued = self._take_queued(sub)
                if queued is None:
                    break
                self._backlog.append((submit, queued))
            behind = len(self._backlog) > BACKLOG_SOLVED or self.ik.settings.mode == "servo"
        while True:
            with self._watch.lock:  # the watch submits what is left of it before its takes
                if not self._backlog:
                    return
                if behind:  # each supersedes the one before: the newest is pending
                    self._submit_backlog()
                else:
                    submit, msg = self._backlog.popleft()
                    submit(msg)
            self._work()

    def _submit_backlog(self) -> None:
        """Submit every target of the backlog, oldest first (each supersedes the one before);
        with the watch's lock held."""
        while self._backlog:
            submit, msg = self._backlog.popleft()
            submit(msg)

    def _take_batch(self, limit: int = TAKE_BATCH) -> None:
        """Submit the backlog, then take and submit up to ``limit`` queued targets (the
        watch's take, with its lock held)."""
        self._submit_backlog()
        for _ in range(limit):
            msg = self._take_queued(self._target_sub)
            if msg is None:
                return
            self._submit_target(msg)

    def _submit_target(self, msg: PoseStamped) -> None:
        T, problem = conv.target_matrix(msg)
        info = {"frame_id": cut(msg.header.frame_id),  # a long one is cut in logs
                "target_stamp": conv.stamp_text(msg.header.stamp),
                "stamp_s": conv.stamp_seconds(msg.header.stamp)}
        self.ik.submit(T, msg.header.frame_id, info, problem, tag=msg.header)

    def _submit_point(self, msg: PointStamped) -> None:
        p = (msg.point.x, msg.point.y, msg.point.z)
        problem = pose_problem(p, (0.0, 0.0, 0.0, 1.0))
        T = np.eye(4)
        if not problem:
            T[:3, 3] = p
        info = {"frame_id": cut(msg.header.frame_id),
                "target_stamp": conv.stamp_text(msg.header.stamp),
                "stamp_s": conv.stamp_seconds(msg.header.stamp)}
        self.ik.submit(T, msg.header.frame_id, info, problem, tag=msg.header, point=True)

    def _take_queued(self, sub):
        """The next message already waiting on ``sub``, or None (never blocks; None as well
        once the subscription or the context is gone)."""
        def take():
            with sub.handle:
                got = sub.handle.take_message(sub.msg_type, sub.raw)
            return None if got is None else got[0]
        try:
            return self._quietly(take)
        except InvalidHandle:
            return None

    def _work(self) -> None:
        """Solve (or start the motion of) the pending target, and then any target the watch
        took meanwhile."""
        self._watch.begin()
        try:
            while True:
                if self.ik.work() and self.ik.start_timer:  # a motion from rest: ticks now
                    with self._timer_lock:
                        self._timer.reset()
                if self._watch.end(self.ik.has_pending):
                    return
        except BaseException:  # the watch must not go on taking beside this thread
            self._watch.end(lambda: False)
            raise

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

    def _on_start(self, request, response):
        """``~/start``: release the latch of ``~/stop``; targets are taken again."""
        response.message = self.ik.start()
        response.success = True
        self.get_logger().info(f"~/start: {response.message}")
        return response

    def _problem(self) -> str:
        """Why the node cannot work now (for the periodic status), or ``""``."""
        with self.ik.lock:
            if self.ik.setup is None:
                return f"{NO_MODEL}: waiting for robot_description"
            if not self.ready:
                return "warming up the solver"
            if self.ik.settings.measured_required and self.ik.measured is None:
                return ("no joint_states yet: targets are refused until a complete message "
                        "arrives")
            if self.ik.stopped:
                return "stopped: targets are refused until ~/start"
            return self.ik.joint_states_problem() or self.ik.command_problem()


__all__ = ["TARGET_DEPTH", "TARGET_QOS", "TAKE_BATCH", "NodeInputs", "target_qos"]
