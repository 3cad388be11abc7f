"""Joint trajectories that a joint_trajectory_controller executes exactly, with no ROS import.

JTC samples a cubic between two points that carry positions and velocities
(``Trajectory::interpolate_between_points``), from its state when it takes a
message. A cubic whose end velocities ``w0, w1`` and displacement
``(w0 + w1) / 2 * T`` agree is a segment of constant acceleration
``(w1 - w0) / T``: its velocity runs straight from ``w0`` to ``w1``, so it never
exceeds the larger of the two, and its acceleration is that one value.

The node's motions (:func:`ramp.ramp_step`) make one position step ``dq`` per
control period, its change bounded by the acceleration cap. As trajectory
points they become :func:`point_state`: velocity ``w_k = dq_k / T`` and position
``q_k - dq_k / 2`` (half a step behind the position command, the same at rest),
which makes consecutive points agree in exactly that way. :func:`braking_tail`
appends a stop at the acceleration cap, so that every message ends at rest as
Jazzy's JTC requires (``allow_nonzero_velocity_at_trajectory_end: false``), and
an arm whose stream stops brakes instead of coasting. :func:`trajectory_problem`
checks every cubic a message makes, the first one from the state the
controller is in when it takes the message.
"""

from __future__ import annotations

import math

import numpy as np

# Relative slack of the checks (rounding), as in motion.VELOCITY_SLACK.
SLACK = 1e-9
# Bound of the rounding error of a cubic's peak velocity and acceleration, in units of
# (|q0| + |q1| + 1) / T and / T^2: the coefficients sum about 40 terms of that size, each
# rounded to float64 (machine epsilon 2.2e-16).
ROUNDING = 64 * np.finfo(float).eps


def point_state(q, dq, period: float) -> tuple:
    """The trajectory point of a position step: ``(q - dq / 2, dq / period)``.

    Args:
        q: ``(n,)`` the position command after the step [rad or m].
        dq: ``(n,)`` the step [rad or m per period].
        period: the control period [s].
    """
    q, dq = np.asarray(q, float), np.asarray(dq, float)
    return q - 0.5 * dq, dq / period


def ramp_state(P, W, period: float) -> tuple:
    """The inverse of :func:`point_state`: the ramp's ``(q, dq)`` of a controller state.

    Args:
        P: ``(n,)`` position [rad or m].
        W: ``(n,)`` velocity [rad/s or m/s].
        period: the control period [s].
    """
    dq = np.asarray(W, float) * period
    return np.asarray(P, float) + 0.5 * dq, dq


def braking_tail(P, W, accel, period: float) -> tuple:
    """Points that bring ``(P, W)`` to rest, all joints by one factor, at the acceleration cap.

    Args:
        P: ``(n,)`` the last point's positions [rad or m].
        W: ``(n,)`` its velocities [rad/s or m/s].
        accel: ``(n,)`` acceleration caps [rad/s^2 or m/s^2].
        period: the time between points [s].

    Returns:
        ``(positions (k, n), velocities (k, n))`` of the ``k`` points after ``(P, W)``,
        one ``period`` apart, the last at rest (``k = 0`` when ``W`` is zero).
    """
    P, W, accel = np.asarray(P, float), np.asarray(W, float), np.asarray(accel, float)
    moving = W != 0.0
    if not np.any(moving):
        return np.zeros((0, P.size)), np.zeros((0, P.size))
    rate = float(np.min(accel[moving] * period / np.abs(W[moving])))  # per point, of W
    k = max(1, math.ceil(1.0 / rate - 1e-12)) if rate > 0.0 else 1
    factors = np.maximum(0.0, 1.0 - rate * np.arange(1, k + 1))
    factors[-1] = 0.0
    Ws = factors[:, None] * W[None, :]
    prev = np.vstack([W[None, :], Ws[:-1]])
    Ps = P[None, :] + np.cumsum(0.5 * (prev + Ws) * period, axis=0)
    return Ps, Ws


def hermite(q0, v0, q1, v1, T: float, t) -> tuple:
    """JTC's cubic from ``(q0, v0)`` to ``(q1, v1)`` in ``T`` [s], at ``t`` in [0, T].

    Returns:
        ``(q, v, a)`` at ``t``, each like ``q0``.
    """
    c2 = (-3.0 * q0 + 3.0 * q1 - 2.0 * v0 * T - v1 * T) / T ** 2
    c3 = (2.0 * q0 - 2.0 * q1 + v0 * T + v1 * T) / T ** 3
    return (q0 + v0 * t + c2 * t ** 2 + c3 * t ** 3, v0 + 2.0 * c2 * t + 3.0 * c3 * t ** 2,
            2.0 * c2 + 6.0 * c3 * t)


def _peaks(q0, v0, q1, v1, T) -> tuple:
    """Largest |velocity| and |acceleration| of JTC's cubic on each segment.

    Args:
        q0, v0, q1, v1: ``(m, n)`` the segments' end states.
        T: ``(m, 1)`` their durations [s].

    Returns:
        ``(v_peak (m, n), a_peak (m, n))``: the acceleration is linear in time, so largest at
        an end; the velocity at an end or where the acceleration crosses zero.
    """
    c2 = (-3.0 * q0 + 3.0 * q1 - 2.0 * v0 * T - v1 * T) / T ** 2
    c3 = (2.0 * q0 - 2.0 * q1 + v0 * T + v1 * T) / T ** 3
    with np.errstate(divide="ignore", invalid="ignore"):
        t_peak = np.where(c3 != 0.0, -c2 / (3.0 * c3), 0.0)
    t_peak = np.clip(np.nan_to_num(t_peak), 0.0, T)
    v_mid = v0 + 2.0 * c2 * t_peak + 3.0 * c3 * t_peak ** 2
    v_peak = np.maximum(np.maximum(np.abs(v0), np.abs(v1)), np.abs(v_mid))
    a_peak = np.maximum(np.abs(2.0 * c2), np.abs(2.0 * c2 + 6.0 * c3 * T))
    return v_peak, a_peak


def trajectory_problem(start, positions, velocities, times, vcaps, accel) -> str:
    """Why a trajectory (chain order) would exceed a cap as JTC samples it, or ``""``.

    Args:
        start: ``(positions (n,), velocities (n,))`` the controller is in when it takes
            the message (time 0).
        positions: ``(m, n)`` the points' positions [rad or m].
        velocities: ``(m, n)`` their velocities [rad/s or m/s].
        times: ``(m,)`` their ``time_from_start`` [s].
        vcaps: ``(n,)`` velocity caps, or None.
        accel: ``(n,)`` acceleration caps, or None.
    """
    times = np.asarray(times, float)
    if times.size == 0 or not times[0] > 0.0 or np.any(np.diff(times) <= 0.0):
        return f"time_from_start must be positive and strictly increasing, got {times.tolist()}"
    positions, velocities = np.asarray(positions, float), np.asarray(velocities, float)
    if np.any(velocities[-1] != 0.0):
        return "the last point is not at rest"
    q0 = np.vstack([np.asarray(start[0], float)[None], positions[:-1]])
    v0 = np.vstack([np.asarray(start[1], float)[None], velocities[:-1]])
    T = np.diff(np.r_[0.0, times])[:, None]
    v_peak, a_peak = _peaks(q0, v0, positions, velocities, T)
    # The rounding of the cubic's coefficients: positions of size |q| over T^2 (T^1 for the
    # velocity). Negligible, but for a first segment that ends microseconds after the
    # controller takes the message, where it is larger than a real excess could be.
    size = np.abs(q0) + np.abs(positions) + 1.0
    round_v, round_a = ROUNDING * size / T, ROUNDING * size / T ** 2
    bad_v = np.zeros(len(T), bool) if vcaps is None else np.any(
        v_peak > vcaps * (1.0 + SLACK) + 1e-12 + round_v, axis=1)
    bad_a = np.zeros(len(T), bool) if accel is None else np.any(
        a_peak > accel * (1.0 + 1e-6) + 1e-9 + round_a, axis=1)
    if np.any(bad_v | bad_a):
        i = int(np.argmax(bad_v | bad_a))
        if bad_v[i]:
            return (f"segment {i}: velocities {v_peak[i].tolist()} above the caps "
                    f"{vcaps.tolist()}")
        return f"segment {i}: accelerations {a_peak[i].tolist()} above the caps {accel.tolist()}"
    return ""


def sample_trajectory(start, positions, velocities, times, t: float) -> tuple:
    """``(q, v)`` of the trajectory at ``t`` [s] after it was taken (JTC's cubic; the last
    point after the end)."""
    q0, v0, t0 = np.asarray(start[0], float), np.asarray(start[1], float), 0.0
    for i, ti in enumerate(times):
        if t < ti:
            q, v, _ = hermite(q0, v0, positions[i], velocities[i], ti - t0, max(t - t0, 0.0))
            return q, v
        q0, v0, t0 = positions[i], velocities[i], ti
    return np.array(positions[-1], float), np.array(velocities[-1], float)


__all__ = ["SLACK", "point_state", "ramp_state", "braking_tail", "hermite",
           "trajectory_problem", "sample_trajectory"]
