"""How the controller takes a target, with no ROS import: refused now (no robot, the stop
latch, measured joints missing, stale or outside the limits, a command problem, a stale
stamp), invalid (the pose, its frame, its goal), or queued for :meth:`work`, superseding
the one still waiting (PREEMPTED).

:class:`TargetIntake` is that part of :class:`~blind_search_ik.app.controller.IkController`
(which sets ``setup``, ``settings``, ``config``, ``checker``, ``stats``, ``stopped``,
``measured``, ``_clock``, ``_pending``, ``lock`` and ``_wake``, and has the outputs'
problem checks and :meth:`_end`).
"""

from __future__ import annotations

import numpy as np

from . import goals
from . import outcomes as oc
from .collision_setup import with_clearance
from .jobs import Job
from .targets import UnknownFrame, frame_transform

NO_MODEL = oc.NO_MODEL
NO_JOINT_STATES = oc.NO_JOINT_STATES
STOPPED = "stopped: ~/stop is latched; targets are refused until ~/start"
# [rad or m] a measured joint this far outside its limits (soft limits included) refuses targets
MEASURED_SLACK = 1e-3


class TargetIntake:
    """Taking targets (see the module)."""

    def submit(self, T_frame, frame_id: str, info: dict, problem: str = "",
               tag=None, point: bool = False) -> bool:
        """Take a new target; an invalid one is rejected (flagged) at once.

        A target still waiting for the solver is superseded: it gets its
        outcome (PREEMPTED) through ``emit_result`` only, no error flag.

        Args:
            T_frame: ``(4, 4)`` target in ``frame_id``, or None with ``problem``.
            frame_id: the target's frame (see :func:`targets.frame_transform`).
            info: fields for the diagnostics (frame_id, stamp).
            problem: why the pose is invalid, or ``""``.
            tag: handed back with the target's outcome (``emit_result``).
            point: a target_point: ``T_frame`` is the point's translation, its goal
                ``target_point_goal`` (else the goal is the ``goal`` parameters').

        Returns:
            True if the target was queued (call :meth:`work`).
        """
        with self.lock:
            self.stats["received"] += 1
            refusal = self._refusal(info.get("stamp_s"))
            if refusal is not None:
                reason, code = refusal
                self._end(Job(None, info, tag, self.setup), "rejected", reason, [], code=code)
                return False
            code, goal = oc.INVALID_GOAL_CONSTRAINTS, None
            if not problem:
                try:
                    T = frame_transform(self.setup.model, self.setup.chain.base_link, frame_id,
                                        self._frame_joints()) @ T_frame
                    goal = self._goal_of(T, point)
                except UnknownFrame as exc:
                    problem, code = str(exc), oc.FRAME_TRANSFORM_FAILURE
                except ValueError as exc:  # a goal parameter this robot's chain refuses
                    problem = str(exc)
            if problem:
                self._end(Job(None, info, tag, self.setup), "rejected",
                          f"invalid target: {problem}", [], code=code)
                return False
            waiting = self._pending is not None
            if waiting:
                self.stats["dropped"] += 1
                self._preempt(self._pending, "superseded by a newer target before its solve")
            self._pending = Job(T, info, tag, self.setup, goal, point)
            if not waiting:
                self._wake()
            return True

    def _refusal(self, stamp: float | None):
        """``(reason, code)`` why no target can be taken now, or None.

        Args:
            stamp: the target's header stamp [s] on the node clock; None or 0: now.
        """
        v = self.settings
        if self.setup is None:
            return NO_MODEL, oc.FAILURE
        if self.stopped:
            return STOPPED, oc.PREEMPTED
        if v.measured_required and self.measured is None:
            return NO_JOINT_STATES, oc.INVALID_ROBOT_STATE
        stale = self.joint_states_problem() or self._measured_outside()
        if stale:
            return f"{stale}; targets are refused", oc.INVALID_ROBOT_STATE
        if self.command_problem():
            return self.command_problem(), oc.FAILURE
        if stamp and v.max_target_age > 0 and self._clock is not None:
            age = self._clock() - stamp
            if age > v.max_target_age:
                return (f"stale target: its stamp is {age:.3f} s old (max_target_age "
                        f"{v.max_target_age:g} s)"), oc.INVALID_GOAL_CONSTRAINTS
        return None

    def _goal_of(self, T, point: bool):
        """The goal of a target in the base frame (None: the plain pose ``T``).

        Raises:
            ValueError: for a goal the chain refuses, or one mode servo cannot stream.
        """
        chain, v = self.setup.chain, self.settings
        goal = goals.point_goal(v, chain, T[:3, 3]) if point else goals.target_goal(
            v, chain, T)
        if v.mode == "direct":  # servo checks each waypoint (app.work)
            goal = with_clearance(goal, T, self.checker, self.config.position_only)
        if goal is not None and v.mode != "direct":
            what = f"target_point ({v.target_point_goal})" if point else f"goal {v.goal}"
            raise ValueError(f"mode servo streams a straight line to a pose; {what} "
                             f"needs mode direct")
        return goal

    def _measured_outside(self) -> str:
        """Why the measured joints are outside the chain's limits (beyond MEASURED_SLACK), or
        ``""``: a motion from there would start with a jump to the limit."""
        if self.measured is None:
            return ""
        chain = self.setup.chain
        q = np.array([self.measured[n] for n in chain.joint_names])
        out = [f"{n} at {x:.6g} (limits [{lo:.6g}, {hi:.6g}])" for n, x, lo, hi in zip(
            chain.joint_names, q, chain.lower, chain.upper)
            if not lo - MEASURED_SLACK <= x <= hi + MEASURED_SLACK]
        return f"measured joints outside their limits: {', '.join(out)}" if out else ""


__all__ = ["TargetIntake", "STOPPED", "MEASURED_SLACK"]
