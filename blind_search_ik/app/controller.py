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

The class is in three parts: this module (inputs: robots, settings, joints,
targets), :mod:`.work` (solves, motions, stop) and :mod:`.outputs` (checked
commands, outcomes); :mod:`.jobs` holds its records.
"""

from __future__ import annotations

import threading
from typing import Callable

import numpy as np

from ..core.config import SearchConfig
from . import goals
from . import outcomes as oc
from .jobs import Job, Snapshot
from .outputs import CommandOutputs
from .collision_setup import with_clearance
from .robot_setup import RobotSetup, initial_joints
from .settings import NodeSettings
from .status import COUNTERS, OutcomeWindow
from .targets import UnknownFrame, frame_transform
from .work import MotionWork

NO_MODEL = oc.NO_MODEL
NO_JOINT_STATES = oc.NO_JOINT_STATES
STOPPED = "stopped: ~/stop is latched; targets are refused until ~/start"
# [rad or m] a measured joint this far outside its limits (soft limits included) refuses targets
MEASURED_SLACK = 1e-3

__all__ = ["IkController", "Snapshot", "NO_MODEL", "NO_JOINT_STATES", "STOPPED"]


class IkController(MotionWork, CommandOutputs):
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
        self.setup = self.q = self.dq = self.last_pub = self.measured = self._order = None
        self.motion = self._motion_job = self._pending = self._solvers = None
        self._solving = None  # the job of a direct solve running outside the lock
        self._order_problem, self._vlimits, self._measured_v = "", None, {}
        self._clock, self._js_time, self._paused = clock, None, False
        self._epoch = clock() if clock is not None else 0.0  # origin of the plans' times
        self._sent = None  # (time, start, positions, velocities, times) of the last trajectory
        self.stopped = False  # latched by stop(), released by start()
        self.start_timer = False  # work() started a motion from rest: (re)start the timer
        self._fk_cache = None  # (chain, q, chain.fk(q)) of the last outcome
        self.checker = None  # the robot's CollisionChecker (app.collision_setup), or None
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
            self._update_order()
            if settings.mode != old_mode:
                self._drop_motion(f"stopped: mode changed to {settings.mode} during {{}}")
            elif self.motion is not None and hasattr(self.motion, "caps"):
                # a run in progress keeps going under the new caps
                self.motion.caps, self.motion.acc = self.caps(), self._acc()

    def set_checker(self, checker) -> None:
        """Replace the collision checker of the current robot (None: checking off); solves
        that start after this call use it."""
        with self.lock:
            self.checker = checker

    def install(self, setup: RobotSetup | None, strict: bool = False, checker=None) -> None:
        """Switch robots (None: no robot); keep the joints when the joint names match.

        ``checker``: the new robot's collision checker (None: checking off).

        A motion or direct solve in progress ends with the flag raised and
        PREEMPTED; a target still waiting is superseded (PREEMPTED, no flag).
        """
        with self.lock:
            old, q_old = self.setup, self.q
            self.setup, self._solvers, self._sent = setup, None, None
            self.checker = checker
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
                self.dq = np.zeros(chain.n)
            else:
                self.dq = np.zeros(chain.n)
                try:
                    self.q = initial_joints(chain, self.settings.initial_positions)
                except ValueError as exc:
                    if strict:
                        raise
                    self._log("warning", f"{exc}; starting from mid-limits")
                    self.q = chain.mid.copy()
                self.last_pub = self.measured = self._js_time = None
            self._update_order()
            self._log("info", f"robot {setup.label} from {setup.source}: joints "
                              f"{', '.join(chain.joint_names)}")

    def set_measured(self, positions: dict | None, velocities: dict | None = None,
                     stamp: float | None = None) -> None:
        """Measured joints by name (None to forget them); they seed solves and frames and
        start every motion.

        Args:
            positions: name -> position [rad or m]; must hold every chain joint.
            velocities: name -> velocity [rad/s or m/s] (the message's, if it has them).
            stamp: the message's header stamp [s] on the node clock; None or 0: arrival.
        """
        with self.lock:
            if self.setup is None:
                return
            names = self.setup.chain.joint_names
            if positions is not None and any(n not in positions for n in names):
                return  # for a robot that was replaced meanwhile
            self.measured, self._measured_v = positions, dict(velocities or {})
            now = self._clock() if self._clock else None
            self._js_time = None if positions is None or now is None else (
                stamp if stamp else now)
            if positions is not None and self.last_pub is None and self.motion is None:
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
            return Snapshot(self.setup, self.config, q, self.measured, self.checker)

    def is_current(self, snapshot: Snapshot) -> bool:
        """True while the robot of ``snapshot`` is still the controller's."""
        with self.lock:
            return snapshot.setup is self.setup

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

    def has_pending(self) -> bool:
        """True while a target waits for :meth:`work`."""
        with self.lock:
            return self._pending is not None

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
