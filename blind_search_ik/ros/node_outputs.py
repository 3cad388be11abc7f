"""The node's outputs: the controller's sinks (commands, the flag, ik_result, log lines),
all quiet once the context is gone (SIGINT or SIGTERM during a callback). A mixin of
:class:`~.node.BlindSearchIkNode`."""

from __future__ import annotations

import math
import time

from rclpy.impl.implementation_singleton import rclpy_implementation as _rclpy
from std_msgs.msg import Bool

from . import service
from .commands import command_message

WARNING_PERIOD = 1.0  # [s] at most one failure warning per outcome code in this time


class NodeOutputs:
    """Publishing of the node (which sets ``_commands``, ``_command_kind``, ``_flags``,
    ``_results`` and ``_result_type``)."""

    def _results_wanted(self) -> bool:
        """True while someone subscribes to ik_result (False once the context is gone)."""
        return self._quietly(lambda: self._results.get_subscription_count() > 0, False)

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

    def publish_if_live(self, publisher, msg) -> None:
        """Publish ``msg`` on ``publisher`` (one of this node's), unless the context went
        down: then the message is dropped quietly (the process is ending)."""
        self._quietly(lambda: publisher.publish(msg))

    def _emit_setpoint(self, command) -> None:
        self.publish_if_live(self._commands, command_message(self._command_kind[0], command,
                                                   self.get_clock().now().to_msg()))

    def _emit_outcome(self, ok: bool, rejected: bool, reason: str, values: dict) -> None:
        """Publish a finished target's error flag; log a failure with its reason."""
        if not self._live():
            return
        self.publish_if_live(self._flags, Bool(data=not ok))
        if not ok and self._warning_due(values.get("code", values["outcome"])):
            self.get_logger().warning(f"target in frame {values['frame_id']!r} "
                                      f"{values['outcome']}: {reason}")

    def _warning_due(self, kind, now: float | None = None) -> bool:
        """True when no failure warning of this ``kind`` (an outcome code, or ``"paused"``)
        was logged within the last WARNING_PERIOD [s] (monotonic clock), and marks it
        logged: each kind of failure is throttled on its own, so a NaN target's warning
        does not hide an out-of-reach or unknown-frame one that follows it."""
        now = time.monotonic() if now is None else now
        last = self.__dict__.setdefault("_warned_at", {})
        if now - last.get(kind, -math.inf) < WARNING_PERIOD:
            return False
        last[kind] = now
        return True

    def _emit_result(self, header, outcome) -> None:
        """Publish a finished target's IkResult (its header verbatim)."""
        # One message object, filled again each time: the controller calls its sinks with its
        # lock held, one at a time, and publishing serializes the message at once.
        self._result_msg = service.ik_result(self._result_type, header, outcome,
                                             getattr(self, "_result_msg", None))
        self.publish_if_live(self._results, self._result_msg)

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


__all__ = ["NodeOutputs"]
