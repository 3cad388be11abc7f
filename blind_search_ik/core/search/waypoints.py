"""The rules for approaching a far target in increments, shared by the solver and servo motion."""

from __future__ import annotations

import math


def segment_count(distance: float, angle: float, linear_step: float,
                  angular_step: float) -> int:
    """Number of equal increments (at least 1) so that none is longer than the steps.

    Args:
        distance: straight-line distance to cover [m].
        angle: rotation to cover [rad] (0 for position-only).
        linear_step: largest position increment [m].
        angular_step: largest rotation increment [rad].

    A ratio within 1e-9 above an integer counts as that integer, so an exact
    multiple of the step (up to rounding) gives no extra, tiny increment.
    """
    return max(1, math.ceil(distance / linear_step - 1e-9),
               math.ceil(angle / angular_step - 1e-9))


def waypoint_orientation_tolerance(waypoint_tolerance: float, length_scale: float) -> float:
    """Orientation tolerance [rad] of an intermediate waypoint.

    Args:
        waypoint_tolerance: its position tolerance [m].
        length_scale: the chain's ``Chain.length_scale()`` [m], finite even
            when an unbounded sliding joint makes the reach infinite.
    """
    return waypoint_tolerance / length_scale
