"""The paper's error terms (eqs 12-16) and their weighted total, batched.

Frames: ``E`` is the end effector (the chain tip), ``T`` the target, both in
the base frame ``B``. Every function takes ``T_base_tip: (B, 4, 4)`` and one
``T_base_target: (4, 4)``.
"""

from __future__ import annotations

import numpy as np

from .kinematics import rotation_angle

METRICS = ("squared", "paper")


def _check(T_base_tip: np.ndarray, T_base_target: np.ndarray) -> None:
    if T_base_tip.ndim < 2 or T_base_tip.shape[-2:] != (4, 4):
        raise ValueError(f"T_base_tip: expected (..., 4, 4), got {T_base_tip.shape}")
    if T_base_target.shape != (4, 4):
        raise ValueError(f"T_base_target: expected (4, 4), got {T_base_target.shape}")


def position_error(T_base_tip: np.ndarray, T_base_target: np.ndarray) -> np.ndarray:
    """``|e_T|``: distance [m] between the tip and target origins (eq 14 without Kp)."""
    _check(T_base_tip, T_base_target)
    return np.linalg.norm(T_base_target[:3, 3] - T_base_tip[..., :3, 3], axis=-1)


def axis_errors(T_base_tip: np.ndarray, T_base_target: np.ndarray):
    """The alignment errors ``e_ax = 1 - x_E . x_T`` and ``e_ay = 1 - y_E . y_T`` (eqs 12-13).

    Returns:
        ``(e_ax, e_ay)``, each ``(...,)`` in ``[0, 2]``.
    """
    _check(T_base_tip, T_base_target)
    e_ax = 1.0 - T_base_tip[..., :3, 0] @ T_base_target[:3, 0]
    e_ay = 1.0 - T_base_tip[..., :3, 1] @ T_base_target[:3, 1]
    return e_ax, e_ay


def orientation_error(T_base_tip: np.ndarray, T_base_target: np.ndarray) -> np.ndarray:
    """Angle [rad] of the rotation that takes the tip's axes onto the target's."""
    _check(T_base_tip, T_base_target)
    R_tip_target = np.swapaxes(T_base_tip[..., :3, :3], -1, -2) @ T_base_target[:3, :3]
    return rotation_angle(R_tip_target)


def total_error(T_base_tip: np.ndarray, T_base_target: np.ndarray, Kp: float = 1.0,
                Ka: float = 1.0, metric: str = "squared", length: float = 1.0,
                position_only: bool = False) -> np.ndarray:
    """The weighted total error ``e_total`` that the search minimises.

    * ``"paper"``: eq 16 as written, ``Kp |e_T| + Ka (e_ax + e_ay)``, with
      ``Kp`` in [1/m].
    * ``"squared"`` (default): ``Kp (|e_T| / length)^2 + Ka (e_ax + e_ay)``.
      The paper's ``1 - cos`` terms are quadratic in the angle, so squaring
      the position term gives both terms the same order near the goal; with
      eq 16 the linear position term swamps the angular one and orientation
      stalls near 1e-2 rad. ``length`` [m] (the chain's reach) makes ``Kp``
      dimensionless.

    Args:
        T_base_tip: ``(..., 4, 4)`` tip poses.
        T_base_target: ``(4, 4)`` target pose.
        Kp: position weight (``>= 0``).
        Ka: axis-alignment weight (``>= 0``); ignored when ``position_only``.
        metric: ``"squared"`` or ``"paper"``.
        length: length scale [m] of the squared metric.
        position_only: drop the alignment terms.

    Returns:
        ``(...,)`` total errors, ``>= 0``.
    """
    if metric not in METRICS:
        raise ValueError(f"metric must be one of {METRICS}, got {metric!r}")
    pos = position_error(T_base_tip, T_base_target)
    e_pos = Kp * pos if metric == "paper" else Kp * (pos / length) ** 2
    if position_only:
        return e_pos
    e_ax, e_ay = axis_errors(T_base_tip, T_base_target)
    return e_pos + Ka * (e_ax + e_ay)
