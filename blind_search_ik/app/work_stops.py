"""How the controller's motions end, with no ROS import: ``~/stop`` and ``~/start``, the brake
to rest, the hold while the measured joints are stale, and a motion superseded.

A mixin of :class:`~.work.MotionWork` (the attributes it uses are listed there).
"""

from __future__ import annotations

import numpy as np

from .commands import BrakeRun
from .motion import ServoRun


class MotionStops:
    """The stops of :class:`~.controller.IkController` (through :class:`~.work.MotionWork`)."""

    def _brake(self) -> str:
        """Bring the arm to rest under the acceleration cap from where it is, then hold: one
        trajectory to rest, or a :class:`commands.BrakeRun` of position commands."""
        if self.settings.command_out_type == "none":
            return ""
        if self._trajectory_out():
            return "braking to rest" if self._brake_trajectory() else ""
        if self.last_pub is not None and np.any(self.dq):
            self.motion, self._motion_job = BrakeRun(self.q, self.dq, self._acc()), None
            return "braking to rest"
        return ""

    def _hold_if_stale(self) -> bool:
        """True while the measured joints are stale: the motion brakes to rest and holds
        (flag raised once); once they are fresh it resumes from rest, under the ramp."""
        stale = self.joint_states_problem()
        run = self.motion
        if stale and not self._paused:
            values = dict(self._motion_job.info if self._motion_job else {},
                          outcome="paused", reason=stale)
            self._emit_outcome(False, False, f"{stale}: braking to rest and holding", values)
            self._paused = BrakeRun(self.q, self.dq, self._acc())
            if self._trajectory_out():
                self._brake_trajectory()
        elif stale and not self._trajectory_out():
            step = self._paused.step()
            if np.any(self._paused.dq) or not step.done:
                self._publish_position(step.q, self._paused.dq)
        elif not stale and self._paused:
            self._log("info", "joint_states are fresh again: the motion resumes from rest")
            self.q, _ = self.start_state()
            self.dq = np.zeros(self.setup.chain.n)
            if hasattr(run, "dq"):
                run.q, run.dq = self.q.copy(), self.dq.copy()
            self._paused = False
        return bool(stale)

    def stop(self) -> str:
        """Brake every joint to rest under the acceleration cap, then hold; latch: targets
        are refused until :meth:`start`.

        Each dropped target (the motion's, a direct solve's, the pending one)
        is finished with the flag raised and the reason ``"stopped"``
        (PREEMPTED on ``emit_result``).

        Returns:
            What was stopped, or ``"nothing to stop"`` (latched either way).
        """
        with self.lock:
            self.stopped, what = True, []
            if self.motion is not None and not isinstance(self.motion, BrakeRun):
                run, self.motion = self.motion, None
                self._end(self._motion_job, "stopped", "stopped", run.solves, q=run.q)
                what.append("the motion in progress")
            if self._solving is not None:
                job, self._solving = self._solving, None
                self._end(job, "stopped", "stopped", [])
                what.append("the solve in progress")
            if self._pending is not None:
                job, self._pending = self._pending, None
                self._end(job, "stopped", "stopped", [])
                what.append("the pending target")
            braking = self._brake() if self.motion is None else "braking to rest"
            if braking:
                what.append(f"the arm ({braking})")
            done = f"stopped {' and '.join(what)}" if what else "nothing to stop"
            return f"{done}; targets are refused until ~/start"

    def start(self) -> str:
        """Release the latch of :meth:`stop`: targets are taken again."""
        with self.lock:
            was, self.stopped = self.stopped, False
            return "targets are taken again" if was else "not stopped: targets were taken"

    def _drop_motion(self, why: str) -> None:
        """A newer target or a mode change supersedes the motion: PREEMPTED, no flag.

        ``why`` names the motion with ``{}`` ("the servo motion" or "the capped steps")."""
        run, self.motion = self.motion, None
        if run is not None and not isinstance(run, BrakeRun):
            self.stats["dropped"] += 1
            what = "the servo motion" if isinstance(run, ServoRun) else "the capped steps"
            self._preempt(self._motion_job, why.format(what), run.q, run.solves)


__all__ = ["MotionStops"]
