"""Servo motion and setpoint checks for the node, with no ROS import.

The paper's loop (Steps 3-9) approaches a far target in increments, and each
increment's solution is a setpoint. :class:`ServoRun` does that along a straight
Cartesian line: one waypoint every control period (at most ``linear_step`` [m]
and ``angular_step`` [rad] apart), one local IK solve per waypoint, and joint
steps capped by the velocity limits (:func:`cap_step`). When the cap binds, the
run stays on a waypoint for several periods until the setpoints reach its
solution, so the setpoints never jump and still follow the line.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Callable

import numpy as np

from ..core import kinematics as kin
from ..core.chain import Chain
from ..core.pose_error import orientation_error
from ..core.result import SearchResult
from ..core.result import NOT_CONVERGED
from ..core.search.problem import TIME_SPENT
from ..core.search.waypoints import segment_count, waypoint_orientation_tolerance
from .ramp import cap_step, ramp_step

# Slack of the setpoint checks: limits [rad or m], and relative for the velocity.
LIMIT_SLACK = 1e-9
VELOCITY_SLACK = 1e-9


def step_caps(chain: Chain, period: float, scale: float) -> np.ndarray | None:
    """Largest joint change per setpoint: ``scale * velocity * period``.

    Args:
        chain: the chain (``chain.velocity`` [rad/s] or [m/s], inf if unknown).
        period: time between setpoints [s].
        scale: fraction of the URDF velocity limits; 0 turns the cap off.

    Returns:
        ``(n,)`` caps [rad] or [m] (inf for joints without a limit), or None
        when capping is off.
    """
    if scale <= 0.0:
        return None
    return np.asarray(chain.velocity, dtype=float) * (scale * period)


def setpoint_problem(chain: Chain, q, q_prev=None, caps=None) -> str:
    """Why a setpoint must not be published, or ``""`` if it is safe.

    Args:
        chain: the chain the setpoint is for.
        q: ``(n,)`` setpoint.
        q_prev: ``(n,)`` previous setpoint, for the velocity check.
        caps: ``(n,)`` largest change per setpoint; None skips the velocity check.
    """
    q = np.asarray(q, dtype=float)
    if q.shape != (chain.n,):
        return f"expected {chain.n} joint values, got shape {q.shape}"
    if not np.all(np.isfinite(q)):
        return f"the setpoint contains NaN or inf: {q.tolist()}"
    inside = (q >= chain.lower - LIMIT_SLACK) & (q <= chain.upper + LIMIT_SLACK)
    if not inside.all():
        out = [chain.joint_names[i] for i in np.flatnonzero(~inside)]
        return f"joints {out} are outside their limits: {q.tolist()}"
    if q_prev is not None and caps is not None:
        step = np.abs(q - np.asarray(q_prev, dtype=float))
        over = [chain.joint_names[i] for i in range(chain.n)
                if step[i] > caps[i] * (1.0 + VELOCITY_SLACK) + 1e-12]
        if over:
            return f"joints {over} would move faster than their velocity limits"
    return ""


def line_pieces(T_a: np.ndarray, T_b: np.ndarray, linear_step: float, angular_step: float,
                position_only: bool = False) -> int:
    """Number of waypoints from ``T_a`` to ``T_b`` with steps of at most
    ``linear_step`` [m] and ``angular_step`` [rad] (at least 1)."""
    dist = float(np.linalg.norm(T_b[:3, 3] - T_a[:3, 3]))
    angle = 0.0 if position_only else float(orientation_error(T_a[None], T_b)[0])
    return segment_count(dist, angle, linear_step, angular_step)


@dataclass
class ServoStep:
    """One control period of a servo run.

    Attributes:
        q: the setpoint to publish, or None (on failure or overrun).
        done: True when ``q`` is the solution of the target itself.
        failed: True when a waypoint could not be solved; the run is over.
        result: the solve of this period, or None if the period only moved.
        reason: why the run failed, or ``""``.
        overrun: the waypoint's solve ran out of its period: nothing new this
            period; the next one goes on from the best joints found.
    """

    q: np.ndarray | None
    done: bool
    failed: bool
    result: SearchResult | None
    reason: str = ""
    overrun: bool = False


class ServoRun:
    """A velocity-limited straight-line approach to one target (Steps 3-9)."""

    def __init__(self, chain: Chain, solve: Callable[[np.ndarray, np.ndarray], SearchResult],
                 T_goal: np.ndarray, q_start, linear_step: float, angular_step: float,
                 caps: np.ndarray | None, waypoint_tolerance: float, position_only: bool,
                 max_overruns: int = 0, acc: np.ndarray | None = None, dq_start=None,
                 max_periods: int = 0):
        """Plan the line from the tip's pose at ``q_start`` to ``T_goal``.

        Args:
            chain: the chain.
            solve: ``solve(T_base_target, q_seed) -> SearchResult``, a local solve.
            T_goal: ``(4, 4)`` target in the base frame.
            q_start: ``(n,)`` last setpoint (the run starts here).
            linear_step: largest waypoint spacing [m].
            angular_step: largest waypoint rotation [rad].
            caps: ``(n,)`` largest joint change per setpoint, or None.
            waypoint_tolerance: position tolerance of intermediate waypoints [m];
                the orientation tolerance follows from it as in the solver.
            position_only: ignore orientation.
            max_overruns: how many periods in a row a waypoint's solve may run
                out of its time budget (each one an overrun) before the run fails.
            acc: ``(n,)`` largest change of the joint step per period, or None
                (:func:`ramp.ramp_step`).
            dq_start: ``(n,)`` the step of the command before the run (a run
                that replaces another starts at its speed); None: from rest.
            max_periods: the run fails (TIMED_OUT) at the step after this many
                (:func:`timeout_reason`); 0: no bound.
        """
        self.chain, self._solve, self.caps = chain, solve, caps
        self.q = np.array(q_start, dtype=float)
        self.T_start, self.T_goal = chain.fk(self.q), np.asarray(T_goal, dtype=float)
        self.pieces = line_pieces(self.T_start, self.T_goal, linear_step, angular_step,
                                  position_only)
        self.index = 0
        self.q_waypoint: np.ndarray | None = None
        self.wp_tol = waypoint_tolerance
        self.wp_ori_tol = waypoint_orientation_tolerance(waypoint_tolerance,
                                                         chain.length_scale())
        self.position_only = position_only
        self.solves: list = []
        self.max_overruns, self._overruns, self._seed = max_overruns, 0, None
        self.acc, self._wp_prev = acc, self.q.copy()
        self.dq = np.zeros(chain.n) if dq_start is None else np.array(dq_start, dtype=float)
        self.max_periods, self.periods = max_periods, 0

    def step(self) -> ServoStep:
        """Advance one control period; solve the next waypoint once the last is reached."""
        result = None
        if self.max_periods and self.periods >= self.max_periods:
            return ServoStep(None, False, True, None, timeout_reason(self.periods))
        self.periods += 1
        if self.q_waypoint is None:
            self.index += 1
            final = self.index >= self.pieces
            T = self.T_goal if final else kin.interpolate_pose(
                self.T_start, self.T_goal, self.index / self.pieces)
            result = self._solve(T, self.q if self._seed is None else self._seed)
            self.solves.append(result)
            near = result.position_error <= self.wp_tol and (
                self.position_only or result.orientation_error <= self.wp_ori_tol)
            if not (result.success or (near and not final)):
                if TIME_SPENT in result.reason and self._overruns < self.max_overruns:
                    self._overruns += 1  # go on from the best joints next period
                    self.index, self._seed = self.index - 1, np.array(result.q, dtype=float)
                    return ServoStep(None, False, False, result, overrun=True)
                return ServoStep(None, False, True, result, result.reason)
            self._overruns, self._seed = 0, None
            problem = setpoint_problem(self.chain, result.q)
            if problem:
                return ServoStep(None, False, True, result,
                                 f"waypoint solution refused: {problem}")
            self.q_waypoint = np.array(result.q, dtype=float)
        final = self.index >= self.pieces
        beyond = None if final else (self.pieces - self.index) * (self.q_waypoint - self._wp_prev)
        q_next, reached = ramp_step(self.q, self.q_waypoint, self.dq, self.caps, self.acc,
                                    final, beyond)
        self.dq, self.q = q_next - self.q, q_next
        if reached:
            self._wp_prev, self.q_waypoint = self.q_waypoint, None
        return ServoStep(self.q.copy(), reached and self.index >= self.pieces, False, result)


def timeout_reason(periods: int) -> str:
    """Why a servo run ended after ``periods`` control periods without reaching its target
    (TIMED_OUT on ``ik_result``, :func:`outcomes.outcome_code`)."""
    return (f"{NOT_CONVERGED}: {TIME_SPENT}: the servo run did not reach the target within "
            f"servo_timeout ({periods} control periods); braking to rest and holding")


def outcome_values(ok: bool, rejected: bool, reason: str, info: dict, solves: list,
                   stats: dict) -> dict:
    """Diagnostic key -> value of one finished target.

    Args:
        ok: solved.
        rejected: the target was invalid (no solve ran).
        reason: the solver's reason, or why the target was rejected.
        info: target fields (frame_id, target_stamp, mode).
        solves: the SearchResults spent on the target (the last one is final).
        stats: node counters.
    """
    values = {"outcome": "solved" if ok else ("rejected" if rejected else "failed"),
              "reason": reason, **info}
    if solves:
        last = solves[-1]
        values.update(position_error=last.position_error,
                      orientation_error=last.orientation_error,
                      iterations=sum(r.iterations for r in solves),
                      solve_time=sum(r.solve_time for r in solves),
                      max_solve_time=max(r.solve_time for r in solves), solves=len(solves))
    values.update({f"targets_{k}": n for k, n in stats.items()})
    return values
