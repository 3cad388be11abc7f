"""One solve's target, error function and budget (internal to the search)."""

from __future__ import annotations

import time

import numpy as np

TIME_SPENT, ITERATIONS_SPENT = "time budget spent", "iteration budget spent"


class Budget:
    """Iteration and time budget of one solve.

    Args:
        max_iterations: iterations allowed, over every increment and restart.
        timeout: wall-clock time allowed [s], from now.
    """

    def __init__(self, max_iterations: int, timeout: float):
        self.left = int(max_iterations)
        self.deadline = time.perf_counter() + timeout
        self.used = 0

    def spent(self) -> str:
        """Which budget is spent (``TIME_SPENT`` or ``ITERATIONS_SPENT``), or ``""``."""
        if time.perf_counter() > self.deadline:
            return TIME_SPENT
        return ITERATIONS_SPENT if self.left <= 0 else ""

    def spend(self) -> bool:
        """Take one iteration; False (and nothing taken) when the budget is spent."""
        if self.spent():
            return False
        self.left -= 1
        self.used += 1
        return True


class Problem:
    """One target: the weighted total error plus optional posture terms.

    Args:
        backend: the solver's kernel backend (:mod:`.backend`).
        T_target: ``(4, 4)`` the target in the base frame.
        w_pos: weight of ``|e|^2`` (``|e|`` with ``paper``) [1/m^2] or [1/m].
        w_ang: weight of ``e_ax + e_ay`` (0: position only).
        paper: use the paper's eq 16 (``w_pos |e|``).
        regs: ``(weight, q_ref (n,))`` pairs: terms ``weight * sum(((q - q_ref) /
            joint_scale)^2)`` (posture, displacement).
        joint_scale: ``(n,)`` scale of each joint in ``regs`` (1 rad, or a length [m]).
    """

    def __init__(self, backend, T_target, w_pos: float, w_ang: float, paper: bool,
                 regs=(), joint_scale=None):
        self.backend = backend
        self.w_pos, self.w_ang, self.paper = float(w_pos), float(w_ang), bool(paper)
        self.regs, self.joint_scale = list(regs), joint_scale
        self.reg = self._reg_joint if self.regs else None
        self.T = T_target

    def pose_only(self) -> "Problem":
        """A copy of this problem without the posture and displacement terms."""
        other = Problem(self.backend, self._T, self.w_pos, self.w_ang, self.paper)
        other._measured = dict(self._measured)
        return other

    def _reg_joint(self, v: int, values: np.ndarray) -> np.ndarray:
        scale = self.joint_scale[v]
        return sum(w * ((values - ref[v]) / scale) ** 2 for w, ref in self.regs)

    def evaluate(self, qs: np.ndarray):
        """Total errors of a batch, and the tip poses FK gave on the way.

        Args:
            qs: ``(B, n)`` joint values.

        Returns:
            ``(errors (B,), T_base_tip (B, 4, 4))``: ``e_total`` plus posture terms.
        """
        T, total = self.backend.evaluate(qs, self._T, self.w_pos, self.w_ang, self.paper)
        for w, ref in self.regs:
            total = total + w * (((qs - ref) / self.joint_scale) ** 2).sum(1)
        return total, T

    @property
    def T(self) -> np.ndarray:
        """``(4, 4)`` the current target (a waypoint while approaching a far target)."""
        return self._T

    @T.setter
    def T(self, value: np.ndarray) -> None:
        self._T, self._measured = value, {}

    def measure(self, q: np.ndarray, T_tip: np.ndarray | None = None):
        """``(n,)`` -> (position error [m], orientation error [rad]) at ``q``, cached.

        ``T_tip`` is FK of ``q`` when the caller has it (from :meth:`evaluate`).
        """
        key = q.tobytes()
        if key not in self._measured:
            if len(self._measured) > 64:
                self._measured.clear()
            self._measured[key] = self.backend.pose_errors(q, self._T, T_tip)
        return self._measured[key]
