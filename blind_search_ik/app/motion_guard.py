"""Streamed motions near obstacles, with no ROS import: the slow-down and the stop.

As moveit_servo's collision check: a velocity scale falls from 1, at
``collision_slowdown_distance``, to 0 at the motions' floor (``PATH_SHARE`` x
``collision_margin``: the distance a motion keeps on its way; answers keep the whole
margin). The scale lowers the velocity caps of the motion in progress, never faster than
the acceleration cap allows (one period lowers a cap by at most one acceleration step), and
never below ``MIN_SCALE`` of them: a motion headed into an obstacle arrives slowly at its
last safe step instead of creeping toward the floor for ever.

The stop: every step is checked before it goes out (:func:`step_refusal`): the joint segment
from the last command to it, and the path the arm brakes along from it (all joints slowed by
one factor, by the acceleration cap per period, as :class:`commands.BrakeRun` and
:func:`profile.braking_tail` do), must keep the floor; the motion's last step (its answer)
keeps the whole margin. A step that fails is not sent; the arm
brakes from the last step sent, whose braking path was checked when it went out.

Distances come from the checker's sphere proxies first (never above the true distance, so
a proxy that keeps the floor settles it), and from the exact check (coal) where they do not.
"""

from __future__ import annotations

import math

import numpy as np

from .collision_setup import PATH_SHARE, PATH_STEP

MIN_SCALE = 0.1  # the slow-down never lowers the velocity caps below this share of them


def floor_of(checker) -> float:
    """The smallest distance [m] a motion keeps on its way: ``PATH_SHARE`` x the margin."""
    return PATH_SHARE * checker.margin


def slowdown_scale(distance: float, floor: float, slowdown: float) -> float:
    """The velocity scale at ``distance`` [m]: 1 from ``slowdown`` [m] on, 0 at ``floor`` [m]
    and below, linear between; ``slowdown <= floor`` (off): 1 above the floor."""
    if distance <= floor:
        return 0.0
    if slowdown <= floor or distance >= slowdown:
        return 1.0
    return (distance - floor) / (slowdown - floor)


def _distances(checker, Q: np.ndarray, floor: float):
    """The first row of ``Q (k, n)`` closer than ``floor`` [m]: ``(index, Verdict)``, or
    ``(None, None)`` when every row keeps it (proxies first, exact where they do not)."""
    proxy = checker.clearance(Q) + checker.margin
    for i in np.nonzero(proxy < floor)[0]:
        verdict = checker.verify(Q[i])
        if verdict.distance < floor:
            return int(i), verdict
    return None, None


def distance_at(checker, q, above: float) -> float:
    """The distance [m] at ``q (n,)``: the proxy's when it is at least ``above`` [m] (the true
    one is then too), else the exact one."""
    q = np.asarray(q, dtype=float)
    proxy = float(checker.clearance(q[None])[0]) + checker.margin
    return proxy if proxy >= above else float(checker.verify(q).distance)


def cap_scale(checker, q, dq, caps, acc) -> float:
    """The factor of the velocity caps for the next step from ``q (n,)`` after step
    ``dq (n,)``: :func:`slowdown_scale` of the distance at ``q``, at least ``MIN_SCALE``, and
    at most one acceleration step below the speed the arm has (so the lowered cap brakes it
    within the acceleration cap).

    Args:
        checker: the CollisionChecker (its ``slowdown_distance`` [m], 0: off).
        q: ``(n,)`` the last command [rad or m].
        dq: ``(n,)`` its step [rad or m per period].
        caps: ``(n,)`` the velocity caps per period [rad or m].
        acc: ``(n,)`` the acceleration caps per period, or None (no ramp).
    """
    slowdown = float(getattr(checker, "slowdown_distance", 0.0))
    floor = floor_of(checker)
    if slowdown <= floor:
        return 1.0
    target = max(MIN_SCALE, slowdown_scale(distance_at(checker, q, slowdown), floor, slowdown))
    if target >= 1.0:
        return 1.0
    caps = np.asarray(caps, dtype=float)
    finite = np.isfinite(caps) & (caps > 0.0)
    speed = float(np.max(np.abs(np.asarray(dq, float)[finite]) / caps[finite], initial=0.0))
    step = 1.0 if acc is None else float(np.min(np.asarray(acc)[finite] / caps[finite],
                                                initial=1.0))
    return min(1.0, max(target, speed - step))


def brake_end(q, dq, acc) -> np.ndarray:
    """Where the arm comes to rest from ``q (n,)`` after step ``dq (n,)`` when every joint
    slows by one factor, by at most ``acc (n,)`` per period (None: at once)."""
    q, dq = np.asarray(q, dtype=float), np.asarray(dq, dtype=float)
    moving = dq != 0.0
    if acc is None or not np.any(moving):
        return q.copy()
    rate = min(1.0, float(np.min(np.asarray(acc)[moving] / np.abs(dq[moving]))))
    k = np.arange(1, int(math.ceil(1.0 / rate)) + 1)
    return q + dq * float(np.sum(np.maximum(0.0, 1.0 - rate * k)))


def _samples(q_a: np.ndarray, q_b: np.ndarray, first: bool) -> np.ndarray:
    """Points of the segment ``q_a -> q_b`` every ``PATH_STEP`` [rad or m] of the largest joint
    move, its end included (its start too when ``first``)."""
    k = max(1, int(math.ceil(float(np.max(np.abs(q_b - q_a), initial=0.0)) / PATH_STEP)))
    s = np.linspace(0.0, 1.0, k + 1)[0 if first else 1:]
    return q_a + s[:, None] * (q_b - q_a)


def step_refusal(checker, q_prev, q, dq, acc, end: bool = False) -> str:
    """Why the step to ``q (n,)`` (after ``dq (n,)``, from the command ``q_prev (n,)``) must
    not go out, or ``""``: on the segment from ``q_prev`` or on the path the arm brakes along
    from ``q`` (:func:`brake_end`), the exact distance falls below the floor; or ``end`` (the
    motion's last step: its answer) and ``q`` is closer than the whole margin. From a
    command already closer than the floor (an obstacle came), only steps that come no closer
    pass. The reason names the two bodies and their distance, and starts as every refusal
    in collision does (GOAL_IN_COLLISION)."""
    q_prev, q = np.asarray(q_prev, dtype=float), np.asarray(q, dtype=float)
    if end:
        verdict = checker.verify(q)
        if not verdict.ok:
            return (f"answer refused: {verdict.reason} at the end of the motion; the motion "
                    f"slowed and stops before it")
    floor = floor_of(checker)
    here = distance_at(checker, q_prev, floor)
    floor = min(floor, here)
    step = _samples(q_prev, q, False)
    i, verdict = _distances(checker, np.vstack([step, _samples(q, brake_end(q, dq, acc),
                                                               False)]), floor)
    if verdict is None:
        return ""
    where = "on the step" if i < len(step) else "on its braking path"
    return (f"answer refused: collision: {verdict.body_a} and {verdict.body_b} would be "
            f"{verdict.distance:.4f} m apart {where} (the motion keeps {floor:.4f} m, "
            f"collision_margin {verdict.margin:.4f} m); the motion slowed and stops before it")


__all__ = ["MIN_SCALE", "brake_end", "cap_scale", "distance_at", "floor_of",
           "slowdown_scale", "step_refusal"]
