"""Models of the two simpler command paths, with no ROS import.

:class:`ForwardCommandModel` is Jazzy's forward_command_controller
(``forward_command_controller/src/forward_controllers_base.cpp``; a
``forward_position_controller`` is one): the subscription callback drops a
message with a non-finite value (WARN) and otherwise stores it; ``update()``
ignores an all-NaN (or empty) command, rejects a size mismatch with ERROR (the
command interfaces keep their values) and else writes each value as the next
position, with no interpolation.

:class:`JointStateModel` takes ``sensor_msgs/JointState``-like setpoints by name
(not a stock controller; what a joint_state-driven simulator would do).

Both run on perfect hardware: the state is the last position written.
"""

from __future__ import annotations

import math

import numpy as np


class _Follower:
    """Positions that jump to each written command; velocity = difference quotient."""

    def __init__(self, joints, q0):
        self.joints = tuple(joints)
        self.q = np.array(q0, dtype=float)
        if self.q.shape != (len(self.joints),):
            raise ValueError(f"q0 has shape {self.q.shape}, expected ({len(self.joints)},)")
        self.v = np.zeros(len(self.joints))
        self._t = None  # [s] when the last position was written
        self.rejections = []

    def _write(self, q: np.ndarray, t: float) -> None:
        if self._t is not None and t > self._t:
            self.v = (q - self.q) / (t - self._t)
        self.q, self._t = q, float(t)

    def state(self, t: float) -> tuple:
        """``(q, v, a)`` each ``(n,)``: the last position, the difference quotient of the
        last two [unit/s], zero acceleration. ``t`` [s] is unused (nothing moves between
        writes)."""
        return self.q.copy(), self.v.copy(), np.zeros(len(self.joints))


class ForwardCommandModel(_Follower):
    """forward_command_controller on perfect hardware.

    Args:
        joints: the controller's ``joints``, ``n`` names: the order of ``data``.
        q0: ``(n,)`` the positions before any command [rad or m].

    Attributes:
        rejections: the ERROR or WARN text of every message that did not move the arm.
        accepted: how many messages were written to the hardware.
    """

    def __init__(self, joints, q0):
        super().__init__(joints, q0)
        self.accepted = 0
        self._command, self._fresh = None, False  # the realtime box, and "not yet used"

    def receive(self, data, t: float) -> str:
        """The subscription callback at ``t`` [s].

        Returns:
            "Non-finite value received. Dropping message" (logged at WARN, throttled)
            for a NaN or inf, else "" (stored; a size mismatch is only found by the
            next :meth:`update`).
        """
        data = tuple(float(v) for v in data)
        if not all(math.isfinite(v) for v in data):
            self.rejections.append("Non-finite value received. Dropping message")
            return self.rejections[-1]
        self._command, self._fresh = data, True
        return ""

    def update(self, t: float) -> str:
        """``ForwardControllersBase::update`` at ``t`` [s]: write the stored command (the
        same one on every update until a new one comes, as the real controller does).

        Returns:
            "" or the ERROR text of a size mismatch (the real controller logs it,
            throttled to 1 s, on every update; ``rejections`` counts it once per
            message).
        """
        data, fresh, self._fresh = self._command, self._fresh, False
        if data is None or all(math.isnan(v) for v in data):  # true for an empty command
            return ""
        if len(data) != len(self.joints):
            error = (f"command size ({len(data)}) does not match number of interfaces "
                     f"({len(self.joints)})")
            if fresh:
                self.rejections.append(error)
            return error
        self.accepted += fresh
        self._write(np.array(data), t)
        return ""


class JointStateModel(_Follower):
    """Position setpoints by name: every controller joint, once, each finite.

    Args:
        joints: ``n`` names.
        q0: ``(n,)`` the positions before any setpoint [rad or m].

    Attributes:
        rejections: why each rejected setpoint was rejected.
        accepted: how many setpoints were taken.
    """

    def __init__(self, joints, q0):
        super().__init__(joints, q0)
        self.accepted = 0

    def _problem(self, names: tuple, positions: tuple) -> str:
        if len(names) != len(positions):
            return f"setpoint has {len(names)} names but {len(positions)} positions"
        unknown = [n for n in names if n not in self.joints]
        if unknown:
            return f"setpoint names unknown joints {unknown}; the joints are {list(self.joints)}"
        if len(set(names)) != len(names):
            return f"setpoint names a joint twice: {list(names)}"
        missing = [n for n in self.joints if n not in names]
        if missing:
            return f"setpoint lacks joints {missing}; every joint of {list(self.joints)} is needed"
        bad = [n for n, v in zip(names, positions) if not math.isfinite(v)]
        return f"setpoint has non-finite positions for {bad}" if bad else ""

    def receive(self, names, positions, t: float) -> str:
        """Take a setpoint at ``t`` [s]: its positions become the state at once.

        Returns:
            "" if taken, else the reason (appended to ``rejections``).
        """
        names, positions = tuple(names), tuple(float(v) for v in positions)
        problem = self._problem(names, positions)
        if problem:
            self.rejections.append(problem)
            return problem
        self.accepted += 1
        self._write(np.array([positions[names.index(j)] for j in self.joints]), t)
        return ""

    def update(self, t: float) -> str:
        """Nothing to do between setpoints (kept for the node's uniform timer)."""
        return ""
