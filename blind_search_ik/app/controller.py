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

The class is in parts: this module (robots, settings, joints), :mod:`.target_intake`
(targets taken or refused), :mod:`.work` (solves, motions, stop), :mod:`.outputs`
(checked commands) and :mod:`.target_outcomes` (the flag and outcome of each target);
:mod:`.jobs` holds its records.
"""

from __future__ import annotations

import threading
from typing import Callable

import numpy as np

from ..core.config import SearchConfig
from . import outcomes as oc
from .jobs import Snapshot
from .outputs import CommandOutputs
from .target_intake import STOPPED, TargetIntake
from .target_outcomes import TargetOutcomes
from .robot_setup import RobotSetup, initial_joints
from .settings import NodeSettings
from .status import COUNTERS, OutcomeWindow
from .work import MotionWork

NO_MODEL = oc.NO_MODEL
NO_JOINT_STATES = oc.NO_JOINT_STATES


__all__ = ["IkController", "Snapshot", "NO_MODEL", "NO_JOINT_STATES", "STOPPED"]


class IkController(TargetIntake, MotionWork, CommandOutputs, TargetOutcomes):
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

    def has_pending(self) -> bool:
        """True while a target waits for :meth:`work`."""
        with self.lock:
            return self._pending is not None
