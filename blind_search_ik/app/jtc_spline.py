"""JTC's spline sampling (``joint_trajectory_controller/src/trajectory.cpp``, Jazzy), no ROS.

:func:`interpolate_between_points` is ``Trajectory::interpolate_between_points``
(linear with positions only, cubic with velocities, quintic with velocities and
accelerations); :class:`ActiveTrajectory` is one ``Trajectory`` after its first
``sample()``: the state before the message (``set_point_before_trajectory_msg``),
the start time, and ``sample()`` with ``interpolation_method: splines``.
"""

from __future__ import annotations

import math
from dataclasses import replace

import numpy as np

from .jtc_rules import JointTrajectory, TrajectoryPoint, as_floats


def _poly(coefficients: list, t: float) -> tuple:
    """Value, first and second derivative at ``t`` of ``sum c_k t^k``."""
    q = sum(c * t ** k for k, c in enumerate(coefficients))
    v = sum(k * c * t ** (k - 1) for k, c in enumerate(coefficients) if k >= 1)
    a = sum(k * (k - 1) * c * t ** (k - 2) for k, c in enumerate(coefficients) if k >= 2)
    return q, v, a


def _coefficients(a: TrajectoryPoint, b: TrajectoryPoint, i: int, T: float,
                  kind: str) -> list:
    """Polynomial coefficients of joint ``i`` on a segment of ``T`` [s] (JTC's formulas)."""
    p0, p1 = a.positions[i], b.positions[i]
    if kind == "linear":
        return [p0, (p1 - p0) / T if T != 0.0 else 0.0]
    v0, v1 = a.velocities[i], b.velocities[i]
    if kind == "cubic":
        if T == 0.0:
            return [p0, v0]
        return [p0, v0, (-3.0 * p0 + 3.0 * p1 - 2.0 * v0 * T - v1 * T) / T ** 2,
                (2.0 * p0 - 2.0 * p1 + v0 * T + v1 * T) / T ** 3]
    a0, a1 = a.accelerations[i], b.accelerations[i]
    if T == 0.0:
        return [p0, v0, 0.5 * a0]
    return [p0, v0, 0.5 * a0,
            (-20.0 * p0 + 20.0 * p1 - 3.0 * a0 * T ** 2 + a1 * T ** 2 - 12.0 * v0 * T
             - 8.0 * v1 * T) / (2.0 * T ** 3),
            (30.0 * p0 - 30.0 * p1 + 3.0 * a0 * T ** 2 - 2.0 * a1 * T ** 2 + 16.0 * v0 * T
             + 14.0 * v1 * T) / (2.0 * T ** 4),
            (-12.0 * p0 + 12.0 * p1 - a0 * T ** 2 + a1 * T ** 2 - 6.0 * v0 * T
             - 6.0 * v1 * T) / (2.0 * T ** 5)]


def interpolate_between_points(time_a: float, a: TrajectoryPoint, time_b: float,
                               b: TrajectoryPoint, t: float) -> tuple:
    """``Trajectory::interpolate_between_points``: the state at ``t`` [s] from ``a`` to ``b``.

    Outside ``[time_a, time_b]`` the time is clamped and the segment is linear (JTC
    drops velocities and accelerations there). As in JTC, a segment whose ends have
    accelerations but not both velocities matches no branch: positions, velocities
    and accelerations stay zero.

    Returns:
        ``(q, v, a)``, each ``(k,)``, ``k = len(a.positions)``.
    """
    so_far, T = t - time_a, time_b - time_a
    has_v = bool(a.velocities) and bool(b.velocities)
    has_a = bool(a.accelerations) and bool(b.accelerations)
    if so_far < 0.0 or so_far > T:
        so_far, has_v, has_a = min(max(so_far, 0.0), T), False, False
    kind = ("linear" if not has_v and not has_a else "cubic" if has_v and not has_a
            else "quintic" if has_v and has_a else None)
    out = np.zeros((3, len(a.positions)))
    if kind is None:
        return out[0], out[1], out[2]
    for i in range(len(a.positions)):
        c = _coefficients(a, b, i, T, kind)
        out[:, i] = _poly(c, so_far)  # a linear segment: zero acceleration, as in JTC
    return out[0], out[1], out[2]


def deduce_from_derivatives(first: TrajectoryPoint, second: TrajectoryPoint, dim: int,
                            delta_t: float) -> tuple:
    """``Trajectory::deduce_from_derivatives``: when ``second`` has no positions, integrate
    them (and, without velocities, its velocities) from ``first`` over ``delta_t`` [s]
    with the trapezoidal rule.

    Returns:
        ``(first, second)`` as JTC leaves them: ``first`` gains zero velocities (and
        zero accelerations) where it had none and they were needed.
    """
    if second.positions:
        return first, second
    v0, a0 = first.velocities or (0.0,) * dim, first.accelerations
    v1 = second.velocities
    if not v1:
        a0 = a0 or (0.0,) * dim
        a1 = second.accelerations or (0.0,) * dim  # JTC indexes it unchecked
        v1 = tuple(v0[i] + (a0[i] + a1[i]) * 0.5 * delta_t for i in range(dim))
    q1 = tuple(first.positions[i] + (v0[i] + v1[i]) * 0.5 * delta_t for i in range(dim))
    return (replace(first, velocities=v0, accelerations=a0),
            replace(second, positions=q1, velocities=v1))


def wraparound(current: tuple, target: tuple, wrap) -> tuple:
    """``wraparound_joint``: shift each wrapping joint of ``current`` by turns so it lies
    within half a turn of ``target`` (exactly pi resolves toward ``target``'s side)."""
    out = list(current)
    for i, w in enumerate(wrap or ()):
        if w:
            d = math.fmod(target[i] - current[i] + math.pi, 2 * math.pi)
            d = (d + 2 * math.pi if d < 0 else d) - math.pi  # angles::normalize_angle
            if abs(abs(d) - math.pi) < 1e-9:
                d = abs(d) if target[i] > current[i] else -abs(d)
            out[i] = target[i] - d
    return tuple(out)


class ActiveTrajectory:
    """One accepted message as ``update()`` left it: sorted, with the state before it.

    Args:
        msg: the message, after fill and sort (fields in the controller's order).
        time: the update that picked it up [s] (``time_before_traj_msg_``).
        before: the state read at that update (``set_point_before_trajectory_msg``):
            velocities / accelerations empty if the hardware has no such state.
        wrap: ``(n,)`` True for joints with ``angle_wraparound`` (continuous), or None.
    """

    def __init__(self, msg: JointTrajectory, time: float, before: TrajectoryPoint, wrap=None):
        first = msg.points[0]
        vel = before.velocities or ((0.0,) * len(first.velocities) if first.velocities else ())
        acc = before.accelerations or (
            (0.0,) * len(first.accelerations) if first.accelerations else ())
        positions = as_floats(wraparound(before.positions, first.positions, wrap)) \
            if first.positions else before.positions
        self.msg, self.time = msg, time
        self.before = TrajectoryPoint(positions, vel, acc, (), 0.0)
        # Trajectory::sample on its first call: a zero stamp starts at that sample time
        self.start = msg.stamp if msg.stamp != 0.0 else time
        self.points = self._deduced()

    def _deduced(self) -> list:
        """Points with positions deduced in order (JTC deduces lazily, per sampled segment)."""
        dim, points = len(self.before.positions), [self.before, *self.msg.points]
        times = [self.time] + [self.start + p.time_from_start for p in self.msg.points]
        for i in range(1, len(points)):
            points[i - 1], points[i] = deduce_from_derivatives(
                points[i - 1], points[i], dim, times[i] - times[i - 1])
        self.before = points[0]
        return points[1:]

    def sample(self, t: float) -> tuple:
        """``Trajectory::sample`` at ``t`` [s] (``t`` >= the pickup time).

        Returns:
            ``(q, v, a)``, each ``(n,)``.
        """
        first_time = self.start + self.points[0].time_from_start
        if t < first_time:
            return interpolate_between_points(self.time, self.before, first_time,
                                              self.points[0], t)
        for p, nxt in zip(self.points, self.points[1:]):
            t0, t1 = self.start + p.time_from_start, self.start + nxt.time_from_start
            if t0 <= t < t1:
                return interpolate_between_points(t0, p, t1, nxt, t)
        last, n = self.points[-1], len(self.points[-1].positions)
        return (np.array(last.positions), np.array(last.velocities or (0.0,) * n),
                np.array(last.accelerations or (0.0,) * n))
