"""The controller's motion work, with no ROS import: the direct solve, servo runs and joint
runs, one control period at a time, and how they end (stop, superseded).

A mixin of :class:`~.controller.IkController`: :meth:`MotionWork.work` and
:meth:`MotionWork.tick` run their solves outside the controller's lock and must
be called from one thread at a time (they share the solvers); a motion or solve
that was ended meanwhile publishes nothing.
"""

from __future__ import annotations

import math

import numpy as np

from ..core.checks import reach_problem
from ..core.search import BlindSearchSolver, Tracker
from .commands import JointRun, rest_to_rest_time
from .jobs import Job
from .motion import ServoRun


class MotionWork:
    """Solves and motions of :class:`~.controller.IkController` (which sets ``lock``,
    ``setup``, ``config``, ``settings``, ``q``, ``last_pub``, ``measured``, ``motion``,
    ``_motion_job``, ``_pending``, ``_solving``, ``_solvers``, ``stats``, and has the
    outputs of :class:`~.outputs.CommandOutputs`)."""

    def _get_solvers(self):
        if self._solvers is None:
            chain, cfg = self.setup.chain, self.config
            local = cfg.replace(restarts=0, timeout=min(cfg.timeout, self._period()))
            self._solvers = (Tracker(BlindSearchSolver(chain, cfg)),
                             Tracker(BlindSearchSolver(chain, local)))
        return self._solvers

    def work(self) -> bool:
        """Solve the newest target (direct) or start its servo run.

        The direct solve runs outside the lock; if the target was stopped or
        the robot replaced meanwhile, its answer is not published (that target
        was finished then).

        Returns:
            True if a motion is in progress (call :meth:`tick` every control period).
        """
        with self.lock:
            if self._pending is None:
                return False
            job, self._pending = self._pending, None
            direct, local = self._get_solvers()
            chain, cfg, v = self.setup.chain, self.config, self.settings
            dq_start = None if self.motion is None else self.motion.dq  # go on at its speed
            self._drop_motion("superseded by a newer target during {}")
            if v.use_joint_states and self.measured is not None:  # start where the robot is
                self.q, self.last_pub = self.current_q(), None
            if v.mode != "direct":
                return self._start_servo(job, local, dq_start)
            seed = np.array(self.current_q(), dtype=float)
            self._solving = job
        result = direct.solve(job.T, seed)
        with self.lock:
            if self._solving is not job:  # stopped, or the robot replaced, meanwhile
                return self.motion is not None
            self._solving = None
            if not result.success:
                self._end(job, "failed", result.reason, [result])
                return False
            v = self.settings
            if v.command_out_type == "trajectory" or self.caps() is None:
                duration = rest_to_rest_time(self.q, result.q, self._vcaps(), self._period())
                problem = self._publish(result.q, duration=duration)
                self._end(job, "failed" if problem else "solved",
                          f"setpoint failed the checks: {problem}" if problem else result.reason,
                          [result])
                return False
            self.motion = JointRun(self.q, result.q, self.caps(), self._acc(), dq_start)
            self.motion.solves.append(result)
            self._motion_job = job
            return self.tick()

    def _start_servo(self, job: Job, local, dq_start) -> bool:
        chain, cfg, v = self.setup.chain, self.config, self.settings
        far = reach_problem(chain, job.T, cfg.etol)
        if far:
            self._end(job, "failed", far, [])
            return False
        dt = self._period()
        self.motion = ServoRun(chain, local.solve, job.T, self.q, v.servo_linear_speed * dt,
                               v.servo_angular_speed * dt, self.caps(),
                               cfg.waypoint_tolerance, cfg.position_only,
                               max_overruns=max(0, math.ceil(cfg.timeout / dt) - 1),
                               acc=self._acc(), dq_start=dq_start,
                               max_periods=math.ceil(v.servo_timeout / dt - 1e-9))
        self._motion_job = job
        return True

    def tick(self) -> bool:
        """One control period: emit the next command. Returns False when no motion is active.

        The period's solve (servo) runs outside the lock; a motion that was
        ended meanwhile (stop, a newer target, a parameter change, a new
        robot) publishes nothing.
        """
        with self.lock:
            run = self.motion
            if run is None:
                return False
            if self._hold_if_stale():
                return True
            if isinstance(run, JointRun):  # no solve: all of it under the lock
                return self._advance(run, run.step())
        step = run.step()
        with self.lock:
            if self.motion is not run:
                return self.motion is not None
            return self._advance(run, step)

    def _advance(self, run, step) -> bool:
        """Publish one step of ``run`` (the current motion); finish the target at its end."""
        if step.overrun:
            self.stats["overruns"] += 1
            return True
        job = self._motion_job
        problem = "" if step.failed else self._publish(step.q, moving=not step.done)
        if step.failed or problem:
            self.motion = None
            reason = step.reason if step.failed else f"setpoint failed the checks: {problem}"
            held = step.failed and step.result is None  # servo_timeout: report where it holds
            self._end(job, "failed", reason, run.solves, q=run.q if held else None)
        elif step.done:
            self.motion = None
            self._end(job, "solved", run.solves[-1].reason, run.solves, q=step.q)
        return self.motion is not None

    def stop(self) -> str:
        """End the motion at once (the last command holds) and drop the pending target.

        Each dropped target (the motion's, a direct solve's, the pending one)
        is finished with the flag raised and the reason ``"stopped"``
        (PREEMPTED on ``emit_result``); the controller stays ready for the
        next target.

        Returns:
            What was stopped, or ``"nothing to stop"``.
        """
        with self.lock:
            what = ["the trajectory in progress, holding where it is"] if (
                self._stop_trajectory()) else []
            if self.motion is not None:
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
            return f"stopped {' and '.join(what)}" if what else "nothing to stop"

    def _drop_motion(self, why: str) -> None:
        """A newer target or a mode change supersedes the motion: PREEMPTED, no flag.

        ``why`` names the motion with ``{}`` ("the servo motion" or "the capped steps")."""
        if self.motion is not None:
            self.stats["dropped"] += 1
            run, self.motion = self.motion, None
            what = "the servo motion" if isinstance(run, ServoRun) else "the capped steps"
            self._preempt(self._motion_job, why.format(what), run.q, run.solves)


__all__ = ["MotionWork"]
