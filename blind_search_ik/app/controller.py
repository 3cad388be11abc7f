"""The node's logic with no ROS import: targets, solves, servo runs, checked setpoints.

:class:`IkController` owns the robot, the joints and the target in progress.
The node feeds it (robot setups, measured joints, targets, timer ticks) and
gives it three sinks: ``emit_setpoint(names, q)``, ``emit_outcome(ok,
rejected, reason, values)`` (the error flag and diagnostics; not called for a
superseded target) and ``emit_result(tag, outcome)`` (exactly once per target
submitted, in the order in which they finish, superseded ones included). Every
setpoint is checked right before it goes to the sink
(:func:`motion.setpoint_problem`); one that fails is not emitted.

Threads: every public method takes :attr:`IkController.lock`, and the sinks
are called with it held (so outcomes go out in finishing order). The solves
of :meth:`work` and :meth:`tick` run outside the lock, so targets, parameter
changes and :meth:`snapshot` are never kept waiting by a solve; those two
methods must be called from one thread at a time (they share the solvers).
"""

from __future__ import annotations

import threading
from dataclasses import dataclass
from typing import Callable

import numpy as np

from ..core.checks import reach_problem
from ..core.config import SearchConfig
from ..core.search import BlindSearchSolver, Tracker
from . import outcomes as oc
from .motion import ServoRun, outcome_values, setpoint_problem, step_caps
from .robot_setup import RobotSetup, initial_joints
from .settings import NodeSettings
from .targets import UnknownFrame, frame_transform


@dataclass(frozen=True)
class Snapshot:
    """The node's state for one IK question (copied under the lock).

    Attributes:
        setup: the robot.
        config: the search configuration.
        q: ``(n,)`` the current joints (measured if known, else commanded).
        measured: the measured joints by name (other chains' included), or None.
    """

    setup: RobotSetup
    config: SearchConfig
    q: np.ndarray
    measured: dict | None

    @property
    def frame_joints(self) -> dict:
        """joint name -> value for frame transforms: the measured joints, the chain's at ``q``."""
        return dict(self.measured or {}, **dict(zip(self.setup.chain.joint_names,
                                                    self.q.tolist())))


@dataclass(frozen=True)
class _Job:
    """A target in the base frame, its diagnostics fields and the caller's tag."""

    T: np.ndarray
    info: dict
    tag: object
    setup: RobotSetup


class IkController:
    """Newest-target-wins IK for one chain, in ``direct`` or ``servo`` mode.

    Attributes:
        setup: the current robot (model, chain, label).
        q: ``(n,)`` current commanded joints: the last setpoint, or before
            the first one ``initial_positions`` / mid-limits / measured joints.
        stats: counters ``received, solved, failed, rejected, dropped``.
    """

    def __init__(self, setup: RobotSetup, settings: NodeSettings, config: SearchConfig,
                 emit_setpoint: Callable, emit_outcome: Callable, log: Callable,
                 emit_result: Callable | None = None, wake: Callable | None = None):
        """Start on a robot.

        Args:
            setup: the robot.
            settings: the node's own settings (mode, control rate, caps, ...).
            config: the search configuration.
            emit_setpoint: ``emit_setpoint(joint_names, q)`` publishes a setpoint.
            emit_outcome: ``emit_outcome(ok, rejected, reason, values)`` publishes
                the error flag and diagnostics of a finished target.
            log: ``log(level, text)`` with level ``"info"``, ``"warning"`` or ``"error"``.
            emit_result: ``emit_result(tag, outcome)`` gets an
                :class:`~.outcomes.IkOutcome` for every target, with the ``tag``
                given to :meth:`submit`; None: not used.
            wake: ``wake()`` asks for a :meth:`work` call soon; :meth:`submit` calls it
                when it queues a target and none was waiting (a waiting one already
                has its call coming). None: the caller calls :meth:`work` itself.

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
        self.stats = dict.fromkeys(("received", "solved", "failed", "rejected", "dropped"), 0)
        self.setup = self.q = self.last_pub = self.measured = None
        self.servo = self._servo_job = self._pending = self._solvers = None
        self._fk_cache = None  # (chain, q, chain.fk(q)) of the last outcome
        self.install(setup, strict=True)

    # ------------------------------------------------------------ inputs
    def configure(self, settings: NodeSettings, config: SearchConfig) -> None:
        """New settings; the solvers are rebuilt before the next solve."""
        with self.lock:
            self.settings, self.config, self._solvers = settings, config, None
            if settings.mode != "servo":
                self._drop_servo("stopped: mode changed to direct during the servo motion")
            elif self.servo is not None:  # a run in progress keeps going under the new caps
                self.servo.caps = self.caps()

    def install(self, setup: RobotSetup, strict: bool = False) -> None:
        """Switch robots; keep the joints when the chain has the same joint names."""
        with self.lock:
            old, chain = self.setup, setup.chain
            q_old = self.q
            self.setup, self._solvers = setup, None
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
            if self.servo is not None:
                run, self.servo = self.servo, None
                self._end(self._servo_job, False, "robot model replaced during the motion",
                          run.solves, code=oc.PREEMPTED, q=q_old)
            if self._pending is not None:
                self.stats["dropped"] += 1
                job, self._pending = self._pending, None
                self._preempt(job, "robot model replaced before the solve", q_old)
            self._log("info", f"robot {setup.label} from {setup.source}: joints "
                              f"{', '.join(chain.joint_names)}")

    def set_measured(self, positions: dict | None) -> None:
        """Measured joints by name (None to forget them); they seed solves and frames."""
        with self.lock:
            self.measured = positions
            if positions is not None and self.last_pub is None:  # start where the robot is
                self.q = self.setup.chain.clamp(
                    np.array([positions[n] for n in self.setup.chain.joint_names]))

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
            return Snapshot(self.setup, self.config, np.array(self.current_q(), dtype=float),
                            self.measured)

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
            code = oc.INVALID_GOAL_CONSTRAINTS
            if not problem:
                try:
                    T = frame_transform(self.setup.model, self.setup.chain.base_link, frame_id,
                                        self._frame_joints()) @ T_frame
                except UnknownFrame as exc:
                    problem, code = str(exc), oc.FRAME_TRANSFORM_FAILURE
            if problem:
                self.stats["rejected"] += 1
                self._end(_Job(None, info, tag, self.setup), False, f"invalid target: {problem}",
                          [], rejected=True, code=code)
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
            self._solvers = (Tracker(BlindSearchSolver(chain, cfg)),
                             Tracker(BlindSearchSolver(chain, cfg.replace(restarts=0))))
        return self._solvers

    def work(self) -> bool:
        """Solve the newest target (direct) or start its servo run.

        The direct solve runs outside the lock; if the robot is replaced
        meanwhile, its answer is not published (PREEMPTED, error flag raised).

        Returns:
            True if a servo run started (call :meth:`tick` every control period).
        """
        with self.lock:
            if self._pending is None:
                return False
            job, self._pending = self._pending, None
            direct, local = self._get_solvers()
            if self.settings.mode != "direct":
                return self._start_servo(job, local)
            seed = np.array(self.current_q(), dtype=float)
        result = direct.solve(job.T, seed)
        with self.lock:
            if job.setup is not self.setup:
                self._end(job, False, "robot model replaced during the solve", [result],
                          code=oc.PREEMPTED)
                return False
            ok = result.success and self._publish(result.q, servo=False)
            reason = result.reason if ok or not result.success else "setpoint failed the checks"
            self._end(job, ok, reason, [result])
            return False

    def _start_servo(self, job: _Job, local) -> bool:
        chain, cfg, v = self.setup.chain, self.config, self.settings
        self._drop_servo("superseded by a newer target during the servo motion")
        far = reach_problem(chain, job.T, cfg.etol)
        if far:
            self._end(job, False, far, [])
            return False
        dt = 1.0 / v.control_rate
        self.servo = ServoRun(chain, local.solve, job.T, self.q, v.servo_linear_speed * dt,
                              v.servo_angular_speed * dt, self.caps(),
                              cfg.waypoint_tolerance, cfg.position_only)
        self._servo_job = job
        return True

    def tick(self) -> bool:
        """One servo period: emit the next setpoint. Returns False when no run is active.

        The period's solve runs outside the lock; a run that was dropped
        meanwhile (a newer target, a parameter change) publishes nothing.
        """
        with self.lock:
            run = self.servo
            if run is None:
                return False
        step = run.step()
        with self.lock:
            if self.servo is not run:
                return self.servo is not None
            job = self._servo_job
            if step.failed or not self._publish(step.q, servo=True):
                self.servo = None
                reason = step.reason if step.failed else "setpoint failed the checks"
                self._end(job, False, reason, run.solves)
            elif step.done:
                self.servo = None
                self._end(job, True, run.solves[-1].reason, run.solves, q=step.q)
            return self.servo is not None

    def caps(self):
        """``(n,)`` largest joint change per servo setpoint [rad or m], or None (off)."""
        return step_caps(self.setup.chain, 1.0 / self.settings.control_rate,
                         self.settings.velocity_limit_scale)

    def _drop_servo(self, why: str) -> None:
        if self.servo is not None:
            self.stats["dropped"] += 1
            run, self.servo = self.servo, None
            self._preempt(self._servo_job, why, run.q, run.solves)

    # ------------------------------------------------------------ outputs
    def _publish(self, q, servo: bool) -> bool:
        """Check a setpoint and emit it; False (and an error log) if a check fails."""
        chain = self.setup.chain
        problem = setpoint_problem(chain, q, self.last_pub if servo else None,
                                   self.caps() if servo else None)
        if problem:
            self._log("error", f"setpoint not published: {problem}")
            return False
        self._emit_setpoint(chain.joint_names, q)
        self.q = self.last_pub = np.array(q, dtype=float)
        return True

    def _end(self, job: _Job, ok: bool, reason: str, solves: list, rejected: bool = False,
             code: int | None = None, q=None) -> None:
        """A target is finished: its flag and diagnostics, then its outcome."""
        if not rejected:
            self.stats["solved" if ok else "failed"] += 1
        values = outcome_values(ok, rejected, reason, dict(job.info, mode=self.settings.mode),
                                solves, self.stats)
        self._emit_outcome(ok, rejected, reason, values)
        self._result(job, oc.outcome_code(ok, reason) if code is None else code, reason,
                     solves, q)

    def _preempt(self, job: _Job, why: str, q=None, solves=()) -> None:
        """A superseded or stopped target: its outcome (PREEMPTED) only, no flag."""
        self._result(job, oc.PREEMPTED, why, list(solves), q)

    def _result(self, job: _Job, code: int, message: str, solves: list, q=None) -> None:
        """Emit a target's outcome: the joints are ``q``, else the last solve's, else the
        current ones, with their errors against the target (NaN for a rejected one)."""
        if self._emit_result is None or not self.results_wanted():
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
