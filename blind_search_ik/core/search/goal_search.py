"""Algorithm 1 over a goal's summed terms: the numpy reference of a goal solve.

The search knows no kind of term: it minimises ``BoundGoal.evaluate``'s total cost
and stops when every hard part is within its tolerance. Per iteration it tries the
3^b - 1 combinations of ``+step / -step / 0`` of each block of joints (clamped to
the limits, blocks in turn), then the pattern moves along the last accepted points;
it shrinks the step when nothing improves and regrows it after a success; a
descent ends at the tolerances, ``cmax``, a stall or the budget, and restarts
from random seeds within the limits follow while the budget lasts.
"""

from __future__ import annotations

import functools
import itertools
import math

import numpy as np

from .far import RESUME_BAND
from .problem import Budget

# The solver's stall rule: a descent whose cost fell by less than STALL_PROGRESS (a
# fraction) over its last STALL_WINDOW iterations sits in a local minimum.
STALL_WINDOW, STALL_PROGRESS = 20, 1e-3


@functools.lru_cache(maxsize=None)
def combinations(b: int) -> np.ndarray:
    """``(3^b - 1, b)`` every ``{-1, 0, +1}`` row but the zero one."""
    rows = np.array(list(itertools.product((0.0, 1.0, -1.0), repeat=b)))[1:]
    rows.setflags(write=False)
    return rows


def blocks(n: int, size: int) -> list:
    """Joint index blocks of at most ``size`` joints, base to tip."""
    return [np.arange(a, min(a + size, n)) for a in range(0, n, size)]


class GoalSearch:
    """One goal bound to one solver: descents and restarts over ``BoundGoal.evaluate``.

    Args:
        solver: the :class:`~.solver.BlindSearchSolver` (its chain, settings, step
            rule's scales, pattern moves and restart box).
        goal: the :class:`~blind_search_ik.core.goals.BoundGoal`.
    """

    def __init__(self, solver, goal):
        self.solver, self.goal, self.cfg = solver, goal, solver.config
        self.blocks = blocks(solver.chain.n, self.cfg.block_size)
        self.combos = {len(b): combinations(len(b)) for b in self.blocks}
        self.tol, self.scales = goal.tolerances, goal.scales
        self.sliding = solver.chain.is_sliding

    def met(self, E: np.ndarray) -> bool:
        return bool(np.all(E <= self.tol))

    def hard_cost(self, E: np.ndarray) -> float:
        return float(np.square(E / self.scales).sum())

    def step(self, E: np.ndarray) -> np.ndarray:
        """Per-joint step from the hard errors (the solver's 'auto' rule)."""
        cfg, L = self.cfg, self.solver.length
        delta = cfg.step_gain * math.sqrt(self.hard_cost(E)) if len(E) else cfg.rotary_step
        return np.where(self.sliding, min(delta * L, cfg.sliding_step),
                        min(delta, cfg.rotary_step))

    def descend(self, q, seed, budget: Budget, soft: bool = True):
        """One descent from ``q`` (without the soft terms if not ``soft``).

        Returns:
            ``(q, cost, hard errors (P,))``.
        """
        cfg, clamp = self.cfg, self.solver.chain.clamp
        evaluate = self.goal.evaluate if soft else self.goal.evaluate_hard
        cost, E, _ = evaluate(q[None], seed)
        cost, E = cost[0], E[0]
        scale, history, cost_at = 1.0, [q], [cost]
        for c in range(cfg.cmax):
            if self.met(E):
                break
            if c >= STALL_WINDOW and cost > (1.0 - STALL_PROGRESS) * cost_at[c - STALL_WINDOW] \
                    and not np.all(E <= RESUME_BAND * self.tol):
                break  # stalled far from the tolerances: a local minimum
            step = self.step(E) * scale
            if step.max() < 1e-14 or not budget.spend():
                break
            q_try, c_try = q, cost
            for b in self.blocks:  # each block from the previous block's winner
                cand = np.repeat(q_try[None], len(self.combos[len(b)]), 0)
                cand[:, b] += self.combos[len(b)] * step[b]
                errs = evaluate(clamp(cand), seed)[0]
                k = int(np.argmin(errs))
                if errs[k] < c_try:
                    q_try, c_try = clamp(cand[k]), errs[k]
            cand = self.solver._pattern_moves(q_try, history, step) if cfg.pattern_moves \
                else q_try[None]
            errs, Es, _ = evaluate(cand, seed)
            k = int(np.argmin(errs))
            if errs[k] < cost:
                q, cost, E = cand[k], errs[k], Es[k]
                history.append(q)
                scale = min(1.0, scale / cfg.step_reduction)
            else:
                scale *= cfg.step_reduction
            cost_at.append(cost)
        return q, cost, E

    def polish(self, q, seed, budget: Budget):
        """:func:`~.goal_polish.polish_numpy` from ``q``: ``(q, hard cost, hard errors)``."""
        from .goal_polish import polish_numpy
        return polish_numpy(self, q, seed, budget)

    def run(self, q_start, q0, budget: Budget):
        """Descents from ``q_start``, then from random seeds, until met or the budget is
        spent; ``q0`` is the (clamped) seed the displacement term pulls toward.

        Returns:
            ``(q, restarts used)``: the best point found (met first, then lowest hard
            cost, then lowest total cost).
        """
        best, restarts, rng = None, 0, None
        q = q_start
        for attempt in range(self.cfg.restarts + 1):
            if attempt:
                if budget.spent():
                    break
                rng = rng or np.random.default_rng(self.cfg.random_seed)
                q, restarts = rng.uniform(*self.solver._restart_box), attempt
            q, cost, E = self.descend(q, q0, budget)
            if not self.met(E) and self.goal.soft and not budget.spent():
                q, cost, E = self.descend(q, q0, budget, soft=False)  # soft terms held it
            if not self.met(E) and not budget.spent():
                q, cost, E = self.polish(q, q0, budget)  # the hard terms, by Newton steps
            key = (not self.met(E), self.hard_cost(E), cost)
            if best is None or key < best[0]:
                best = (key, q)
            if self.met(E):
                break
        return best[1], restarts
