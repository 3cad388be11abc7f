"""Commands for the robot's controller, with no ROS import: types, joint order, limits.

A :class:`Command` is what the node publishes for one control step, in the
output joint order (``command_joints``, which may add joints outside the
chain: they are held at their measured positions). Every command is checked
right before it is published, whatever its message type: finite, within the
joint limits, and no joint asked to move faster than ``velocity_limit_scale``
x its velocity limit.

* ``joint_state`` and ``multi_array`` carry positions only: consecutive
  commands (at ``control_rate``) differ by at most ``vcap / control_rate``
  (:func:`position_command`).
* ``trajectory`` carries points with positions, velocities and
  ``time_from_start``, the last at rest (:mod:`.profile`): every cubic that
  joint_trajectory_controller samples from them, from the state it is in when
  it takes the message, stays within the velocity and acceleration caps
  (:func:`trajectory_command`).
* ``none`` publishes nothing (pure IK).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ..core.chain import Chain
from .motion import ServoStep, setpoint_problem
from .profile import trajectory_problem
from .ramp import ramp_step

COMMAND_TYPES = ("joint_state", "trajectory", "multi_array", "none")
# The outputs that drive a ros2_control controller: never sent before the joints are measured.
CONTROLLER_TYPES = ("trajectory", "multi_array")


@dataclass(frozen=True)
class Command:
    """One command, in the output joint order.

    Attributes:
        names: joint names, in ``command_joints`` order.
        positions: ``(n,)`` [rad or m]; for a trajectory ``(m, n)``, one row per point.
        velocities: ``(m, n)`` [rad/s or m/s] of the points (trajectory only).
        times: ``(m,)`` the points' ``time_from_start`` [s] (trajectory only).
    """

    names: tuple
    positions: np.ndarray
    velocities: np.ndarray | None = None
    times: np.ndarray | None = None


def command_order(chain_names, command_joints, known=None) -> list:
    """The output order: for each name of ``command_joints`` its index into the chain's
    joints, or the name itself for a joint outside the chain (held where it is measured).

    Args:
        chain_names: the chain's joint names, base to tip.
        command_joints: output order; empty or None means chain order.
        known: the robot's joint names (the URDF's), which extra joints must be among;
            None: any name.

    Raises:
        ValueError: naming unknown, missing or repeated joints.
    """
    chain_names = list(chain_names)
    if not command_joints:
        return list(range(len(chain_names)))
    names = list(command_joints)
    unknown = [n for n in names if n not in chain_names and known is not None
               and n not in known]
    missing = [n for n in chain_names if n not in names]
    repeated = sorted({n for n in names if names.count(n) > 1})
    if unknown or missing or repeated:
        parts = [f"{what} {bad}" for what, bad in (("unknown joints", unknown),
                 ("missing joints", missing), ("repeated joints", repeated)) if bad]
        raise ValueError(f"command_joints: {'; '.join(parts)}; it must list each of the "
                         f"chain's joints {chain_names} once (other joints of the robot may "
                         f"be added: they are held at their measured positions)")
    return [chain_names.index(n) if n in chain_names else n for n in names]


def joint_velocity_limits(chain: Chain, default: float, entries: dict) -> tuple:
    """``((n,) velocity limits [rad/s or m/s], problem)`` of the chain's joints.

    A joint takes its ``velocity_limits`` entry (at most the URDF's), else the URDF's limit,
    else ``default`` when positive; a joint left without a finite limit makes ``problem``
    name it (no command may then be published), and so does an entry above the URDF's.
    """
    v = np.array(chain.velocity, dtype=float)
    above = [n for n, x in entries.items() if n in chain.joint_names
             and x > v[chain.joint_names.index(n)]]
    if above:
        return v, (f"velocity_limits: {above} above the URDF's velocity limits "
                   f"{[float(v[chain.joint_names.index(n)]) for n in above]}; only lower "
                   "limits may be set")
    for name, value in entries.items():
        if name in chain.joint_names:
            v[chain.joint_names.index(name)] = value
    if default > 0.0:
        v = np.where(np.isfinite(v), v, default)
    unbounded = [n for n, x in zip(chain.joint_names, v) if not math.isfinite(x)]
    if unbounded:
        return v, (f"joints {unbounded} have no velocity limit in the URDF (no <limit>, or "
                   "velocity 0): no command is published until velocity_limits or "
                   "default_velocity_limit gives them one")
    return v, ""


def velocity_caps(limits: np.ndarray, scale: float) -> np.ndarray:
    """``(n,)`` largest joint speeds ``scale * limits`` [rad/s or m/s]."""
    return np.asarray(limits, dtype=float) * scale


def _out(order, values: np.ndarray, extras: dict, fill=None) -> np.ndarray:
    """Chain-order ``values`` (last axis) in output order; extra joints from ``extras``
    (their held positions), or ``fill`` (velocities: 0)."""
    cols = [values[..., i] if isinstance(i, int) else
            np.full(values.shape[:-1], extras[i] if fill is None else fill) for i in order]
    return np.stack(cols, axis=-1)


def _names(chain: Chain, order) -> tuple:
    return tuple(chain.joint_names[i] if isinstance(i, int) else i for i in order)


def position_command(chain: Chain, order, extras: dict, q, prev, vcaps, period: float):
    """A checked position command (``joint_state``, ``multi_array``).

    Args:
        chain: the chain.
        order: the output order (:func:`command_order`).
        extras: name -> held position of the joints outside the chain.
        q: ``(n,)`` positions, chain order.
        prev: ``(n,)`` the previous command (or where the arm is), or None.
        vcaps: ``(n,)`` velocity caps [rad/s or m/s].
        period: the control period [s].

    Returns:
        ``(command or None, problem)``.
    """
    q = np.asarray(q, dtype=float)
    problem = setpoint_problem(chain, q, prev, None if prev is None else vcaps * period)
    if problem:
        return None, problem
    return Command(_names(chain, order), _out(order, q, extras)), ""


def trajectory_command(chain: Chain, order, extras: dict, start, positions, velocities,
                       times, vcaps, accel):
    """A checked trajectory (``trajectory``): its points in limits, the last at rest, and
    every cubic JTC samples from ``start`` within the caps (:func:`profile.trajectory_problem`).

    Args:
        chain: the chain.
        order: the output order (:func:`command_order`).
        extras: name -> held position of the joints outside the chain.
        start: ``(positions (n,), velocities (n,))`` of the controller when it takes it.
        positions: ``(m, n)`` chain order [rad or m].
        velocities: ``(m, n)`` [rad/s or m/s].
        times: ``(m,)`` time_from_start [s].
        vcaps: ``(n,)`` velocity caps [rad/s or m/s].
        accel: ``(n,)`` acceleration caps [rad/s^2 or m/s^2], or None.

    Returns:
        ``(command or None, problem)``.
    """
    positions, velocities = np.atleast_2d(positions), np.atleast_2d(velocities)
    for row in positions:
        problem = setpoint_problem(chain, row)
        if problem:
            return None, problem
    if not np.all(np.isfinite(velocities)):
        return None, "trajectory velocities must be finite"
    problem = trajectory_problem(start, positions, velocities, times, vcaps, accel)
    if problem:
        return None, problem
    return Command(_names(chain, order), _out(order, positions, extras),
                   _out(order, velocities, extras, 0.0), np.asarray(times, float).copy()), ""


class JointRun:
    """A straight move in joint space, one capped step per control period.

    Used in direct mode for position commands: a far solution is reached in
    steps of at most ``vcap * period`` per joint, all joints scaled by one
    factor (:func:`ramp.ramp_step`), so the move is a straight line in joint
    space at the speed of the slowest joint, ramped up and down under the
    acceleration cap.
    """

    def __init__(self, q_start, q_goal, caps: np.ndarray | None, acc=None, dq_start=None):
        """Args:
            q_start: ``(n,)`` the last command.
            q_goal: ``(n,)`` the solution.
            caps: ``(n,)`` largest change per period [rad or m], or None.
            acc: ``(n,)`` largest change of the step per period, or None.
            dq_start: ``(n,)`` the step before the run; None: from rest.
        """
        self.q = np.array(q_start, dtype=float)
        self.q_goal = np.array(q_goal, dtype=float)
        self.caps, self.acc = caps, acc
        self.dq = np.zeros(self.q.shape) if dq_start is None else np.array(dq_start, float)
        self.solves: list = []

    def step(self) -> ServoStep:
        """The next command toward the goal (arriving at rest)."""
        q_next, reached = ramp_step(self.q, self.q_goal, self.dq, self.caps, self.acc, True)
        self.dq, self.q = q_next - self.q, q_next
        return ServoStep(self.q.copy(), reached, False, None)


class BrakeRun:
    """Position commands that bring the arm to rest from its last step, then hold.

    Every joint slows by one factor (the path stays on its line), by at most ``acc``
    per period: the stop of ``~/stop``, of stale joint states and of a failed solve.
    """

    def __init__(self, q, dq, acc):
        """Args:
            q: ``(n,)`` the last command [rad or m].
            dq: ``(n,)`` its step [rad or m per period].
            acc: ``(n,)`` largest change of the step per period, or None (stop at once).
        """
        self.q, self.dq = np.array(q, dtype=float), np.array(dq, dtype=float)
        self._dq0, moving = self.dq.copy(), self.dq != 0.0
        self._rate = 1.0 if acc is None or not np.any(moving) else min(
            1.0, float(np.min(np.asarray(acc)[moving] / np.abs(self.dq[moving]))))
        self._factor = 1.0
        self.solves: list = []

    def step(self) -> ServoStep:
        """The next command, slower by the cap; ``done`` once the arm is at rest."""
        self._factor = max(0.0, self._factor - self._rate)
        step = self._dq0 * self._factor if self._factor > 1e-12 else np.zeros_like(self.dq)
        self.q, self.dq = self.q + step, step
        return ServoStep(self.q.copy(), not np.any(step), False, None)


__all__ = ["BrakeRun", "COMMAND_TYPES", "CONTROLLER_TYPES", "Command", "command_order",
           "joint_velocity_limits", "velocity_caps", "position_command", "trajectory_command",
           "JointRun"]
