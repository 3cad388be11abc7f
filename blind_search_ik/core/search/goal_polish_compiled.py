"""The Newton polish of :mod:`.goal_polish` compiled (numba), and the goal search that
uses it (:class:`PolishedGoalSearch`)."""

from __future__ import annotations

import numpy as np
from numba import njit

from . import goal_compiled, goal_polish
from .goal_compiled import CompiledGoalSearch, _met, scratch, total
from .problem import Budget


def preload(solver) -> None:
    """``goal_compiled.preload``, and :func:`polish` compiled or loaded, once per process
    (outside any budget)."""
    goal_compiled.preload(solver)
    if not PolishedGoalSearch._loaded:
        from ..goals import Goal, build_term
        ch = solver.chain
        bound = Goal([build_term("position", point=ch.fk(ch.mid)[:3, 3])]).bind(
            ch, 1e-5, 1e-4, solver.length, solver.q_preferred, solver.joint_scale)
        PolishedGoalSearch(solver, bound, goal_compiled.compiled_terms(bound))


class PolishedGoalSearch(CompiledGoalSearch):
    """:class:`~.goal_compiled.CompiledGoalSearch` with :meth:`polish` in one compiled call
    (:func:`polish`)."""

    _loaded = False

    def __init__(self, solver, goal, forms):
        super().__init__(solver, goal, forms)
        if not PolishedGoalSearch._loaded:  # compile or load, outside a budget
            self.polish(solver.chain.mid, solver.chain.mid, Budget(0, np.inf))
            PolishedGoalSearch._loaded = True

    def polish(self, q, seed, budget):
        """:meth:`GoalSearch.polish` in one compiled call: ``(q, hard cost, hard errors)``."""
        h = goal_polish.H_STEP * np.asarray(self.solver.joint_scale, dtype=float)
        q, cost, E, used = polish(
            *self.forms, np.ascontiguousarray(self.tol, dtype=float),
            np.ascontiguousarray(self.scales, dtype=float), *self.chain_args, *self.limits[:2],
            h, np.array(q, dtype=float), np.array(seed, dtype=float),
            int(min(goal_polish.MAX_ITERATIONS, budget.left)))
        budget.left -= used
        budget.used += used
        return q, cost, E


_lm_step = njit(cache=True, nogil=True)(goal_polish.lm_step)


@njit(cache=True, nogil=True)
def polish(fns, params, poffs, eoffs, hard, tol, scales, G, ew, src, link_el, link_off,
           needed, lo, hi, h, q, seed, max_it):
    """:func:`~.goal_polish.polish_numpy` in one compiled call; returns ``(q, hard cost,
    hard errors, iterations)``."""
    chain = (G, ew, src, link_el, link_off, needed)
    n, P = q.shape[0], tol.shape[0]
    C, M, T, E, E_try = scratch(G, link_el, P)
    q = q.copy()
    cost = total(fns, params, poffs, eoffs, hard, chain, q, seed, False, C, M, T, E)
    fp, fm, fpp, d, x = np.empty(n), np.empty(n), np.zeros((n, n)), np.empty(n), np.empty(n)
    mu, used = goal_polish.MU0, 0
    for _ in range(max_it):
        if _met(E, tol, 1.0):
            break
        used += 1
        for j in range(n):
            x[:] = q
            x[j] = q[j] + h[j]
            fp[j] = total(fns, params, poffs, eoffs, hard, chain, x, seed, False, C, M, T, E_try)
            x[j] = q[j] - h[j]
            fm[j] = total(fns, params, poffs, eoffs, hard, chain, x, seed, False, C, M, T, E_try)
        for i in range(n):
            for j in range(i + 1, n):
                x[:] = q
                x[i] += h[i]
                x[j] += h[j]
                fpp[i, j] = total(fns, params, poffs, eoffs, hard, chain, x, seed, False, C, M,
                                  T, E_try)
        before = cost
        for _t in range(goal_polish.TRIES):
            if _lm_step(cost, fp, fm, fpp, h, mu, d):
                for j in range(n):
                    x[j] = min(max(q[j] + d[j], lo[j]), hi[j])
                c = total(fns, params, poffs, eoffs, hard, chain, x, seed, False, C, M, T, E_try)
                if c < cost:
                    q[:] = x
                    cost = c
                    E[:] = E_try
                    mu = max(mu / 10.0, 1e-9)
                    break
            mu *= 10.0
        if not cost < (1.0 - goal_polish.PROGRESS) * before:
            break
    return q, cost, E, used
