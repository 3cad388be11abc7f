"""The ``compute_ik`` service and the ``ik_result`` messages (blind_search_ik_interfaces).

The interface package is optional: :func:`load_interfaces` returns None when it
does not import (a colcon user who built only the Python package), and the
node then runs without the service and the topic.
"""

from __future__ import annotations

import importlib

from ..app import outcomes as oc
from ..app.goals import TermRequest
from ..app.query import IkQuery, QueryAnswerer
from .conversions import pose_arrays

INTERFACE_PACKAGE = "blind_search_ik_interfaces"
# Private to the node (/<node>/compute_ik): /compute_ik is move_group's GetPositionIK.
SERVICE_NAME = "~/compute_ik"


def load_interfaces():
    """``(IkResult, ComputeIK)`` of the interface package, or ``(None, reason)``."""
    try:
        msg = importlib.import_module(f"{INTERFACE_PACKAGE}.msg")
        srv = importlib.import_module(f"{INTERFACE_PACKAGE}.srv")
        return msg.IkResult, srv.ComputeIK
    except (ImportError, AttributeError) as exc:
        return None, f"{type(exc).__name__}: {exc}"


def fill(msg, outcome: oc.IkOutcome):
    """Set the outcome fields of an IkResult or a ComputeIK response; returns ``msg``."""
    msg.error_code = int(outcome.code)
    msg.message = outcome.message
    msg.solution.name = list(outcome.joint_names)
    msg.solution.position = [float(v) for v in outcome.positions]
    msg.position_error = float(outcome.position_error)
    msg.orientation_error = float(outcome.orientation_error)
    msg.iterations = int(outcome.iterations)
    msg.solve_time = float(outcome.solve_time)
    msg.term_names = [name for name, _ in outcome.term_errors]
    msg.term_errors = [error for _, error in outcome.term_errors]
    return msg


def ik_result(result_type, header, outcome: oc.IkOutcome, msg=None):
    """An IkResult for a topic target: its header verbatim, then the outcome.

    Args:
        result_type: the IkResult class.
        header: the target's std_msgs/Header.
        outcome: its outcome.
        msg: an IkResult to fill again instead of a new one (every field is set; rclpy
            serializes a message when it is published, so one object can carry them all).
    """
    msg = result_type() if msg is None else msg
    msg.header = header
    return fill(msg, outcome)


def _xyz(v) -> tuple:
    return (float(v.x), float(v.y), float(v.z))


def term_request(msg) -> TermRequest:
    """The plain values of a GoalTerm message (checked later, by the core's build_term)."""
    position, quat = pose_arrays(msg.target)
    return TermRequest(
        msg.kind, msg.name, msg.link, msg.frame_id, (tuple(position), tuple(quat)),
        _xyz(msg.point), _xyz(msg.axis), _xyz(msg.normal), _xyz(msg.direction),
        _xyz(msg.position_bounds), _xyz(msg.rotation_bounds), float(msg.position_tolerance),
        float(msg.orientation_tolerance), float(msg.weight), tuple(float(v) for v in msg.q_ref))


def query_of(request) -> IkQuery:
    """The plain-values question of a ComputeIK request (an interface package built before
    ``avoid_collisions`` existed: true, its default)."""
    position, quat = pose_arrays(request.target.pose)
    return IkQuery(tuple(position), tuple(quat), request.target.header.frame_id,
                   tuple(request.seed.name), tuple(request.seed.position),
                   float(request.timeout), tuple(term_request(t) for t in request.terms),
                   bool(getattr(request, "avoid_collisions", True)))


class ComputeIkServer:
    """Serves ``compute_ik`` on a node from an IkController, with its own solver.

    The callback group should be mutually exclusive (one question at a time:
    the answerer's solver is not shared across threads).
    """

    def __init__(self, node, controller, srv_type, callback_group, name: str = "~/compute_ik"):
        self.controller = controller
        self.answerer = QueryAnswerer()
        self.log = lambda level, text: getattr(node.get_logger(), level)(text)
        self.service = node.create_service(srv_type, name, self, callback_group=callback_group)

    def __call__(self, request, response):
        """Answer one request (the service callback)."""
        ctl = self.controller
        snapshot = ctl.snapshot()  # the controller's lock only for the copy, never the solve
        if snapshot.setup is None:
            return fill(response, oc.no_robot_outcome(
                oc.FAILURE, f"{oc.NO_MODEL}: waiting for robot_description"))
        try:
            outcome = self.answerer.answer(snapshot, query_of(request), ctl.is_current)
        except Exception as exc:  # an answer, never a dead service
            self.log("error", f"compute_ik: internal error: {exc!r}")
            outcome = oc.make_outcome(snapshot.setup.chain, oc.FAILURE,
                                      f"internal error: {exc!r}", snapshot.q)
        return fill(response, outcome)


__all__ = ["INTERFACE_PACKAGE", "load_interfaces", "fill", "ik_result", "term_request",
           "query_of",
           "ComputeIkServer"]
