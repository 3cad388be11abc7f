"""One solve's target, error function and budget (internal to the search)."""

from __future__ import annotations

from typing import TYPE_CHECKING

import math
import time

import numpy as np

from .config import SearchConfig, compiled_kernels

if TYPE_CHECKING:
    from .search import BlindSearchSolver


class Budget:
    """Iteration and time budget of one solve."""

    def __init__(self, config: SearchConfig):
        self.left = config.max_iterations
        self.deadline = time.perf_counter() + config.timeout
        self.used = 0

    def spend(self) -> bool:
        if self.left <= 0 or time.perf_counter() > self.deadline:
            return False
        self.left -= 1
        self.used += 1
        return True


class Problem:
    """One target: the weighted total error plus optional posture terms."""

    def __init__(self, solver: "BlindSearchSolver", T_target, q_seed):
        cfg, L = solver.config, solver.length
        self.solver, self.T, self.q_seed = solver, T_target, q_seed
        self._measured = {}
        paper = cfg.metric == "paper"
        self.paper = paper
        self.w_pos = cfg.Kp if paper else cfg.Kp / L ** 2
        self.w_ang = 0.0 if cfg.position_only else cfg.Ka
        self.regs = [(w, ref) for w, ref in ((cfg.posture_weight, solver.q_preferred),
                                             (cfg.displacement_weight, q_seed)) if w > 0]
        self.reg = self._reg_joint if self.regs else None
        self._fast = compiled_kernels(cfg.kernel)
        if self._fast is not None:
            self._fast_args = self._fast.chain_arrays(solver.chain)

    def pose_only(self) -> "Problem":
        """A copy of this problem without the posture and displacement terms."""
        other = object.__new__(Problem)
        other.__dict__.update(self.__dict__)
        other.regs, other.reg, other._measured = [], None, dict(self._measured)
        return other

    def _reg_joint(self, v: int, values: np.ndarray) -> np.ndarray:
        scale = self.solver.joint_scale[v]
        return sum(w * ((values - ref[v]) / scale) ** 2 for w, ref in self.regs)

    def evaluate(self, qs: np.ndarray) -> np.ndarray:
        """``(B, n)`` joint values -> ``(B,)`` total errors (``e_total`` plus posture terms)."""
        if self._fast is not None:
            fk = self._fast
            self.last_T, total = fk.evaluate(*self._fast_args, fk.c64(qs), fk.c64(self._T),
                                             float(self.w_pos), float(self.w_ang), self.paper)
            return self._add_regs(qs, total)
        T = self.last_T = self.solver.chain.fk_batch(qs)
        d = T[:, :3, 3] - self._T[:3, 3]
        d2 = np.einsum("bi,bi->b", d, d)
        total = self.w_pos * (np.sqrt(d2) if self.paper else d2)
        if self.w_ang:  # e_ax + e_ay = 2 - x_E . x_T - y_E . y_T
            total += self.w_ang * (2.0 - np.einsum("bij,ij->b", T[:, :3, :2], self._T[:3, :2]))
        return self._add_regs(qs, total)

    def _add_regs(self, qs: np.ndarray, total: np.ndarray) -> np.ndarray:
        for w, ref in self.regs:
            total = total + w * (((qs - ref) / self.solver.joint_scale) ** 2).sum(1)
        return total

    @property
    def T(self) -> np.ndarray:
        """``(4, 4)`` the current target (a waypoint while approaching a far target)."""
        return self._T

    @T.setter
    def T(self, value: np.ndarray) -> None:
        self._T, self._measured = value, {}

    def measure(self, q: np.ndarray, T_tip: np.ndarray | None = None):
        """``(n,)`` -> (position error [m], orientation error [rad]) at ``q``, cached.

        ``T_tip`` is FK of ``q`` when the caller has it (``last_T`` of evaluate).
        """
        key = q.tobytes()
        if key not in self._measured:
            if len(self._measured) > 64:
                self._measured.clear()
            self._measured[key] = self._pose_errors(q, T_tip)
        return self._measured[key]

    def _pose_errors(self, q: np.ndarray, T_tip: np.ndarray | None):
        fk = self._fast
        if fk is not None:
            T = fk.fk_batch(*self._fast_args, fk.c64(q[None]))[0] if T_tip is None \
                else fk.c64(T_tip)
            return fk.pose_errors(T, fk.c64(self._T))
        T = self.solver.chain.fk(q) if T_tip is None else T_tip
        p_err = float(np.linalg.norm(T[:3, 3] - self._T[:3, 3]))
        M = T[:3, :3].T @ self._T[:3, :3]
        vee = math.hypot(M[2, 1] - M[1, 2], M[0, 2] - M[2, 0], M[1, 0] - M[0, 1])
        return p_err, math.atan2(0.5 * vee, 0.5 * (M[0, 0] + M[1, 1] + M[2, 2] - 1.0))
