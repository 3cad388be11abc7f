"""Conversions between ROS messages and the numpy types of the core."""

from __future__ import annotations

import math

import numpy as np
from diagnostic_msgs.msg import DiagnosticStatus
from geometry_msgs.msg import Pose, PoseStamped
from sensor_msgs.msg import JointState

from ..app.targets import pose_matrix, pose_problem
from ..core.text import short_list
from ..core import kinematics as kin


def pose_arrays(pose: Pose):
    """``(position (3,) [m], quaternion (4,) x y z w)`` of a geometry_msgs/Pose."""
    p, q = pose.position, pose.orientation
    return np.array([p.x, p.y, p.z], float), np.array([q.x, q.y, q.z, q.w], float)


def target_matrix(msg: PoseStamped):
    """Check and convert a target.

    Returns:
        ``(T_frame_target (4, 4) or None, problem)``; ``problem`` is ``""`` when
        the pose is valid, else why it is not (NaN, zero or non-unit quaternion).
    """
    p, o = msg.pose.position, msg.pose.orientation
    position, quat = (p.x, p.y, p.z), (o.x, o.y, o.z, o.w)  # plain floats: no arrays here
    problem = pose_problem(position, quat)
    return (None, problem) if problem else (pose_matrix(position, quat), "")


def pose_stamped(T: np.ndarray, frame_id: str = "", stamp=None) -> PoseStamped:
    """geometry_msgs/PoseStamped of a ``(4, 4)`` transform [m]."""
    msg = PoseStamped()
    msg.header.frame_id = frame_id
    if stamp is not None:
        msg.header.stamp = stamp
    x, y, z = (float(v) for v in T[:3, 3])
    msg.pose.position.x, msg.pose.position.y, msg.pose.position.z = x, y, z
    qx, qy, qz, qw = (float(v) for v in kin.matrix_to_quat_xyzw(T[:3, :3]))
    o = msg.pose.orientation
    o.x, o.y, o.z, o.w = qx, qy, qz, qw
    return msg


def joint_positions(msg: JointState, required, known=None) -> tuple:
    """Read a measured JointState, matching by name.

    Args:
        msg: the message.
        required: joint names that must be present (the chain's).
        known: if given, only these names are kept (the URDF's joints): a message with
            100,000 names keeps no more than the robot has.

    Returns:
        ``(positions dict or None, problem)``: None and the reason when the
        message is unusable (lengths differ, duplicate or missing names, NaN).
        Names the chain does not use are kept (they move other links), of ``known`` only.
    """
    if len(msg.name) != len(msg.position):
        return None, (f"{len(msg.name)} names but {len(msg.position)} positions; the lengths "
                      "must match")
    if len(set(msg.name)) != len(msg.name):
        return None, f"duplicate joint names in {short_list(msg.name)}"
    positions = dict(zip(msg.name, (float(v) for v in msg.position)))
    if known is not None:
        positions = {n: v for n, v in positions.items() if n in known}
    missing = [n for n in required if n not in positions]
    if missing:
        return None, f"missing joints {short_list(missing)} (got {short_list(msg.name)})"
    bad = [n for n in required if not math.isfinite(positions[n])]
    if bad:
        return None, f"NaN or inf positions for joints {short_list(bad)}"
    return positions, ""


def joint_velocities(msg: JointState, positions: dict) -> dict:
    """name -> measured velocity of the names in ``positions`` (empty when the message has
    no velocities, or not one per name, or a NaN)."""
    if len(msg.velocity) != len(msg.name):
        return {}
    out = {n: float(v) for n, v in zip(msg.name, msg.velocity) if n in positions}
    return out if all(math.isfinite(v) for v in out.values()) else {}


def stamp_seconds(stamp) -> float:
    """A builtin_interfaces/Time in seconds (0.0 for an unset stamp)."""
    return stamp.sec + stamp.nanosec * 1e-9


def stamp_text(stamp) -> str:
    """``sec.nanosec`` text of a builtin_interfaces/Time."""
    return f"{stamp.sec}.{stamp.nanosec:09d}"


def diagnostic_values(status: DiagnosticStatus) -> dict:
    """key -> value text of a DiagnosticStatus."""
    return {kv.key: kv.value for kv in status.values}

