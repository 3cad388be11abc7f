"""The controller's motion work, with no ROS import: the direct solve, servo runs and joint
runs, one control period at a time, slowed and stopped before obstacles
(:mod:`.motion_guard`); how they end (stop, superseded, stale joints) is :mod:`.work_stops`.

A mixin of :class:`~.controller.IkController`: :meth:`MotionWork.work` and
:meth:`MotionWork.tick` run their solves outside the controller's lock and must
be called from one thread at a time (they share the solvers); a motion or solve
that was ended meanwhile publishes nothing. A solve that raises ends its target
with FAILURE and the exception's text; the arm brakes to rest and holds.
"""

from __future__ import annotations

import math
import time

import numpy as np

from ..core.checks import reach_problem
from ..core.config import UNTIMED
from ..core.search import BlindSearchSolver, Tracker
from . import outcomes as oc
from .collision_setup import failure_refusal, path_refusal, with_clearance
from .commands import BrakeRun, JointRun
from .jobs import Job
from .motion import ServoRun, ServoStep, setpoint_problem
from .motion_guard import MIN_SCALE, cap_scale, step_refusal
from .outputs import Plan
from .work_stops import MotionStops

def waypoint_timeout(timeout: float, period: float) -> float:
    """The time budget [s] of a servo waypoint solve: one control ``period``, or less when the
    solve ``timeout`` is shorter; but an untimed configuration (``timeout >= UNTIMED``, the
    budget no solve comes near, as the tests set it) keeps its waypoint solves untimed too,
    so that they are bounded by iterations alone and the machine's load changes nothing."""
    return timeout if timeout >= UNTIMED else min(timeout, period)


def solver_error(exc: Exception) -> str:
    """The reason of a target whose solve raised ``exc``."""
    return f"solver error: {type(exc).__name__}: {exc}"


class MotionWork(MotionStops):
    """Solves and motions of :class:`~.controller.IkController` (which sets ``lock``,
    ``setup``, ``config``, ``settings``, ``q``, ``dq``, ``measured``, ``motion``,
    ``_motion_job``, ``_pending``, ``_solving``, ``_solvers``, ``stats``, ``stopped``, and
    has the outputs of :class:`~.outputs.CommandOutputs`)."""

    def _get_solvers(self):
        if self._solvers is None:
            chain, cfg = self.setup.chain, self.config
            local = cfg.replace(restarts=0, timeout=waypoint_timeout(cfg.timeout, self._period()))
            self._solvers = (Tracker(BlindSearchSolver(chain, cfg)),
                             Tracker(BlindSearchSolver(chain, local)))
        return self._solvers

    def warm_up(self) -> float:
        """Solve a few targets on the robot's chain with both solvers' settings, so that every
        kernel is compiled or loaded before the first target; returns the time it took [s].

        The solvers used here are thrown away: the first target meets fresh ones (a
        :class:`Tracker` keeps a history)."""
        from ..core.search.warm import warm_goals, warm_solves  # the set-up's own warm-up

        with self.lock:
            if self.setup is None:
                return 0.0
            chain, cfg = self.setup.chain, self.config
        t0 = time.perf_counter()
        waypoint = waypoint_timeout(cfg.timeout, self._period())
        for config in (cfg, cfg.replace(restarts=0, timeout=waypoint)):
            warm_solves(BlindSearchSolver(chain, config), batch=False)
        if cfg.kernel != "numpy":
            warm_goals(chain)  # goals on compute_ik and target_point: their kernels too
        with self.lock:
            checker = self.checker
        if checker is not None:  # the clearance kernel, compiled or loaded
            solver = BlindSearchSolver(chain, cfg.replace(timeout=UNTIMED, max_iterations=5))
            solver.solve(with_clearance(None, chain.fk(chain.mid), checker), chain.mid)
        return time.perf_counter() - t0

    def work(self) -> bool:
        """Solve the newest target (direct) or start its servo run.

        A motion starts from :meth:`plan_start`: it goes on from what the controller is
        following, else from the measured joints and velocities. Its first command goes out
        at once when the arm was at rest, or when it is a trajectory (timed in node time, so
        it joins the one in progress exactly); position commands that follow a motion in
        progress wait for the next control period. The direct solve runs outside the lock;
        if the target was stopped or the robot replaced meanwhile, its answer is not
        published (that target was finished then).

        Returns:
            True if a motion is in progress (call :meth:`tick` every control period).
        """
        with self.lock:
            if self._pending is None:
                return False
            job, self._pending = self._pending, None
            direct, local = self._get_solvers()
            servo = self.settings.mode != "direct"
            if servo and job.goal is not None:  # the mode changed since it was taken
                self.stats["dropped"] += 1
                self._preempt(job, "superseded by a mode change to servo before its solve "
                              "(a goal other than a pose needs mode direct)")
                return self.motion is not None
            if servo:
                now = self._replace_motion(lambda: self._start_servo(job, local))
            else:
                seed = np.array(self.current_q(), dtype=float)
                self._solving = job
        if servo:  # its first waypoint solve outside the lock
            return self.tick() if now else self.motion is not None
        try:
            # a goal: the solver itself (the tracker's history is of poses)
            result = direct.solve(job.T, seed) if job.goal is None else \
                direct.solver.solve(job.goal, seed)
            error = ""
        except Exception as exc:  # noqa: BLE001 - a solve that raises must not kill the node
            result, error = None, solver_error(exc)
        with self.lock:
            if self._solving is not job:  # stopped, or the robot replaced, meanwhile
                return self.motion is not None
            self._solving = None
            if error or not result.success:
                reason = error or result.reason
                collision = "" if error else failure_refusal(self.checker, result)
                reason = collision or reason
                self._end(job, "failed", reason, [] if error else [result],
                          code=oc.FAILURE if error else None)
                return self.motion is not None
            return self._move_to(job, result)

    def _replace_motion(self, start) -> bool:
        """Supersede the motion in progress with ``start()`` (which sets ``self.motion``
        from :meth:`plan_start`); True if its first command may go now (call :meth:`tick`).
        ``start_timer`` tells the node whether to (re)start the control timer: only when no
        motion was in progress, so that position commands stay one period apart."""
        was_moving = self.motion is not None
        self._drop_motion("superseded by a newer target during {}")
        start()
        self.start_timer = not was_moving
        return self.motion is not None and (not was_moving or self._trajectory_out())

    def _move_to(self, job: Job, result) -> bool:
        """Command a direct answer: refused if it moves a joint too far, else a ramped joint
        run at ``control_rate`` (capped position steps, or trajectories that each end in a
        braking tail)."""
        bad = setpoint_problem(self.setup.chain, result.q)
        too_far = f"setpoint failed the checks: {bad}" if bad else self._displacement_problem(
            result.q)
        if not too_far:  # the exact check along the joint run and at its end
            too_far = path_refusal(self.checker, self.current_q(), result.q)
        if too_far:
            if bad:
                self._log("error", f"setpoint not published: {bad}")
            self._end(job, "failed", too_far, [result])
            return self.motion is not None
        if self.settings.command_out_type == "none":
            self.q, self.dq = np.array(result.q, float), np.zeros(self.setup.chain.n)
            self._end(job, "solved", result.reason, [result])
            return False

        def start():
            q, dq = self.start_state()
            self.motion = JointRun(q, result.q, self.caps(), self._acc(), dq)
            self.motion.solves.append(result)
            self._motion_job = job

        return self._tick_locked() if self._replace_motion(start) else self.motion is not None

    def _displacement_problem(self, q) -> str:
        """Why a direct answer moves the arm too far from where it is, or ``""``."""
        bound = self.settings.max_joint_displacement
        if bound <= 0.0:
            return ""
        d = np.abs(np.asarray(q, float) - self.current_q())
        i = int(np.argmax(d))
        if d[i] <= bound:
            return ""
        return (f"answer refused: joint {self.setup.chain.joint_names[i]!r} would move "
                f"{d[i]:.4g} (rad or m) from where it is, more than max_joint_displacement "
                f"{bound:g}; nothing moves")

    def _start_servo(self, job: Job, local) -> None:
        chain, cfg, v = self.setup.chain, self.config, self.settings
        far = reach_problem(chain, job.T, cfg.etol)
        if far:
            self._end(job, "failed", far, [])
            return
        dt = self._period()
        q, dq = self.start_state()
        self.motion = ServoRun(chain, local.solve, job.T, q, v.servo_linear_speed * dt,
                               v.servo_angular_speed * dt, self.caps(),
                               cfg.waypoint_tolerance, cfg.position_only,
                               max_overruns=max(0, math.ceil(cfg.timeout / dt) - 1),
                               acc=self._acc(), dq_start=dq,
                               max_periods=math.ceil(v.servo_timeout / dt - 1e-9))
        self._motion_job = job

    def tick(self) -> bool:
        """One control period: emit the next command. Returns False when no motion is active.

        The period's solves (servo) run outside the lock; a motion that was
        ended meanwhile (stop, a newer target, a parameter change, a new
        robot) publishes nothing.
        """
        with self.lock:
            return self._tick_locked()

    def _tick_locked(self) -> bool:
        run = self.motion
        if run is None:
            return False
        if self._hold_if_stale():
            return True
        plan = self.plan_start(handover=False) if self._trajectory_out() else None
        if plan is not None and plan.committed:  # go on from the curve the controller follows
            run.q, run.dq = plan.q.copy(), plan.dq.copy()
        elif plan is not None:
            plan = Plan(plan.now, [], run.q.copy(), run.dq.copy(), plan.now)
        wanted = self.steps_wanted(plan)
        if self.checker is not None and not isinstance(run, BrakeRun):  # slow near obstacles
            caps = self.caps()
            try:
                scale = cap_scale(self.checker, run.q, run.dq, caps, self._acc())
            except Exception:  # noqa: BLE001 - slow; the step check below stops the motion
                scale = MIN_SCALE
            run.caps = caps * scale
        q0 = run.q.copy()  # where this period's steps start
        if not isinstance(run, ServoRun):  # no solve: all of it under the lock
            return self._advance(run, plan, self._steps(run, wanted), q0)
        self.lock.release()  # the waypoint solves run outside the lock
        try:
            steps = self._steps(run, wanted)
        finally:
            self.lock.acquire()
        if self.motion is not run:
            return self.motion is not None
        return self._advance(run, plan, steps, q0)

    @staticmethod
    def _steps(run, wanted: int) -> list:
        """Up to ``wanted`` steps of ``run`` (fewer at its end, on a failure or an overrun),
        each with the run's ``dq`` after it."""
        out = []
        for _ in range(wanted):
            try:
                step = run.step()
            except Exception as exc:  # noqa: BLE001 - a solve that raises must not kill us
                step = ServoStep(None, False, True, None, solver_error(exc))
            out.append((step, None if step.q is None else run.dq.copy()))
            if step.done or step.failed or step.overrun:
                break
        return out

    def _advance(self, run, plan, steps, q0) -> bool:
        """Publish the steps of ``run`` (the current motion, its steps from ``q0 (n,)``);
        finish the target at its end."""
        job = self._motion_job if not isinstance(run, BrakeRun) else None
        if job is not None and self.checker is not None:
            steps = self._clear_steps(steps, q0)
        moves = [(s.q, dq) for s, dq in steps if s.q is not None and not s.failed]
        last = steps[-1][0]
        self.stats["overruns"] += sum(1 for s, _ in steps if s.overrun)
        problem = ""
        if moves and self._trajectory_out():
            problem = self._publish_plan(plan, [q for q, _ in moves], [d for _, d in moves])
        elif moves:
            problem = self._publish_position(*moves[-1])
        if last.failed or problem:
            self.motion = None
            reason = last.reason if last.failed else f"setpoint failed the checks: {problem}"
            held = last.failed and last.result is None  # servo_timeout: report where it holds
            code = oc.FAILURE if reason.startswith("solver error") else None
            if job is not None:
                self._end(job, "failed", reason, run.solves, q=run.q if held else None,
                          code=code)
            self._brake()
        elif last.done:
            self.motion = None
            self.dq = np.zeros(self.setup.chain.n)  # arrived at rest: the next step is none
            if job is not None:
                self._end(job, "solved", run.solves[-1].reason, run.solves, q=last.q)
        return self.motion is not None

    def _clear_steps(self, steps, q0) -> list:
        """``steps`` up to the first that fails :func:`motion_guard.step_refusal` (its segment
        or its braking path too close; the first from ``q0 (n,)``), which becomes a failed
        step naming the two bodies."""
        out, q, acc = [], q0, self._acc()
        for step, dq in steps:
            if step.q is not None and not step.failed:
                try:
                    why = step_refusal(self.checker, q, step.q, dq, acc, end=step.done)
                except Exception as exc:  # noqa: BLE001 - no step goes out unchecked
                    why = (f"collision check error: {type(exc).__name__}: {exc}; the motion "
                           "stops before the step")
                if why:
                    out.append((ServoStep(None, False, True, step.result, why), None))
                    return out
                q = step.q
            out.append((step, dq))
        return out


__all__ = ["MotionWork", "solver_error"]
