"""The node's logic against a mock controller, on a simulated clock (no ROS, deterministic).

:class:`ControllerRig` drives an :class:`~blind_search_ik.app.controller.IkController`
and one of the mock controller models of :mod:`blind_search_ik.app.jtc` (JTC with
Jazzy's defaults, or forward_command_controller) the way a ros2_control system
runs them: the controller updates at ``update_rate`` and publishes its state as
the measured joints; the node ticks at ``control_rate``; each command reaches
the controller when it is sent and is picked up at the next update. The
executed motion is the model's, sampled from the state at each pickup, so the
checks here are the controller's view, not the node's.
"""

from __future__ import annotations

import numpy as np

from blind_search_ik.app.controller import IkController
from blind_search_ik.app.jtc import ForwardCommandModel, JointTrajectory, JtcModel, JtcRules
from blind_search_ik.app.jtc_rules import TrajectoryPoint
from blind_search_ik.app.robot_setup import load_robot_setup
from blind_search_ik.app.settings import NodeSettings
from core_helpers import untimed

UPDATE_RATE = 500.0  # [Hz] the mock controller's update rate
GRID = 1e-3  # [s] the executed motion is checked on this grid


class ControllerRig:
    """An IkController commanding a mock controller on a simulated clock.

    Attributes:
        chain: the robot's chain.
        ctl: the controller (the node's logic).
        model: the mock controller (``JtcModel`` or ``ForwardCommandModel``).
        now: the simulated time [s].
        outcomes: ``(ok, reason)`` of every flag, in order.
        commands: every command the node emitted, in order.
    """

    def __init__(self, robot: str = "ur5", kind: str = "trajectory", q0=None,
                 measured: bool = True, tick_jitter: int = 0, **settings):
        setup = load_robot_setup(robot=robot)
        self.chain = chain = setup.chain
        q0 = chain.mid.copy() if q0 is None else np.asarray(q0, float)
        joints = tuple(settings.get("command_joints") or chain.joint_names)
        q0_out = [q0[chain.joint_names.index(n)] for n in joints]
        if kind == "trajectory":
            self.model = JtcModel(JtcRules(joints=joints), q0_out, UPDATE_RATE)
        else:
            self.model = ForwardCommandModel(joints, q0_out)
        self._joints = joints
        self.now, self.measured, self.outcomes, self.commands = 0.0, measured, [], []
        self.logs = []
        settings = dict({"initial_positions": tuple(q0)}, **settings)
        self.ctl = IkController(setup, NodeSettings(command_out_type=kind, **settings),
                                untimed(), self._on_command,
                                lambda ok, rejected, reason, v: self.outcomes.append(
                                    (ok, reason)),
                                lambda level, text: self.logs.append((level, text)),
                                clock=lambda: self.now)
        self.kind, self._ticks, self._k = kind, 0, 0
        self._per_tick = int(round(UPDATE_RATE / self.ctl.settings.control_rate))
        # the node's timer: each period late or early by up to tick_jitter controller updates
        self._jitter, self._rng = tick_jitter, np.random.default_rng(7)
        self._next_tick = self._per_tick
        self.t_start = 0.0
        self._measure()

    def _on_command(self, command) -> None:
        self.commands.append(command)
        if self.kind == "trajectory":
            points = tuple(TrajectoryPoint(p, v, (), (), t) for p, v, t in
                           zip(command.positions, command.velocities, command.times))
            self.model.receive(JointTrajectory(command.names, points), self.now)
        else:
            self.model.receive(list(command.positions), self.now)

    def _measure(self) -> None:
        if not self.measured:
            return
        q, v, _ = self.model.state(self.now)
        self.ctl.set_measured(dict(zip(self._joints, q)), dict(zip(self._joints, v)),
                              stamp=self.now)

    def step(self, tick: bool = True, measure: bool = True) -> None:
        """One controller update (pickup), the measured joints, and every ``control_rate``
        period a node tick."""
        self._k += 1
        self.now = self._k / UPDATE_RATE
        self.model.update(self.now)
        if measure:
            self._measure()
        if tick and self._k >= self._next_tick:
            self.ctl.tick()
            self._next_tick = self._k + self._per_tick + (
                int(self._rng.integers(-self._jitter, self._jitter + 1)) if self._jitter else 0)

    def submit(self, T, stamp=None) -> bool:
        """Send a target now and let the node work on it (as its wake-up would)."""
        info = {"frame_id": ""} if stamp is None else {"frame_id": "", "stamp_s": stamp}
        queued = self.ctl.submit(T, "", info)
        if queued:
            self.ctl.work()
        return queued

    def run_until_idle(self, max_seconds: float = 30.0, settle: float = 0.5) -> None:
        """Step until the node has no motion and the controller has been at rest for
        ``settle`` [s] (bounded by ``max_seconds`` of simulated time)."""
        rest_since = None
        end = self.now + max_seconds
        while self.now < end:
            self.step()
            _, v, _ = self.model.state(self.now)
            if self.ctl.motion is None and not np.any(np.abs(v) > 1e-12):
                rest_since = self.now if rest_since is None else rest_since
                if self.now - rest_since >= settle:
                    return
            else:
                rest_since = None
        raise AssertionError(f"not idle after {max_seconds} s of simulated time")

    def executed(self, t0: float = 0.0, t1: float | None = None):
        """The executed motion on the check grid: ``(t, q, v, a)``."""
        t1 = self.now if t1 is None else t1
        if self.kind == "trajectory":
            return self.model.samples(t0, t1, GRID)
        raise ValueError("position controllers have no spline to sample")

    def caps(self) -> tuple:
        """``(vcaps (n,), accel caps (n,))`` [rad/s, rad/s^2 or m/s, m/s^2]."""
        v = self.ctl.settings
        vcaps = np.asarray(self.chain.velocity, float) * v.velocity_limit_scale
        return vcaps, vcaps / v.acceleration_time

    def excess(self, t0: float = 0.0) -> tuple:
        """``(largest |v| / vcap, largest |a| / accel cap)`` of the executed spline."""
        _, _, v, a = self.executed(t0)
        vcaps, acaps = self.caps()
        return float(np.max(np.abs(v) / vcaps)), float(np.max(np.abs(a) / acaps))

    def q_now(self) -> np.ndarray:
        """The executed joints now, chain order."""
        q = dict(zip(self._joints, self.model.state(self.now)[0]))
        return np.array([q[n] for n in self.chain.joint_names])


__all__ = ["ControllerRig", "UPDATE_RATE", "GRID"]
