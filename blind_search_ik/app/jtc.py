"""A model of Jazzy's joint_trajectory_controller (JTC) on perfect hardware, with no ROS.

:class:`JtcModel` accepts what ``validate_trajectory_msg`` accepts (see
:mod:`.jtc_rules`) and executes it as ``JointTrajectoryController::update``
does with the defaults (closed loop, ``interpolate_from_desired_state: false``,
``interpolation_method: splines``, ``cmd_timeout: 0``, speed scaling 1):

* ``topic_callback`` validates a message and writes it to a realtime buffer
  (:meth:`JtcModel.receive`): a newer message replaces a pending one;
* the next ``update()`` (:meth:`JtcModel.update`) picks the newest up, fills a
  partial goal with the current position command, sorts it to the controller's
  joint order, reads the state (the state before the message) and samples;
* the command JTC writes at an update is the sample one period ahead, so a
  hardware that follows perfectly measures the desired state at every update:
  here the measured state at any time ``t`` is the sample at ``t``
  (:meth:`JtcModel.state`).

The pieces are re-exported here: the message types, :class:`JtcRules`,
:func:`validate_trajectory`, and the two simpler command models of
:mod:`.command_models`.
"""

from __future__ import annotations

import bisect

import numpy as np

from .command_models import ForwardCommandModel, JointStateModel
from .jtc_rules import (JointTrajectory, JtcRules, TrajectoryPoint, fill_partial_goal,
                        sort_to_local_joint_order, validate_trajectory)
from .jtc_spline import ActiveTrajectory

__all__ = ["ForwardCommandModel", "JointStateModel", "JointTrajectory", "JtcModel", "JtcRules",
           "TrajectoryPoint", "validate_trajectory"]

HISTORY = 10000  # picked-up trajectories kept for sampling the past


class JtcModel:
    """JTC with default parameters on hardware that follows its command exactly.

    Args:
        rules: the controller's acceptance parameters (``rules.joints``: ``n`` names).
        q0: ``(n,)`` the positions at activation [rad or m]; held at rest until a
            message is picked up (JTC's hold-position goal).
        update_rate: the controller manager's rate [Hz].
        has_velocity_state: the hardware has velocity state interfaces; if not,
            the state before a message has no velocities (zeros where the first
            point has velocities, as ``set_point_before_trajectory_msg`` does).
        has_acceleration_state: likewise for accelerations (JTC reads them only
            together with velocities).
        angle_wraparound: ``(n,)`` True for continuous joints, or None.

    Attributes:
        rejections: the error text of every rejected message, in order.
        accepted: how many messages were accepted.
        received: ``(t [s], message)`` of every accepted message.
        pickups: ``(t [s], message after fill and sort)`` of every pickup.
    """

    def __init__(self, rules: JtcRules, q0, update_rate: float = 100.0,
                 has_velocity_state: bool = True, has_acceleration_state: bool = False,
                 angle_wraparound=None):
        self.rules, self.period = rules, 1.0 / float(update_rate)
        self.q0 = np.array(q0, dtype=float)
        if self.q0.shape != (len(rules.joints),):
            raise ValueError(f"q0 has shape {self.q0.shape}, expected ({len(rules.joints)},) "
                             f"for joints {list(rules.joints)}")
        self.has_velocity_state = bool(has_velocity_state)
        self.has_acceleration_state = bool(has_acceleration_state)
        self.wrap = None if angle_wraparound is None else tuple(map(bool, angle_wraparound))
        self.rejections, self.accepted, self.received, self.pickups = [], 0, [], []
        self._pending = None
        self._buffer = np.zeros(len(rules.joints))  # sort_to_local_joint_order's static output
        self._active, self._starts = [], []  # ActiveTrajectory, and its pickup time, in order

    def receive(self, traj: JointTrajectory, t: float) -> str:
        """``topic_callback`` at time ``t`` [s]: validate, then replace the pending message.

        Returns:
            "" if accepted, else JTC's error text (also appended to ``rejections``).
        """
        error = validate_trajectory(self.rules, traj, t)
        if error:
            self.rejections.append(error)
            return error
        self.accepted += 1
        self.received.append((float(t), traj))
        self._pending = traj
        return ""

    def update(self, t: float) -> None:
        """One controller update at ``t`` [s]: pick up the pending message, if any."""
        if self._pending is None:
            return
        q, v, a = self.state(t)
        joints = self.rules.joints
        msg = fill_partial_goal(self._pending, joints, q)  # the position command = q
        msg = sort_to_local_joint_order(msg, joints, self._buffer)
        self._pending = None
        before = TrajectoryPoint(q, v if self.has_velocity_state else (),
                                 a if self.has_velocity_state and self.has_acceleration_state
                                 else ())
        if self._starts and t < self._starts[-1]:
            raise ValueError(f"update at {t} s is before the last pickup at {self._starts[-1]} s")
        self._active.append(ActiveTrajectory(msg, float(t), before, self.wrap))
        self._starts.append(float(t))
        self.pickups.append((float(t), msg))
        if len(self._starts) > HISTORY:
            del self._active[0], self._starts[0]

    @property
    def pending(self) -> JointTrajectory | None:
        """The accepted message the next update picks up, or None."""
        return self._pending

    def state(self, t: float) -> tuple:
        """The measured (= desired) state at ``t`` [s].

        Returns:
            ``(q, v, a)``, each ``(n,)`` [rad, rad/s, rad/s^2 or m, m/s, m/s^2]: the
            trajectory picked up last at or before ``t`` sampled at ``t``, or ``q0``
            at rest before any pickup.
        """
        k = bisect.bisect_right(self._starts, float(t)) - 1
        if k < 0:
            n = len(self.q0)
            return self.q0.copy(), np.zeros(n), np.zeros(n)
        return self._active[k].sample(float(t))

    def samples(self, t0: float, t1: float, dt: float) -> tuple:
        """The executed motion on a grid from ``t0`` to ``t1`` [s] in steps of ``dt`` [s].

        Returns:
            ``(t (m,), q (m, n), v (m, n), a (m, n))``; ``t1`` is included when the
            grid reaches it.
        """
        t = t0 + dt * np.arange(int(np.floor((t1 - t0) / dt + 1e-9)) + 1)
        rows = [self.state(ti) for ti in t]
        return (t, np.array([r[0] for r in rows]), np.array([r[1] for r in rows]),
                np.array([r[2] for r in rows]))
