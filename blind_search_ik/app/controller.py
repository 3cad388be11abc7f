"""The node's logic with no ROS import: targets, solves, servo runs, checked setpoints.

:class:`IkController` owns the robot, the joints and the target in progress.
The node feeds it (robot setups, measured joints, targets, timer ticks) and
gives it two sinks: ``emit_setpoint(names, q)`` and ``emit_outcome(ok,
rejected, reason, values)``. Every setpoint is checked right before it goes to
the sink (:func:`motion.setpoint_problem`); one that fails is not emitted.
"""

from __future__ import annotations

from typing import Callable

import numpy as np

from ..core.checks import reach_problem
from ..core.config import SearchConfig
from ..core.search import BlindSearchSolver, Tracker
from .motion import ServoRun, outcome_values, setpoint_problem, step_caps
from .robot_setup import RobotSetup, initial_joints
from .settings import NodeSettings
from .targets import UnknownFrame, frame_transform


class IkController:
    """Newest-target-wins IK for one chain, in ``direct`` or ``servo`` mode.

    Attributes:
        setup: the current robot (model, chain, label).
        q: ``(n,)`` current commanded joints: the last setpoint, or before
            the first one ``initial_positions`` / mid-limits / measured joints.
        stats: counters ``received, solved, failed, rejected, dropped``.
    """

    def __init__(self, setup: RobotSetup, settings: NodeSettings, config: SearchConfig,
                 emit_setpoint: Callable, emit_outcome: Callable, log: Callable):
        """Start on a robot.

        Args:
            setup: the robot.
            settings: the node's own settings (mode, control rate, caps, ...).
            config: the search configuration.
            emit_setpoint: ``emit_setpoint(joint_names, q)`` publishes a setpoint.
            emit_outcome: ``emit_outcome(ok, rejected, reason, values)`` publishes
                the error flag and diagnostics of a finished target.
            log: ``log(level, text)`` with level ``"info"``, ``"warning"`` or ``"error"``.

        Raises:
            ValueError: if ``initial_positions`` do not fit the chain.
        """
        self.settings, self.config = settings, config
        self._emit_setpoint, self._emit_outcome, self._log = emit_setpoint, emit_outcome, log
        self.stats = dict.fromkeys(("received", "solved", "failed", "rejected", "dropped"), 0)
        self.setup = self.q = self.last_pub = self.measured = None
        self.servo = self._servo_info = self._pending = self._solvers = None
        self.install(setup, strict=True)

    # ------------------------------------------------------------ inputs
    def configure(self, settings: NodeSettings, config: SearchConfig) -> None:
        """New settings; the solvers are rebuilt before the next solve."""
        self.settings, self.config, self._solvers = settings, config, None
        if settings.mode != "servo":
            self._drop_servo()
        elif self.servo is not None:  # a run in progress keeps going under the new caps
            self.servo.caps = self.caps()

    def install(self, setup: RobotSetup, strict: bool = False) -> None:
        """Switch robots; keep the joints when the chain has the same joint names."""
        old, chain = self.setup, setup.chain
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
            self.servo = None
            self._end(self._servo_info, False, "robot model replaced during the motion", [])
        if self._pending is not None:
            self.stats["dropped"] += 1
            self._pending = None
        self._log("info", f"robot {setup.label} from {setup.source}: joints "
                          f"{', '.join(chain.joint_names)}")

    def set_measured(self, positions: dict | None) -> None:
        """Measured joints by name (None to forget them); they seed solves and frames."""
        self.measured = positions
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
        if not problem:
            chain = self.setup.chain
            joints = dict(self.measured or {}, **dict(zip(chain.joint_names, self.current_q())))
            try:
                T = frame_transform(self.setup.model, chain.base_link, frame_id, joints) @ T_frame
            except UnknownFrame as exc:
                problem = str(exc)
        if problem:
            self.stats["rejected"] += 1
            self._end(info, False, f"invalid target: {problem}", [], rejected=True)
            return False
        if self._pending is not None:
            self.stats["dropped"] += 1
        self._pending = (T, info)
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

        Returns:
            True if a servo run started (call :meth:`tick` every control period).
        """
        if self._pending is None:
            return False
        (T, info), self._pending = self._pending, None
        direct, local = self._get_solvers()
        chain, cfg, v = self.setup.chain, self.config, self.settings
        if v.mode == "direct":
            result = direct.solve(T, self.current_q())
            ok = result.success and self._publish(result.q, servo=False)
            reason = result.reason if ok or not result.success else "setpoint failed the checks"
            self._end(info, ok, reason, [result])
            return False
        self._drop_servo()
        far = reach_problem(chain, T, cfg.etol)
        if far:
            self._end(info, False, far, [])
            return False
        dt = 1.0 / v.control_rate
        self.servo = ServoRun(chain, local.solve, T, self.q, v.servo_linear_speed * dt,
                              v.servo_angular_speed * dt, self.caps(),
                              cfg.waypoint_tolerance, cfg.position_only)
        self._servo_info = info
        return True

    def tick(self) -> bool:
        """One servo period: emit the next setpoint. Returns False when no run is active."""
        run = self.servo
        if run is None:
            return False
        step = run.step()
        if step.failed or not self._publish(step.q, servo=True):
            self.servo = None
            reason = step.reason if step.failed else "setpoint failed the checks"
            self._end(self._servo_info, False, reason, run.solves)
        elif step.done:
            self.servo = None
            self._end(self._servo_info, True, run.solves[-1].reason, run.solves)
        return self.servo is not None

    def caps(self):
        """``(n,)`` largest joint change per servo setpoint [rad or m], or None (off)."""
        return step_caps(self.setup.chain, 1.0 / self.settings.control_rate,
                         self.settings.velocity_limit_scale)

    def _drop_servo(self) -> None:
        if self.servo is not None:
            self.stats["dropped"] += 1
            self.servo = None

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

    def _end(self, info: dict, ok: bool, reason: str, solves: list,
             rejected: bool = False) -> None:
        if not rejected:
            self.stats["solved" if ok else "failed"] += 1
        values = outcome_values(ok, rejected, reason, dict(info, mode=self.settings.mode),
                                solves, self.stats)
        self._emit_outcome(ok, rejected, reason, values)
