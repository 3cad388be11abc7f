"""Commands for the robot's controller, with no ROS import: types, joint order, limits.

A :class:`Command` is what the node publishes for one control step, in the
output joint order (``command_joints``). :func:`command_problem` is the one
check every command passes right before it is published, whatever its
message type: finite, within the joint limits, and no joint asked to move
faster than ``velocity_limit_scale`` x its URDF velocity limit.

* ``joint_state`` and ``multi_array`` carry positions only: consecutive
  commands (at ``control_rate``) differ by at most ``vcap / control_rate``.
* ``trajectory`` carries positions, velocities and ``time_from_start``: the
  point's velocities are within the caps, and so is the mean velocity from
  the previous command, ``|q - q_prev| / time_from_start``. A direct move
  goes out as one point at rest, and its time is :func:`rest_to_rest_time`,
  so that even the cubic spline that joint_trajectory_controller fits
  between two points at rest (peak velocity 1.5 x the mean) stays within
  the caps.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..core.chain import Chain
from .motion import VELOCITY_SLACK, ServoStep, setpoint_problem
from .ramp import ramp_step

COMMAND_TYPES = ("joint_state", "trajectory", "multi_array")
# Peak velocity of a cubic from rest to rest, over its mean velocity.
CUBIC_PEAK = 1.5


@dataclass(frozen=True)
class Command:
    """One command, in the output joint order.

    Attributes:
        names: joint names, in ``command_joints`` order.
        positions: ``(n,)`` [rad or m].
        velocities: ``(n,)`` [rad/s or m/s] at ``positions`` (trajectory only).
        time_from_start: when ``positions`` should be reached [s] (trajectory only).
    """

    names: tuple
    positions: np.ndarray
    velocities: np.ndarray | None = None
    time_from_start: float = 0.0


def command_order(chain_names, command_joints) -> list:
    """Indices into the chain's joints of each name of ``command_joints``.

    Args:
        chain_names: the chain's joint names, base to tip.
        command_joints: output order; empty or None means chain order.

    Raises:
        ValueError: naming unknown, missing or repeated joints.
    """
    chain_names = list(chain_names)
    if not command_joints:
        return list(range(len(chain_names)))
    names = list(command_joints)
    unknown = [n for n in names if n not in chain_names]
    missing = [n for n in chain_names if n not in names]
    repeated = sorted({n for n in names if names.count(n) > 1})
    if unknown or missing or repeated:
        parts = [f"{what} {bad}" for what, bad in (("unknown joints", unknown),
                 ("missing joints", missing), ("repeated joints", repeated)) if bad]
        raise ValueError(f"command_joints: {'; '.join(parts)}; it must list each of the "
                         f"chain's joints {chain_names} once")
    return [chain_names.index(n) for n in names]


def velocity_caps(chain: Chain, scale: float) -> np.ndarray | None:
    """``(n,)`` largest joint speeds ``scale * URDF velocity`` [rad/s or m/s], or None (off)."""
    if scale <= 0.0:
        return None
    return np.asarray(chain.velocity, dtype=float) * scale


def rest_to_rest_time(q_from, q_to, vcaps: np.ndarray | None, period: float) -> float:
    """Duration [s] of a move from rest to rest that no joint's cubic makes too fast.

    ``CUBIC_PEAK * max_i |q_to_i - q_from_i| / vcap_i``, and at least ``period``.
    """
    if vcaps is None:
        return period
    d = np.abs(np.asarray(q_to, float) - np.asarray(q_from, float))
    finite = np.isfinite(vcaps)
    slowest = float(np.max(d[finite] / vcaps[finite], initial=0.0))
    return max(period, CUBIC_PEAK * slowest)


def command_problem(chain: Chain, q, q_prev, vcaps, period: float, trajectory: bool,
                    velocities=None, time_from_start: float = 0.0, v_prev=None) -> str:
    """Why a command (chain order) must not be published, or ``""`` if it is safe.

    Args:
        chain: the chain.
        q: ``(n,)`` positions.
        q_prev: ``(n,)`` the previous command's positions, or None.
        vcaps: ``(n,)`` velocity caps [rad/s or m/s], or None (no velocity check).
        period: the control period [s] between position commands.
        trajectory: the command is a trajectory point (velocities and time).
        velocities: ``(n,)`` the point's velocities (trajectory).
        time_from_start: the point's time [s] (trajectory).
        v_prev: ``(n,)`` the previous point's velocities (trajectory); None: at rest.
    """
    problem = setpoint_problem(chain, q)
    if problem or vcaps is None:
        return problem
    slack = 1.0 + VELOCITY_SLACK
    if trajectory:
        v = np.zeros(chain.n) if velocities is None else np.asarray(velocities, float)
        if v.shape != (chain.n,) or not np.all(np.isfinite(v)):
            return f"trajectory velocities must be {chain.n} finite values, got {v.tolist()}"
        if not time_from_start > 0.0:
            return f"time_from_start must be positive, got {time_from_start}"
        over = [n for n, a, c in zip(chain.joint_names, np.abs(v), vcaps) if a > c * slack]
        if over:
            return f"joints {over} have point velocities above their caps"
        if q_prev is None:
            return ""
        mean = np.abs(np.asarray(q, float) - q_prev) / time_from_start
        if not np.any(v) and (v_prev is None or not np.any(v_prev)):
            mean = mean * CUBIC_PEAK  # from rest to rest: the cubic's peak
        over = [n for n, a, c in zip(chain.joint_names, mean, vcaps) if a > c * slack + 1e-12]
        if over:
            return f"joints {over} would move faster than their velocity limits"
        return ""
    if q_prev is None:
        return ""
    return setpoint_problem(chain, q, q_prev, vcaps * period)


def make_command(chain: Chain, order, q, prev, v_prev, vcaps, period: float, trajectory: bool,
                 moving: bool, duration: float | None = None) -> tuple:
    """Build one command from chain-order positions and check it (:func:`command_problem`).

    Args:
        chain: the chain.
        order: chain indices in output order (:func:`command_order`).
        q: ``(n,)`` positions, chain order.
        prev: ``(n,)`` the previous command (or the assumed start).
        v_prev: ``(n,)`` the previous point's velocities, or None (at rest).
        vcaps: ``(n,)`` velocity caps [rad/s or m/s], or None (off).
        period: the control period [s].
        trajectory: build a trajectory point (velocities and time).
        moving: a step of a motion that goes on: the point's velocity is the
            step's mean velocity; else the point is at rest.
        duration: the point's time_from_start [s]; default one period, and from
            rest to rest at least :func:`rest_to_rest_time`.

    Returns:
        ``(command or None, velocities (n,) chain order, problem)``.
    """
    q, prev = np.asarray(q, dtype=float), np.asarray(prev, dtype=float)
    tfs = period if duration is None else duration
    v = (q - prev) / tfs if moving else np.zeros(chain.n)
    if trajectory and not moving and (v_prev is None or not np.any(v_prev)):
        tfs = max(tfs, rest_to_rest_time(prev, q, vcaps, period))
    problem = command_problem(chain, q, prev, vcaps, period, trajectory, v, tfs, v_prev)
    if problem:
        return None, v, problem
    return Command(tuple(chain.joint_names[i] for i in order), q[order].copy(),
                   v[order].copy() if trajectory else None,
                   tfs if trajectory else 0.0), v, ""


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


__all__ = ["COMMAND_TYPES", "CUBIC_PEAK", "Command", "command_order", "velocity_caps",
           "rest_to_rest_time", "command_problem", "make_command", "JointRun"]
