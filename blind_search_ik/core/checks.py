"""Checks of a target before any search: is it a rigid transform, is it within reach."""

from __future__ import annotations

import numpy as np

from .chain import Chain
from .result import OUT_OF_REACH


def reach_problem(chain: Chain, T: np.ndarray, tolerance: float,
                  reach: float | None = None) -> str:
    """``"out of reach: ..."`` when ``T`` is farther from the first joint than the chain
    can extend (by more than ``tolerance`` [m]), else ``""``.

    Args:
        chain: the chain.
        T: ``(4, 4)`` target in the base frame.
        tolerance: allowance beyond the reach bound [m].
        reach: ``chain.reach()`` if already known.
    """
    dist = float(np.linalg.norm(T[:3, 3] - chain.first_joint_origin()))
    reach = chain.reach() if reach is None else reach
    if dist > reach + tolerance:
        return (f"{OUT_OF_REACH}: the target is {dist:.4g} m from the first joint, the chain "
                f"reaches {reach:.4g} m")
    return ""


def target_problem(T: np.ndarray) -> str:
    """Why ``T`` is not a rigid transform, or "" if it is one."""
    if not np.all(np.isfinite(T)):
        return "the matrix contains NaN or inf"
    if np.abs(T[3] - _BOTTOM).max() > 1e-9:
        return f"the last row must be [0, 0, 0, 1], got {T[3].tolist()}"
    R = T[:3, :3]
    det = (R[0, 0] * (R[1, 1] * R[2, 2] - R[1, 2] * R[2, 1])
           - R[0, 1] * (R[1, 0] * R[2, 2] - R[1, 2] * R[2, 0])
           + R[0, 2] * (R[1, 0] * R[2, 1] - R[1, 1] * R[2, 0]))
    if np.abs(R.T @ R - _EYE3).max() > 1e-6 or det < 0:
        return "the upper-left 3x3 block is not a rotation matrix"
    return ""


_BOTTOM = np.array([0.0, 0.0, 0.0, 1.0])
_EYE3 = np.eye(3)
