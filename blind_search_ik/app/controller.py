"""The node's logic with no ROS import: targets, solves, motions, checked commands.

:class:`IkController` owns the robot, the joints and the target in progress.
The node feeds it (robot setups, measured joints, targets, timer ticks, stop)
and gives it three sinks: ``emit_setpoint(command)`` (a
:class:`commands.Command`), ``emit_outcome(ok, rejected, reason, values)``
(the error flag; not called for a superseded target) and ``emit_result(tag,
outcome)`` (exactly once per target submitted, in the order in which they
finish, superseded ones included; :mod:`.outcomes`). Every command is checked
right before it goes to the sink (:func:`commands.command_problem`); one that
fails is not emitted.

Threads: every public method takes :attr:`IkController.lock` (an RLock), and
the sinks are called with it held (so outcomes go out in finishing order).
The solves of :meth:`work` (the direct solve) and :meth:`tick` (a servo
waypoint) run outside the lock, so targets, ``stop``, joint states, parameter
changes and :meth:`snapshot` are never kept waiting by a solve; those two
methods must be called from one thread at a time (they share the solvers). A
motion or solve that was ended meanwhile (stop, a newer target, a new robot)
publishes nothing when its solve returns.
"""

from __future__ import annotations

import math
import threading
from dataclasses import dataclass
from typing import Callable

import numpy as np

from ..core.checks import reach_problem
from ..core.config import SearchConfig
from ..core.search import BlindSearchSolver, Tracker
from . import outcomes as oc
from .commands import JointRun, rest_to_rest_time
from .motion import ServoRun
from .outputs import CommandOutputs
from .robot_setup import RobotSetup, initial_joints
from .settings import NodeSettings
from .status import COUNTERS, OutcomeWindow
from .targets import UnknownFrame, frame_transform

NO_MODEL = oc.NO_MODEL
NO_JOINT_STATES = oc.NO_JOINT_STATES


@dataclass(frozen=True)
class Snapshot:
    """The node's state for one IK question (copied under the lock).

    Attributes:
        setup: the robot, or None before one arrives.
        config: the search configuration.
        q: ``(n,)`` the current joints (measured if known, else commanded), or None.
        measured: the measured joints by name (other chains' included), or None.
    """

    setup: RobotSetup | None
    config: SearchConfig
    q: np.ndarray | None
    measured: dict | None

    @property
    def frame_joints(self) -> dict:
        """joint name -> value for frame transforms: the measured joints, the chain's at ``q``."""
        return dict(self.measured or {}, **dict(zip(self.setup.chain.joint_names,
                                                    self.q.tolist())))


@dataclass(frozen=True)
class _Job:
    """A target in the base frame (None if rejected), its diagnostics fields, the caller's
    tag and the robot it was taken for (None: no robot)."""

    T: np.ndarray | None
    info: dict
    tag: object
    setup: RobotSetup | None


class IkController(CommandOutputs):
    """Newest-target-wins IK for one chain, in ``direct`` or ``servo`` mode.

    No command moves a joint faster than ``velocity_limit_scale`` x its URDF
    velocity: in servo mode the run is capped; in direct mode a far solution
    goes out as one trajectory point whose time covers the move
    (``trajectory``), or as a :class:`commands.JointRun` of capped steps at
    ``control_rate`` (the other types). A target's flag comes when its last
    command is out.

    Attributes:
        setup: the current robot (model, chain, label), or None before one arrives.
        q: ``(n,)`` current commanded joints: the last setpoint, or before
            the first one ``initial_positions`` / mid-limits / measured joints.
        motion: the servo run or joint run in progress (ticked), or None.
        stats: counters since start (:data:`status.COUNTERS`).
        window: the targets finished since the last periodic status.
        lock: the RLock every public method takes (see the module's notes).
    """

    def __init__(self, setup: RobotSetup | None, settings: NodeSettings, config: SearchConfig,
                 emit_setpoint: Callable, emit_outcome: Callable, log: Callable,
                 emit_result: Callable | None = None, wake: Callable | None = None,
                 clock: Callable | None = None):
        """Start on a robot, or with none (every target is refused until one is installed).

        Args:
            setup: the robot, or None.
            settings: the node's own settings (mode, control rate, caps, ...).
            config: the search configuration.
            emit_setpoint: ``emit_setpoint(command)`` publishes a
                :class:`commands.Command`.
            emit_outcome: ``emit_outcome(ok, rejected, reason, values)`` publishes
                the error flag of a finished target.
            log: ``log(level, text)`` with level ``"info"``, ``"warning"`` or ``"error"``.
            emit_result: ``emit_result(tag, outcome)`` gets an
                :class:`~.outcomes.IkOutcome` for every target, with the ``tag``
                given to :meth:`submit`; None: not used.
            wake: ``wake()`` asks for a :meth:`work` call soon; :meth:`submit` calls it
                when it queues a target and none was waiting (a waiting one already
                has its call coming). None: the caller calls :meth:`work` itself.
            clock: ``clock() -> float`` [s] for the age of joint states; None: never stale.

        Raises:
            ValueError: if ``initial_positions`` do not fit the chain.
        """
        self.settings, self.config = settings, config
        self._emit_setpoint, self._emit_outcome, self._log = emit_setpoint, emit_outcome, log
        self._emit_result = emit_result
        self._wake = wake or (lambda: None)
        # The node sets this to "ik_result has a subscriber": with none, building the
        # outcome of every target (a flood of superseded ones) would be work for nobody.
        self.results_wanted = lambda: True
        self.lock = threading.RLock()
        self.stats = dict.fromkeys(COUNTERS, 0)
        self.window = OutcomeWindow()
        self.setup = self.q = self.last_pub = self.measured = self._order = None
        self.motion = self._motion_job = self._pending = self._solvers = None
        self._solving = None  # the job of a direct solve running outside the lock
        self._order_problem, self._last_vel = "", None
        self._clock, self._js_time, self._paused = clock, None, False
        self._trajectory = None
        self._fk_cache = None  # (chain, q, chain.fk(q)) of the last outcome
        if setup is None:
            self._log("warning", f"{NO_MODEL}: waiting for robot_description")
        else:
            self.install(setup, strict=True)

    # ------------------------------------------------------------ inputs
    def configure(self, settings: NodeSettings, config: SearchConfig) -> None:
        """New settings; the solvers are rebuilt before the next solve."""
        with self.lock:
            old_mode = self.settings.mode
            self.settings, self.config, self._solvers = settings, config, None
            if settings.mode != old_mode:
                self._drop_motion(f"stopped: mode changed to {settings.mode} during {{}}")
            elif self.motion is not None:  # a run in progress keeps going under the new caps
                self.motion.caps, self.motion.acc = self.caps(), self._acc()
            self._update_order()

    def install(self, setup: RobotSetup | None, strict: bool = False) -> None:
        """Switch robots (None: no robot); keep the joints when the joint names match.

        A motion or direct solve in progress ends with the flag raised and
        PREEMPTED; a target still waiting is superseded (PREEMPTED, no flag).
        """
        with self.lock:
            old, q_old = self.setup, self.q
            self.setup, self._solvers, self._trajectory = setup, None, None
            if self.motion is not None:
                run, self.motion = self.motion, None
                self._end(self._motion_job, "failed", "robot model replaced during the motion",
                          run.solves, code=oc.PREEMPTED, q=run.q)
            if self._solving is not None:
                job, self._solving = self._solving, None
                self._end(job, "failed", "robot model replaced during the solve", [],
                          code=oc.PREEMPTED, q=q_old)
            if self._pending is not None:
                self.stats["dropped"] += 1
                job, self._pending = self._pending, None
                self._preempt(job, "robot model replaced before the solve", q_old)
            if setup is None:
                self.q = self.last_pub = self.measured = self._order = None
                self._log("warning", f"{NO_MODEL}: waiting for robot_description")
                return
            chain = setup.chain
            if old is not None and old.chain.joint_names == chain.joint_names:
                self.q = chain.clamp(self.q)
            else:
                try:
                    self.q = initial_joints(chain, self.settings.initial_positions)
                except ValueError as exc:
                    if strict:
                        raise
                    self._log("warning", f"{exc}; starting from mid-limits")
                    self.q = chain.mid.copy()
                self.last_pub = self.measured = None
            self._update_order()
            self._log("info", f"robot {setup.label} from {setup.source}: joints "
                              f"{', '.join(chain.joint_names)}")

    def set_measured(self, positions: dict | None) -> None:
        """Measured joints by name (None to forget them); they seed solves and frames."""
        with self.lock:
            if self.setup is None:
                return
            names = self.setup.chain.joint_names
            if positions is not None and any(n not in positions for n in names):
                return  # for a robot that was replaced meanwhile
            self.measured = positions
            self._js_time = self._clock() if positions is not None and self._clock else None
            if positions is not None and self.last_pub is None:  # start where the robot is
                self.q = self.setup.chain.clamp(np.array([positions[n] for n in names]))

    def current_q(self) -> np.ndarray:
        """Measured joints if known, else the commanded ones."""
        with self.lock:
            if self.measured is None:
                return self.q
            return np.array([self.measured[n] for n in self.setup.chain.joint_names])

    def _frame_joints(self) -> dict:
        chain = self.setup.chain
        return dict(self.measured or {}, **dict(zip(chain.joint_names, self.current_q())))

    def snapshot(self) -> Snapshot:
        """The robot, configuration and joints now, for an IK question (:mod:`.query`)."""
        with self.lock:
            q = None if self.setup is None else np.array(self.current_q(), dtype=float)
            return Snapshot(self.setup, self.config, q, self.measured)

    def is_current(self, snapshot: Snapshot) -> bool:
        """True while the robot of ``snapshot`` is still the controller's."""
        with self.lock:
            return snapshot.setup is self.setup

    def submit(self, T_frame, frame_id: str, info: dict, problem: str = "",
               tag=None) -> bool:
        """Take a new target; an invalid one is rejected (flagged) at once.

        A target still waiting for the solver is superseded: it gets its
        outcome (PREEMPTED) through ``emit_result`` only, no error flag.

        Args:
            T_frame: ``(4, 4)`` target in ``frame_id``, or None with ``problem``.
            frame_id: the target's frame (see :func:`targets.frame_transform`).
            info: fields for the diagnostics (frame_id, stamp).
            problem: why the pose is invalid, or ``""``.
            tag: handed back with the target's outcome (``emit_result``).

        Returns:
            True if the target was queued (call :meth:`work`).
        """
        with self.lock:
            self.stats["received"] += 1
            if self.setup is None:
                self._end(_Job(None, info, tag, None), "rejected", NO_MODEL, [],
                          code=oc.FAILURE)
                return False
            if self.settings.use_joint_states and self.measured is None:
                self._end(_Job(None, info, tag, self.setup), "rejected", NO_JOINT_STATES, [],
                          code=oc.INVALID_ROBOT_STATE)
                return False
            code = oc.INVALID_GOAL_CONSTRAINTS
            if not problem:
                try:
                    T = frame_transform(self.setup.model, self.setup.chain.base_link, frame_id,
                                        self._frame_joints()) @ T_frame
                except UnknownFrame as exc:
                    problem, code = str(exc), oc.FRAME_TRANSFORM_FAILURE
            if problem:
                self._end(_Job(None, info, tag, self.setup), "rejected",
                          f"invalid target: {problem}", [], code=code)
                return False
            waiting = self._pending is not None
            if waiting:
                self.stats["dropped"] += 1
                self._preempt(self._pending, "superseded by a newer target before its solve")
            self._pending = _Job(T, info, tag, self.setup)
            if not waiting:
                self._wake()
            return True

    # ------------------------------------------------------------ work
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

    def _start_servo(self, job: _Job, local, dq_start) -> bool:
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

    # ------------------------------------------------------------ outcomes
    def _preempt(self, job: _Job, why: str, q=None, solves=()) -> None:
        """A superseded target: its outcome (PREEMPTED) only, no flag."""
        self._result(job, oc.PREEMPTED, why, list(solves), q)

    def _result(self, job: _Job, code: int, message: str, solves: list, q=None) -> None:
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
