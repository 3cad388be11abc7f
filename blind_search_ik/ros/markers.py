"""``visualization_msgs/MarkerArray`` -> live obstacles (:mod:`blind_search_ik.app.obstacles`)."""

from __future__ import annotations

from visualization_msgs.msg import MarkerArray

from ..app.obstacles import MarkerSpec
from ..app.targets import pose_matrix, pose_problem


def marker_specs(msg: MarkerArray) -> tuple:
    """The markers of a MarkerArray as :class:`MarkerSpec` records, in order.

    Returns:
        ``(specs, refused)``: ``refused`` has one reason per marker whose pose is not
        finite or whose orientation is not a unit quaternion (``DELETE`` and
        ``DELETEALL`` markers need no pose and are never refused here).
    """
    specs, refused = [], []
    for m in msg.markers:
        p, o = m.pose.position, m.pose.orientation
        position, quat = (p.x, p.y, p.z), (o.x, o.y, o.z, o.w)
        T = None
        if m.action in (m.ADD, m.MODIFY):
            problem = pose_problem(position, quat)
            if problem:
                refused.append(f"marker {m.ns}/{m.id}: {problem}")
                continue
            T = pose_matrix(position, quat)
        specs.append(MarkerSpec(m.ns, int(m.id), int(m.type), int(m.action),
                                (m.scale.x, m.scale.y, m.scale.z), T, m.header.frame_id))
    return specs, refused
