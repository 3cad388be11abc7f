"""Targets and their frames, with no ROS import.

* :func:`pose_problem` / :func:`pose_matrix`: check and convert a target pose
  (position [m], quaternion x y z w).
* :func:`frame_transform`: ``T_base_frame`` of a URDF link at given joint values.
"""

from __future__ import annotations

import math

import numpy as np

from ..core import kinematics as kin
from ..core.text import short, short_list
from ..core.urdf import RobotModel

# A target quaternion whose norm differs from 1 by more than this is rejected;
# smaller deviations (rounding in other tools) are normalised away.
QUAT_NORM_TOLERANCE = 1e-3


class UnknownFrame(ValueError):
    """A target's frame_id is neither empty, the base link, nor a link of the URDF."""


def pose_problem(position, quat_xyzw, tolerance: float = QUAT_NORM_TOLERANCE) -> str:
    """Why a target pose cannot be used, or ``""`` if it can.

    Args:
        position: ``(3,)`` position [m].
        quat_xyzw: ``(4,)`` orientation quaternion in ROS order.
        tolerance: largest accepted ``|norm - 1|`` of the quaternion [-].
    """
    # plain floats: this runs for every target message, and numpy costs ~100 us here
    p = [float(v) for v in position]
    q = [float(v) for v in quat_xyzw]
    if not all(math.isfinite(v) for v in p):
        return f"the position contains NaN or inf: {p}"
    if not all(math.isfinite(v) for v in q):
        return f"the orientation contains NaN or inf: {q}"
    norm = math.sqrt(sum(v * v for v in q))
    if norm < 1e-9:
        return "the orientation is a zero quaternion (x = y = z = w = 0)"
    if abs(norm - 1.0) > tolerance:
        return (f"the orientation quaternion has norm {norm:.6g}; it must be a unit "
                f"quaternion (|norm - 1| <= {tolerance:g})")
    return ""


def pose_matrix(position, quat_xyzw) -> np.ndarray:
    """``(4, 4)`` transform of a position ``(3,)`` [m] and a quaternion ``(4,)`` (x y z w,
    normalised here).

    Plain floats and one array at the end: this runs for every target message (1,000 a
    second under load), where numpy's small-array calls cost about ten times as much.

    Raises:
        ValueError: for a quaternion that is not finite or has zero length.
    """
    x, y, z, w = (float(v) for v in quat_xyzw)
    norm = math.sqrt(x * x + y * y + z * z + w * w)
    if not (math.isfinite(norm) and norm >= 1e-12):
        kin.quat_xyzw_to_matrix(quat_xyzw)  # raises with its reason
    x, y, z, w = x / norm, y / norm, z / norm, w / norm
    px, py, pz = (float(v) for v in position)
    return np.array([[1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w), px],
                     [2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w), py],
                     [2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y), pz],
                     [0.0, 0.0, 0.0, 1.0]])


def frame_transform(model: RobotModel, base_link: str, frame_id: str,
                    positions: dict) -> np.ndarray:
    """``(4, 4)`` ``T_base_frame``: where a target's frame is, in the chain's base frame.

    Args:
        model: the robot's link tree.
        base_link: the chain's base link.
        frame_id: the target's frame; ``""`` or the base link (a leading ``/``
            is ignored) mean the base frame itself.
        positions: joint name -> value [rad] or [m]; joints not named are at 0.

    Raises:
        UnknownFrame: if ``frame_id`` is not a link of the model.
    """
    frame = frame_id.lstrip("/")
    if frame in ("", base_link):
        return np.eye(4)
    if frame not in model.links:
        raise UnknownFrame(f"unknown frame {short(frame_id)}; known frames: '' (the base), "
                           f"{short_list(model.links)[1:-1]}")
    return model.T_link_link(base_link, frame, positions)


__all__ = ["QUAT_NORM_TOLERANCE", "UnknownFrame", "pose_problem", "pose_matrix",
           "frame_transform"]
