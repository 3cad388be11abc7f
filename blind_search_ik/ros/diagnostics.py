"""The node's status on ``/diagnostics`` once per second, as diagnostic_updater does.

One DiagnosticStatus named ``<fully qualified node name>: inverse kinematics``
(the namespace keeps several arms apart), ``hardware_id`` the robot's name,
with the counters since start and the last window's solve-time p50 / p99 and
success rate (:func:`app.status.status_report`). Details of single targets
are in the log (and on ``ik_result``), not here.
"""

from __future__ import annotations

from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus, KeyValue

from ..app.status import status_report

PERIOD = 1.0  # [s], diagnostic_updater's default
LEVELS = {0: DiagnosticStatus.OK, 1: DiagnosticStatus.WARN, 2: DiagnosticStatus.ERROR}


class DiagnosticsTask:
    """A 1 Hz timer on a node that publishes the controller's status."""

    def __init__(self, node, controller, problem):
        """Start the timer.

        Args:
            node: the rclpy node.
            controller: its :class:`~blind_search_ik.app.controller.IkController`.
            problem: ``problem() -> str``: why the node cannot work now, or ``""``.
        """
        self.node, self.controller, self.problem = node, controller, problem
        self.name = f"{node.get_fully_qualified_name()}: inverse kinematics"
        self.publisher = node.create_publisher(DiagnosticArray, "/diagnostics", 10)
        self.timer = node.create_timer(PERIOD, self.publish)

    def publish(self) -> None:
        """Take the window and publish one status."""
        if not self.node.context.ok():
            return
        ik = self.controller
        with ik.lock:  # the controller's state, copied in one go (other threads change it)
            kinds, times = ik.window.take()
            stats, setup = dict(ik.stats), ik.setup
            problem = self.problem()
        level, message, values = status_report(stats, kinds, times, PERIOD, problem)
        status = DiagnosticStatus(level=LEVELS[level], name=self.name, message=message,
                                  hardware_id=setup.name if setup is not None else "")
        status.values = [KeyValue(key=k, value=v) for k, v in values]
        out = DiagnosticArray(status=[status])
        out.header.stamp = self.node.get_clock().now().to_msg()
        self.node.publish_if_live(self.publisher, out)  # dropped quietly once the context is gone


__all__ = ["PERIOD", "DiagnosticsTask"]
