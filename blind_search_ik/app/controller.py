"""The node's logic with no ROS import: targets, solves, motions, checked commands.

:class:`IkController` owns the robot, the joints and the target in progress.
The node feeds it (robot setups, measured joints, targets, timer ticks, stop)
and gives it two sinks: ``emit_setpoint(command)`` (a
:class:`commands.Command`) and ``emit_outcome(ok, rejected, reason, values)``.
Every command is checked right before it goes to the sink
(:func:`commands.command_problem`); one that fails is not emitted.
"""

from __future__ import annotations

import math
from typing import Callable

import numpy as np

from ..core.checks import reach_problem
from ..core.config import SearchConfig
from ..core.search import BlindSearchSolver, Tracker
from .commands import JointRun, rest_to_rest_time
from .motion import ServoRun
from .outputs import CommandOutputs
from .robot_setup import RobotSetup, initial_joints
from .settings import NodeSettings
from .status import COUNTERS, OutcomeWindow
from .targets import UnknownFrame, frame_transform

NO_MODEL = "no robot model yet"
NO_JOINT_STATES = "no joint_states yet (use_joint_states is on)"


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
    """

    def __init__(self, setup: RobotSetup | None, settings: NodeSettings, config: SearchConfig,
                 emit_setpoint: Callable, emit_outcome: Callable, log: Callable,
                 clock: Callable | None = None):
        """Start on a robot, or with none (every target is refused until one is installed).

        Args:
            setup: the robot, or None.
            settings: the node's own settings (mode, control rate, caps, ...).
            config: the search configuration.
            emit_setpoint: ``emit_setpoint(command)`` publishes a
                :class:`commands.Command`.
            emit_outcome: ``emit_outcome(ok, rejected, reason, values)`` publishes
                the error flag and diagnostics of a finished target.
            log: ``log(level, text)`` with level ``"info"``, ``"warning"`` or ``"error"``.
            clock: ``clock() -> float`` [s] for the age of joint states; None: never stale.

        Raises:
            ValueError: if ``initial_positions`` do not fit the chain.
        """
        self.settings, self.config = settings, config
        self._emit_setpoint, self._emit_outcome, self._log = emit_setpoint, emit_outcome, log
        self.stats = dict.fromkeys(COUNTERS, 0)
        self.window = OutcomeWindow()
        self.setup = self.q = self.last_pub = self.measured = self._order = None
        self.motion = self._motion_info = self._pending = self._solvers = None
        self._order_problem, self._last_vel = "", None
        self._clock, self._js_time, self._paused = clock, None, False
        self._trajectory = None
        if setup is None:
            self._log("warning", f"{NO_MODEL}: waiting for robot_description")
        else:
            self.install(setup, strict=True)

    # ------------------------------------------------------------ inputs
    def configure(self, settings: NodeSettings, config: SearchConfig) -> None:
        """New settings; the solvers are rebuilt before the next solve."""
        old_mode = self.settings.mode
        self.settings, self.config, self._solvers = settings, config, None
        if settings.mode != old_mode:
            self._drop_motion()
        elif self.motion is not None:  # a run in progress keeps going under the new caps
            self.motion.caps, self.motion.acc = self.caps(), self._acc()
        self._update_order()

    def install(self, setup: RobotSetup | None, strict: bool = False) -> None:
        """Switch robots (None: no robot); keep the joints when the joint names match."""
        old = self.setup
        self.setup, self._solvers, self._trajectory = setup, None, None
        if self.motion is not None:
            self.motion = None
            self._end(self._motion_info, "failed", "robot model replaced during the motion", [])
        if self._pending is not None:
            self.stats["dropped"] += 1
            self._pending = None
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
        if self.setup is None:
            return
        self.measured = positions
        self._js_time = self._clock() if positions is not None and self._clock else None
        if positions is not None and self.last_pub is None:  # start where the robot is
            self.q = self.setup.chain.clamp(
                np.array([positions[n] for n in self.setup.chain.joint_names]))

    def current_q(self) -> np.ndarray:
        """Measured joints if known, else the commanded ones."""
        if self.measured is None:
            return self.q
        return np.array([self.measured[n] for n in self.setup.chain.joint_names])

    def submit(self, T_frame, frame_id: str, info: dict, problem: str = "") -> bool:
        """Take a new target; an invalid one is rejected (flagged) at once.

        Args:
            T_frame: ``(4, 4)`` target in ``frame_id``, or None with ``problem``.
            frame_id: the target's frame (see :func:`targets.frame_transform`).
            info: fields for the diagnostics (frame_id, stamp).
            problem: why the pose is invalid, or ``""``.

        Returns:
            True if the target was queued (call :meth:`work`).
        """
        self.stats["received"] += 1
        if self.setup is None or (self.settings.use_joint_states and self.measured is None):
            self._end(info, "rejected", NO_MODEL if self.setup is None else NO_JOINT_STATES, [])
            return False
        if not problem:
            chain = self.setup.chain
            joints = dict(self.measured or {}, **dict(zip(chain.joint_names, self.current_q())))
            try:
                T = frame_transform(self.setup.model, chain.base_link, frame_id, joints) @ T_frame
            except UnknownFrame as exc:
                problem = str(exc)
        if problem:
            self._end(info, "rejected", f"invalid target: {problem}", [])
            return False
        if self._pending is not None:
            self.stats["dropped"] += 1
        self._pending = (T, info)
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

        Returns:
            True if a motion is in progress (call :meth:`tick` every control period).
        """
        if self._pending is None:
            return False
        (T, info), self._pending = self._pending, None
        direct, local = self._get_solvers()
        chain, cfg, v = self.setup.chain, self.config, self.settings
        dq_start = None if self.motion is None else self.motion.dq  # go on at its speed
        self._drop_motion()  # the newest target wins
        if v.use_joint_states and self.measured is not None:  # start where the robot is
            self.q, self.last_pub = self.current_q(), None
        if v.mode == "direct":
            result = direct.solve(T, self.current_q())
            if not result.success:
                self._end(info, "failed", result.reason, [result])
                return False
            if v.command_out_type == "trajectory" or self.caps() is None:
                duration = rest_to_rest_time(self.q, result.q, self._vcaps(), self._period())
                problem = self._publish(result.q, duration=duration)
                self._end(info, "failed" if problem else "solved",
                          f"setpoint failed the checks: {problem}" if problem else result.reason,
                          [result])
                return False
            self.motion = JointRun(self.q, result.q, self.caps(), self._acc(), dq_start)
            self.motion.solves.append(result)
            self._motion_info = info
            return self.tick()
        far = reach_problem(chain, T, cfg.etol)
        if far:
            self._end(info, "failed", far, [])
            return False
        dt = self._period()
        self.motion = ServoRun(chain, local.solve, T, self.q, v.servo_linear_speed * dt,
                               v.servo_angular_speed * dt, self.caps(),
                               cfg.waypoint_tolerance, cfg.position_only,
                               max_overruns=max(0, math.ceil(cfg.timeout / dt) - 1),
                               acc=self._acc(), dq_start=dq_start)
        self._motion_info = info
        return True

    def tick(self) -> bool:
        """One control period: emit the next command. Returns False when no motion is active."""
        run = self.motion
        if run is None:
            return False
        if self._hold_if_stale():
            return True
        step = run.step()
        if step.overrun:
            self.stats["overruns"] += 1
            return True
        problem = "" if step.failed else self._publish(step.q, moving=not step.done)
        if step.failed or problem:
            self.motion = None
            reason = step.reason if step.failed else f"setpoint failed the checks: {problem}"
            self._end(self._motion_info, "failed", reason, run.solves)
        elif step.done:
            self.motion = None
            self._end(self._motion_info, "solved", run.solves[-1].reason, run.solves)
        return self.motion is not None

    def stop(self) -> str:
        """End the motion at once (the last command holds) and drop the pending target.

        Each dropped target is finished with the flag raised and the reason
        ``"stopped"``; the controller stays ready for the next target.

        Returns:
            What was stopped, or ``"nothing to stop"``.
        """
        what = ["the trajectory in progress, holding where it is"] if (
            self._stop_trajectory()) else []
        if self.motion is not None:
            run, self.motion = self.motion, None
            self._end(self._motion_info, "stopped", "stopped", run.solves)
            what.append("the motion in progress")
        if self._pending is not None:
            (_, info), self._pending = self._pending, None
            self._end(info, "stopped", "stopped", [])
            what.append("the pending target")
        return f"stopped {' and '.join(what)}" if what else "nothing to stop"

    def _drop_motion(self) -> None:
        if self.motion is not None:
            self.stats["dropped"] += 1
            self.motion = None

    # ------------------------------------------------------------ outputs
