"""The controller's outputs, with no ROS import: caps, joint order, checked commands,
and where the arm is taken to be (targets are finished by :mod:`.target_outcomes`).

:class:`CommandOutputs` is the part of
:class:`~blind_search_ik.app.controller.IkController` that turns the motions'
chain-order steps into checked :class:`commands.Command` objects for the
``emit_setpoint`` sink, and knows the caps (velocity, acceleration) and the age of the measured joints.

The motions keep a position command ``q`` and its step ``dq`` per control
period. Position outputs publish ``q``; a trajectory publishes the point of the
step (:func:`profile.point_state`) and a braking tail to rest, so that JTC,
with Jazzy's defaults, takes every message and an arm whose stream stops
brakes. Every motion starts from :meth:`CommandOutputs.start_state`: the
measured joints and velocities when they are read, else the state the last
trajectory has the controller in now, else the last command.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .commands import (command_order, joint_velocity_limits, position_command,
                       trajectory_command, velocity_caps)
from .profile import braking_tail, point_state, ramp_state, sample_trajectory
from .settings import velocity_limit_entries

# The arm follows the commands while its measured joints are within this many control periods
# at the velocity cap of where the commands have it; else motions start from the measured.
TRACKING_PERIODS = 3


@dataclass
class Plan:
    """Where the next motion step starts.

    Attributes:
        now: the node time of the plan [s].
        committed: indices of the last trajectory's points the next one repeats (they are
            still ahead of the controller and lead to the start).
        q: ``(n,)`` the ramp's position command at the start [rad or m].
        dq: ``(n,)`` its step [rad or m per period].
        t: the node time of the start [s] (the last committed point's, else now).
    """

    now: float
    committed: list
    q: np.ndarray
    dq: np.ndarray
    t: float


@dataclass(frozen=True)
class Sent:
    """The last trajectory sent, in node time: when, the state it started from, its points
    (``times (m,)`` [s], positions and velocities ``(m, n)``) and the ramp's ``(q, dq)`` at
    each point."""

    time: float
    start: tuple
    times: np.ndarray
    positions: np.ndarray
    velocities: np.ndarray
    ramp_q: np.ndarray
    ramp_dq: np.ndarray


class CommandOutputs:
    """Caps and checked commands of :class:`IkController` (which sets the attributes used here:
    ``setup``, ``settings``, ``q``, ``dq``, ``last_pub``, ``measured``, ``_order``,
    ``_order_problem``, ``_clock``, ``_js_time``, ``_sent``, ``_motion_job``, ``stats``,
    ``window``, ``_emit_setpoint`` and ``_log``; targets are finished by
    :class:`~.target_outcomes.TargetOutcomes`)."""

    def _update_order(self) -> None:
        """Output order and velocity limits; a problem with either blocks every command."""
        if self.setup is None:
            return
        chain, v = self.setup.chain, self.settings
        self._vlimits, problem = joint_velocity_limits(
            chain, v.default_velocity_limit, velocity_limit_entries(v.velocity_limits))
        try:
            self._order = command_order(chain.joint_names, v.command_joints,
                                        self.setup.model.joints)
        except ValueError as exc:
            self._order, problem = None, str(exc)
        if problem and v.command_out_type != "none":
            self._log("error", f"no command can be published: {problem}")
        self._order_problem = problem

    def command_problem(self) -> str:
        """Why no command can be published now (for refusing targets), or ``""``."""
        if self.settings.command_out_type == "none":
            return ""
        return self._order_problem

    def joint_states_problem(self) -> str:
        """Why the measured joints cannot be trusted now (stale), or ``""``."""
        v = self.settings
        if not v.reads_joint_states or v.joint_states_timeout <= 0 or self._js_time is None:
            return ""
        age = self._clock() - self._js_time
        if age <= v.joint_states_timeout:
            return ""
        return (f"joint_states stale: the last one is {age:.2f} s old (joint_states_timeout "
                f"{v.joint_states_timeout:g} s)")

    def caps(self):
        """``(n,)`` largest joint change per control period [rad or m]."""
        return self._vcaps() * self._period()

    def _acc(self):
        """``(n,)`` largest change of a joint's step per period [rad or m], or None (off)."""
        tau = self.settings.acceleration_time
        return None if tau <= 0.0 else self.caps() * self._period() / tau

    def _accel(self):
        """``(n,)`` acceleration caps [rad/s^2 or m/s^2], or None (off)."""
        tau = self.settings.acceleration_time
        return None if tau <= 0.0 else self._vcaps() / tau

    def _vcaps(self):
        return velocity_caps(self._vlimits, self.settings.velocity_limit_scale)

    def _period(self) -> float:
        return 1.0 / self.settings.control_rate

    def _trajectory_out(self) -> bool:
        return self.settings.command_out_type == "trajectory"

    # ------------------------------------------------------------ where the arm is
    def _now(self) -> float:
        """Node time [s] since the controller started: trajectories are timed in it (the
        node clock's seconds since 1970 have a resolution of 0.2 us, too coarse for the
        cubics' accelerations)."""
        return 0.0 if self._clock is None else self._clock() - self._epoch

    def _measured_state(self) -> tuple:
        """``(q, v)`` measured, extrapolated to now by at most one period (chain order)."""
        names = self.setup.chain.joint_names
        q = np.array([self.measured[n] for n in names], dtype=float)
        v = np.array([self._measured_v.get(n, 0.0) for n in names], dtype=float)
        age = 0.0 if self._clock is None or self._js_time is None else min(
            max(self._now() - self._js_time, 0.0), self._period())
        return self.setup.chain.clamp(q + v * age), v

    def _tracking(self, q_expected) -> bool:
        """True unless the measured joints are further from ``q_expected`` than the arm covers
        in TRACKING_PERIODS at its cap (then it is not following the commands)."""
        if self.measured is None:
            return True
        q_m, _ = self._measured_state()
        tol = self._vcaps() * self._period() * TRACKING_PERIODS
        return bool(np.all(np.abs(q_m - q_expected) <= tol))

    def plan_start(self, handover: bool = True) -> Plan:
        """Where the next motion step starts (:class:`Plan`).

        Within a motion (``handover`` False): the trajectory's committed curve, else the last
        command. At a hand-over (a new motion, a resumed one): the same while the measured
        joints show that the arm follows it (:data:`TRACKING_PERIODS`), else the measured
        joints and velocities, else the last command."""
        now, dt = self._now(), self._period()
        follows = (lambda q: True) if not handover else self._tracking
        if self._trajectory_out() and self._sent is not None:
            t = self._sent.times
            ahead = np.nonzero(t > now + 1e-6)[0]  # a point within 1 us of now: reached
            if ahead.size and follows(self._curve_at(now)[0]):
                later = np.nonzero(t > now + dt / 2)[0]
                c = int(later[0]) if later.size else int(ahead[-1])
                return Plan(now, list(range(int(ahead[0]), c + 1)), self._sent.ramp_q[c].copy(),
                            self._sent.ramp_dq[c].copy(), float(t[c]))
        moving = self.motion is not None or np.any(self.dq)
        if not handover or (not self._trajectory_out() and moving and follows(self.q)):
            return Plan(now, [], self.q.copy(), self.dq.copy(), now)
        if self.measured is not None:
            q, v = self._measured_state()
            q, dq = ramp_state(q, v, dt) if self._trajectory_out() else (q, v * dt)
            return Plan(now, [], q, dq, now)
        return Plan(now, [], self.q.copy(), self.dq.copy(), now)

    def start_state(self) -> tuple:
        """``(q, dq)`` of :meth:`plan_start` at a hand-over: the ramp's position command and
        step. A start that does not go on from the last trajectory drops it (the controller
        is not following it)."""
        plan = self.plan_start()
        if not plan.committed:
            self._sent = None
        if not self._trajectory_out():  # the next position command steps from here
            self.q, self.dq = plan.q.copy(), plan.dq.copy()
        return plan.q, plan.dq

    def _curve_at(self, t: float) -> tuple:
        """``(q, v)`` the last trajectory has the controller in at node time ``t``."""
        sent = self._sent
        return sample_trajectory(sent.start, sent.positions, sent.velocities,
                                 sent.times - sent.time, t - sent.time)

    def steps_wanted(self, plan: Plan) -> int:
        """How many ramp steps the next message needs: one for position commands; for a
        trajectory, enough to reach past 1.5 periods from now (the next message then finds
        a committed moving point to go on from, at least half a period ahead)."""
        if not self._trajectory_out():
            return 1
        dt = self._period()
        return max(1, int(np.ceil((plan.now + 1.5 * dt - plan.t) / dt - 1e-9)))

    # ------------------------------------------------------------ publishing
    def _extras(self) -> tuple:
        """``(name -> held position of the joints outside the chain, problem)``."""
        names = [i for i in self._order if isinstance(i, str)]
        missing = [n for n in names if self.measured is None or n not in self.measured]
        if missing:
            return {}, (f"command_joints {missing} are outside the chain and not measured: "
                        "they must be held at their measured positions")
        return {n: float(self.measured[n]) for n in names}, ""

    def _emit(self, build) -> str:
        """Build a command with ``build(extras)`` and emit it; ``""`` or the problem."""
        problem = self._order_problem
        if self.settings.command_out_type == "none":
            return ""
        extras = {}
        if not problem:
            extras, problem = self._extras()
        command = None
        if not problem:
            command, problem = build(extras)
        if problem:
            self._log("error", f"setpoint not published: {problem}")
            return problem
        self._emit_setpoint(command)
        return ""

    def _publish_position(self, q, dq) -> str:
        """Check and emit a position command (``q`` after step ``dq``, chain order)."""
        q, dq = np.asarray(q, float), np.asarray(dq, float)
        prev = None if self.last_pub is None else self.q
        problem = self._emit(lambda ex: position_command(
            self.setup.chain, self._order, ex, q, prev, self._vcaps(), self._period()))
        if not problem:
            self.q, self.dq, self.last_pub = q.copy(), dq.copy(), True
        return problem

    def _publish_plan(self, plan: Plan, qs, dqs) -> str:
        """Emit one trajectory: the committed points of ``plan``, the points of the ramp
        steps ``qs, dqs`` (``(k, n)``, one period apart after ``plan.t``), and a braking
        tail; ``""`` or the problem (logged, not emitted)."""
        dt, n = self._period(), self.setup.chain.n
        qs, dqs = np.reshape(qs, (-1, n)), np.reshape(dqs, (-1, n))
        ps, ws = point_state(qs, dqs, dt)
        old = self._sent
        keep = plan.committed
        t = np.r_[old.times[keep] if keep else [], plan.t + dt * np.arange(1, len(qs) + 1)]
        P = np.vstack([old.positions[keep]] + [ps]) if keep else ps
        W = np.vstack([old.velocities[keep]] + [ws]) if keep else ws
        RQ = np.vstack([old.ramp_q[keep]] + [qs]) if keep else qs
        RD = np.vstack([old.ramp_dq[keep]] + [dqs]) if keep else dqs
        if P.shape[0] == 0:
            return ""
        tail_p, tail_w = braking_tail(P[-1], W[-1], self._accel_or_inf(), dt)
        t_last = t[-1] if t.size else plan.now
        t = np.r_[t, t_last + dt * np.arange(1, len(tail_p) + 1)]
        P, W = np.vstack([P, tail_p]), np.vstack([W, tail_w])
        RQ = np.vstack([RQ, tail_p + 0.5 * tail_w * dt])
        RD = np.vstack([RD, tail_w * dt])
        if keep:  # the controller is on the committed curve now
            start = self._curve_at(plan.now)
        else:  # it is where the plan starts (measured, or the last command)
            start = point_state(plan.q, plan.dq, dt)
        chain = self.setup.chain
        problem = self._emit(lambda ex: trajectory_command(
            chain, self._order, ex, start, P, W, t - plan.now, self._vcaps(), self._accel()))
        if not problem and self.settings.command_out_type != "none":
            self._sent = Sent(plan.now, (np.asarray(start[0], float), np.asarray(start[1],
                              float)), t, P, W, RQ, RD)
            self.q, self.dq, self.last_pub = RQ[-1].copy(), RD[-1].copy(), True
        return problem

    def _brake_trajectory(self) -> bool:
        """Emit the committed curve and a braking tail from it (the arm brings itself to
        rest); True if one was sent (False: nothing was moving, or it failed its checks)."""
        if self._sent is None or not np.any(self._sent.times > self._now()):
            return False
        plan = self.plan_start(handover=False)  # the curve it follows, whatever was measured
        if not plan.committed:
            return False
        return not self._publish_plan(plan, np.zeros((0, self.setup.chain.n)),
                                      np.zeros((0, self.setup.chain.n)))

    def _accel_or_inf(self):
        accel = self._accel()
        return np.full(self.setup.chain.n, np.inf) if accel is None else accel

    # ------------------------------------------------------------ outcomes


__all__ = ["CommandOutputs", "Plan", "Sent", "TRACKING_PERIODS"]
