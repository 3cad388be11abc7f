"""The controller's outputs, with no ROS import: caps, joint order, checked commands,
outcomes, and the hold on stale joint states.

:class:`CommandOutputs` is the part of
:class:`~blind_search_ik.app.controller.IkController` that turns chain-order
joints into checked :class:`commands.Command` objects for the
``emit_setpoint`` sink, finishes targets through the ``emit_outcome`` sink
(the flag) and the ``emit_result`` sink (the code, once per target), and
knows the caps (velocity per period, acceleration) and the age of the
measured joints.
"""

from __future__ import annotations

import numpy as np

from . import outcomes as oc
from .commands import command_order, make_command, velocity_caps
from .jobs import Job
from .motion import outcome_values, step_caps
from .outcomes import kind_code


class CommandOutputs:
    """Caps and checked commands of :class:`IkController` (which sets the attributes used here:
    ``setup``, ``settings``, ``q``, ``last_pub``, ``_last_vel``, ``_order``,
    ``_order_problem``, ``_clock``, ``_js_time``, ``_paused``, ``_motion_job``, ``stats``,
    ``window``, ``_emit_setpoint``, ``_emit_outcome``, ``_log``, and ``_result(job, code,
    message, solves, q)`` for the ``emit_result`` sink)."""

    def _end(self, job, kind: str, reason: str, solves: list, code: int | None = None,
             q=None) -> None:
        """Finish a target: count it, add it to the window, emit its flag, then its outcome.

        Args:
            job: the target (``info`` for the flag's values, ``tag`` for its outcome).
            kind: ``"solved"``, ``"failed"``, ``"rejected"`` or ``"stopped"``.
            reason: why (the solver's reason, or why it was refused or stopped).
            solves: the SearchResults spent on it.
            code: its outcome code; None: :func:`outcomes.kind_code` of kind and reason.
            q: the joints its outcome reports; None: the last solve's, else the current.
        """
        self.stats[kind] += 1
        self.window.add(kind, sum(r.solve_time for r in solves) if solves else None)
        ok, rejected = kind == "solved", kind == "rejected"
        values = outcome_values(ok, rejected, reason, dict(job.info, mode=self.settings.mode),
                                solves, self.stats)
        values["outcome"] = kind
        code = kind_code(kind, reason) if code is None else code
        values["code"] = code
        self._emit_outcome(ok, rejected, reason, values)
        self._result(job, code, reason, solves, q)

    def _hold_if_stale(self) -> bool:
        """True while the measured joints are stale: the motion holds (flag raised once)."""
        stale = self.joint_states_problem()
        if stale and not self._paused:  # hold the last command, raise the flag once
            values = dict(self._motion_job.info, outcome="paused", reason=stale)
            self._emit_outcome(False, False, stale, values)
        elif not stale and self._paused:
            self._log("info", "joint_states are fresh again: the motion resumes")
        self._paused = bool(stale)
        return self._paused

    def _update_order(self) -> None:
        """Output order of the commands; a bad ``command_joints`` blocks every command."""
        if self.setup is None:
            return
        try:
            self._order = command_order(self.setup.chain.joint_names,
                                        self.settings.command_joints)
            self._order_problem = ""
        except ValueError as exc:
            self._order, self._order_problem = None, str(exc)
            self._log("error", f"no command can be published: {exc}")

    def joint_states_problem(self) -> str:
        """Why the measured joints cannot be trusted now (stale), or ``""``."""
        v = self.settings
        if not v.use_joint_states or v.joint_states_timeout <= 0 or self._js_time is None:
            return ""
        age = self._clock() - self._js_time
        if age <= v.joint_states_timeout:
            return ""
        return (f"joint_states stale: the last one is {age:.2f} s old (joint_states_timeout "
                f"{v.joint_states_timeout:g} s); holding the last command")

    def caps(self):
        """``(n,)`` largest joint change per control period [rad or m], or None (off)."""
        return step_caps(self.setup.chain, self._period(), self.settings.velocity_limit_scale)

    def _acc(self):
        """``(n,)`` largest change of a joint's step per period [rad or m], or None (off)."""
        caps, tau = self.caps(), self.settings.acceleration_time
        return None if caps is None or tau <= 0.0 else caps * self._period() / tau

    def _vcaps(self):
        return velocity_caps(self.setup.chain, self.settings.velocity_limit_scale)

    def _period(self) -> float:
        return 1.0 / self.settings.control_rate

    def _publish(self, q, moving: bool = False, duration: float | None = None,
                 start=None) -> str:
        """Check a command and emit it; returns ``""``, or the problem (logged, not emitted).

        Args:
            q: ``(n,)`` positions in chain order.
            moving: a step of a motion that goes on (trajectory: the point's
                velocity is the step's; else zero).
            duration: time_from_start of a trajectory point [s]; default one period.
            start: ``(positions, velocities)`` the controller is at when the
                command starts, if not the last command (a stop mid-trajectory).
        """
        first = self.last_pub is None
        prev, v_prev = (self.q, None) if first else (self.last_pub, self._last_vel)
        prev, v_prev = (prev, v_prev) if start is None else start
        command, v, problem = None, None, self._order_problem
        trajectory = self.settings.command_out_type == "trajectory"
        if self._order is not None:
            command, v, problem = make_command(
                self.setup.chain, self._order, q, prev, v_prev, self._vcaps(), self._period(),
                trajectory, moving, duration)
        if problem:
            self._log("error", f"setpoint not published: {problem}")
            return problem
        self._emit_setpoint(command)
        self._trajectory = None  # a direct trajectory that a stop can still cut short:
        if trajectory and duration is not None and self._clock is not None:
            self._trajectory = (self._clock(), np.array(prev, float), np.array(q, float),
                                command.time_from_start)
        self.q, self.last_pub, self._last_vel = np.array(q, float), np.array(q, float), v
        return ""

    def _stop_trajectory(self) -> bool:
        """Cut short a direct trajectory still in progress: hold where it is now.

        joint_trajectory_controller follows a cubic from rest to rest; the
        node estimates its position and velocity now (node clock) and sends
        one point at rest, reached by slowing down evenly (velocity falling
        linearly to zero within the caps, over ``acceleration_time`` x the
        fraction of the velocity cap, at least one period).

        Returns:
            True if a trajectory was in progress and the hold was published.
        """
        if self._trajectory is None:
            return False
        t0, q0, q1, T = self._trajectory
        s = (self._clock() - t0) / T
        if not 0.0 <= s < 1.0:
            self._trajectory = None
            return False
        q_now = q0 + (q1 - q0) * (3 * s ** 2 - 2 * s ** 3)
        v_now = (q1 - q0) * (6 * s - 6 * s ** 2) / T
        vcaps, tau = self._vcaps(), self.settings.acceleration_time
        ratio = 0.0 if vcaps is None else float(np.max(np.abs(v_now) / vcaps))
        hold_time = max(self._period(), tau * ratio)
        q_hold = self.setup.chain.clamp(q_now + v_now * hold_time / 2)
        held = not self._publish(q_hold, duration=hold_time, start=(q_now, v_now))
        self._trajectory = None  # the hold is not a move from rest: nothing to cut short
        return held


    # ------------------------------------------------------------ outcomes
    def _preempt(self, job: Job, why: str, q=None, solves=()) -> None:
        """A superseded target: its outcome (PREEMPTED) only, no flag."""
        self._result(job, oc.PREEMPTED, why, list(solves), q)

    def _result(self, job: Job, code: int, message: str, solves: list, q=None) -> None:
        """Emit a target's outcome: the joints are ``q``, else the last solve's, else the
        current ones, with their errors against the target (NaN for a rejected one)."""
        if self._emit_result is None or not self.results_wanted():
            return
        if job.setup is None:
            self._emit_result(job.tag, oc.no_robot_outcome(code, message))
            return
        chain = job.setup.chain
        if q is None:
            q = solves[-1].q if solves else (self.current_q() if job.setup is self.setup
                                              else chain.mid)
        T_tip = None
        if job.T is not None:  # a burst reports the same joints many times: FK them once
            cached = self._fk_cache
            if cached is not None and cached[0] is chain and np.array_equal(cached[1], q):
                T_tip = cached[2]
            else:
                T_tip = chain.fk(chain.clamp(np.asarray(q, dtype=float)))
                self._fk_cache = (chain, np.array(q, dtype=float), T_tip)
        self._emit_result(job.tag, oc.make_outcome(chain, code, message, q, job.T, solves,
                                                   T_tip))


__all__ = ["CommandOutputs"]
