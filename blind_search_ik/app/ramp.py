"""Velocity and acceleration caps on one streamed step, with no ROS import.

A motion streams one command per control period. Its step ``dq`` [rad or m
per period] is the commanded velocity times the period, so the caps are:

* velocity: ``|dq_i| <= cap_i`` (``velocity_limit_scale * velocity_i * dt``);
* acceleration: ``|dq_i - dq_prev_i| <= acc_i`` with ``acc_i = cap_i * dt /
  acceleration_time``: a joint needs ``acceleration_time`` [s] to reach its
  velocity cap from rest (URDF has no acceleration limits).

:func:`ramp_step` keeps all joints on the straight step toward the target
(one factor for all) whenever the previous step allows it, and on the final
target it slows down in time to stop there (the last step is at most
``acc``, so stopping after it is within the cap too).
"""

from __future__ import annotations

import numpy as np


def cap_step(q_from: np.ndarray, q_to: np.ndarray, caps: np.ndarray | None):
    """Move from ``q_from`` toward ``q_to``, all joints scaled by one factor.

    Args:
        q_from: ``(n,)`` last setpoint.
        q_to: ``(n,)`` where to go.
        caps: ``(n,)`` largest change per joint, or None for no cap.

    Returns:
        ``(q_next, reached)``: the next setpoint, and whether it is ``q_to``.
    """
    q_to = np.asarray(q_to, dtype=float)
    if caps is None:
        return q_to.copy(), True
    dq = q_to - q_from
    finite = np.isfinite(caps)
    ratio = float(np.max(np.abs(dq[finite]) / caps[finite], initial=0.0))
    if ratio <= 1.0:
        return q_to.copy(), True
    return q_from + dq / ratio, False




def stop_speed(remaining: np.ndarray, acc: np.ndarray) -> np.ndarray:
    """Largest step from which a joint still stops within ``remaining`` [rad or m].

    Steps that shrink by ``acc`` every period cover ``v + (v - acc) + ... =
    v**2 / (2 acc) + v / 2``; this is that distance's inverse, written as
    ``2 r / (sqrt(1/4 + 2 r / acc) + 1/2)``: the textbook form ``acc (sqrt(1/4 + 2 r /
    acc) - 1/2)`` cancels to exactly 0 for ``r`` below about ``1e-17 acc``, and a joint
    left that close to its goal then never moved again (a servo run that streamed the
    same setpoint for ever).
    """
    r = np.abs(remaining)
    return 2.0 * r / (np.sqrt(0.25 + 2.0 * r / acc) + 0.5)


def ramp_step(q, target, dq_prev, caps, acc, final: bool, beyond=None):
    """One step from ``q`` toward ``target`` under the velocity and acceleration caps.

    Args:
        q: ``(n,)`` last command.
        target: ``(n,)`` where to go.
        dq_prev: ``(n,)`` the last step (zero from rest).
        caps: ``(n,)`` largest step per joint, or None (no caps at all).
        acc: ``(n,)`` largest change of the step per joint, or None (no
            acceleration cap).
        final: ``target`` is where the motion ends: arrive at rest.
        beyond: ``(n,)`` an estimate of the path left after ``target`` per
            joint [rad or m] (a waypoint): the speed stays low enough to stop
            within it. None: no such limit.

    Returns:
        ``(q_next, reached)``; ``reached`` is True when ``q_next`` is
        ``target`` (final), or for a waypoint on the way, when the step
        passes through it at the current speed or ends within one
        acceleration step of it.
    """
    q, target = np.asarray(q, dtype=float), np.asarray(target, dtype=float)
    if caps is None or acc is None:
        return cap_step(q, target, caps)
    q_cap, _ = cap_step(q, target, caps)
    d, dq_prev = q_cap - q, np.asarray(dq_prev, dtype=float)
    passing = False
    if not final:  # a waypoint on the way: pass through it at the current speed
        finite = np.isfinite(caps)
        s_d = float(np.max(np.abs(d[finite]) / caps[finite], initial=0.0))
        s_prev = float(np.max(np.abs(dq_prev[finite]) / caps[finite], initial=0.0))
        passing = 0.0 < s_d < s_prev
        if passing:
            d = d * (min(s_prev, 1.0) / s_d)
    moving = np.abs(d) > 0.0
    hi = 1.0
    if (final or beyond is not None) and np.any(moving):
        left = np.abs(target - q) + (0.0 if final else np.abs(beyond))
        hi = min(1.0, float(np.min(stop_speed(left, acc)[moving] / np.abs(d[moving]))))
    a, b = (dq_prev - acc)[moving] / d[moving], (dq_prev + acc)[moving] / d[moving]
    lo_f = float(np.max(np.minimum(a, b), initial=-np.inf))
    hi_f = min(hi, float(np.min(np.maximum(a, b), initial=np.inf)))
    still_ok = bool(np.all(np.abs(dq_prev[~moving]) <= acc[~moving]))
    if still_ok and max(lo_f, 0.0) <= hi_f:
        dq = d * hi_f  # one factor for all joints: on the straight step
    else:  # the previous step points elsewhere: each joint turns as fast as it may
        dq = np.clip(d * hi, dq_prev - acc, dq_prev + acc)
    dq = np.clip(dq, -caps, caps)
    q_next = q + dq
    if final:
        reached = bool(np.all(np.abs(target - q_next) <= 1e-9 * acc))  # rounding: snap
        if reached:
            q_next = target.copy()
    else:
        reached = passing or bool(np.all(np.abs(target - q_next) <= acc))
    return q_next, reached


__all__ = ["cap_step", "stop_speed", "ramp_step"]
