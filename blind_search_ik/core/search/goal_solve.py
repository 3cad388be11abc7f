"""``BlindSearchSolver.solve`` of a goal: the kernels' path where the terms have one,
else the goal search (compiled when every term has a compiled form, else numpy)."""

from __future__ import annotations

import time

import numpy as np

from ..goals import Goal, Term
from ..goals.term import Context
from ..result import CONVERGED, SearchResult
from .goal_toward import fast_nearest, kernel_solver, largest as _largest, report, toward
from .problem import Budget


def is_goal(x) -> bool:
    """Whether ``x`` is a goal, a term or a list of terms (not a bare pose)."""
    return isinstance(x, (Goal, Term)) or (
        isinstance(x, (list, tuple)) and bool(x) and isinstance(x[0], Term))


def bind(solver, goal):
    """``goal`` (or anything ``Goal.of`` takes) bound to ``solver``'s chain and settings."""
    ctx = solver.__dict__.get("_goal_context")
    if ctx is None:  # a solver's settings are fixed once built: one context each
        cfg = solver.config
        ctx = solver._goal_context = Context(solver.chain, cfg.etol, cfg.orientation_tolerance,
                                             solver.length, solver.q_preferred,
                                             solver.joint_scale)
    return Goal.of(goal).bind_in(ctx)


def solve_goal(solver, goal, q_seed=None, extra_seeds=None) -> SearchResult:
    """Solve a goal; see :meth:`BlindSearchSolver.solve`."""
    t0 = time.perf_counter()
    bound = bind(solver, goal)
    classic = bound.classic()
    found = fast_nearest(solver, bound, q_seed) if classic is None and extra_seeds is None \
        else None
    if found is not None:  # the nearest pose and the clamped seed in one compiled call
        near, q0, clamped, seed = found
        return _goal_search(solver, bound, seed, q0, q0, clamped, near, t0)
    seed = solver._mid if q_seed is None else solver._check_q(q_seed, "q_seed")
    if classic is not None:  # the pose kernels, as a bare pose with these settings
        T, changes, q_pref = classic
        result = kernel_solver(solver, changes, q_pref).solve(T, q_seed, extra_seeds)
        _, errors, unmet = report(solver, bound, result.q, solver.chain.clamp(seed))
        reason = result.reason if result.success or not unmet else \
            f"{result.reason}; unmet: {', '.join(unmet)}"
        out = object.__new__(SearchResult)  # dataclasses.replace, without its checks
        out.__dict__.update(result.__dict__, term_errors=errors, reason=reason)
        return out
    q0 = solver.chain.clamp(seed)
    clamped = bool((q0 != seed).any())
    if extra_seeds is not None:
        starts = solver.chain.clamp(np.vstack([q0[None], np.asarray(extra_seeds, float)]))
        starts = starts[np.all(np.isfinite(starts), axis=1)]
        q_start = starts[int(np.argmin(bound.evaluate(starts, q0)[0]))]
    else:
        q_start = q0
    checks = any(t.check_only for t in bound.hard)  # the pose kernels first (clearance)
    near = bound.given() if checks else None  # a tip pose: no link frames needed
    if near is None and (checks or (len(bound.hard) == 1 and
                                    type(bound.hard[0]).nearest_pose is not Term.nearest_pose)):
        near = bound.nearest(solver.chain.fk_links(q_start[None])[0])
    return _goal_search(solver, bound, seed, q0, q_start, clamped, near, t0)


def _goal_search(solver, bound, seed, q0, q_start, clamped, near, t0) -> SearchResult:
    """The pose kernels toward ``near`` (if not None), then the goal search, from
    ``q_start``; ``q0`` is the clamped seed."""
    # the goal search's kernels are compiled or loaded before the budget starts; with a
    # nearest pose, built only if the pose kernels do not meet the goal
    search = searcher(solver, bound) if near is None else None
    budget = Budget(solver.config.max_iterations, solver.config.timeout)
    if near is not None:  # the pose kernels toward the nearest pose that meets the goal
        result = toward(solver, bound, near, q_start, budget, q0, t0, clamped)
        if result.success:
            return result
        q_start, search = np.array(result.q), searcher(solver, bound)
    q, restarts = search.run(q_start, q0, budget)
    q = solver.chain.clamp(solver._nearest_turn(q, seed))
    ok, errors, unmet = report(solver, bound, q, q0)
    reason = CONVERGED if ok else \
        f"{solver._failure_reason(q, budget)}; unmet: {', '.join(unmet)}"
    p_err, o_err = _largest(bound, errors)
    q.setflags(write=False)
    return SearchResult(q, ok, p_err, o_err, budget.used, reason, time.perf_counter() - t0,
                        restarts, clamped, errors)


def searcher(solver, bound):
    """The compiled goal search when numba is on and every term has a compiled form,
    else the numpy one."""
    from .goal_search import GoalSearch
    if solver.backend.kernels is not None:
        from .goal_compiled import compiled_terms  # needs numba
        from .goal_polish_compiled import preload
        preload(solver)
        forms = compiled_terms(bound)
        if forms is not None:
            from .goal_polish_compiled import PolishedGoalSearch
            return PolishedGoalSearch(solver, bound, forms)
    return GoalSearch(solver, bound)


def solve_goal_batch(solver, goals, seeds=None):
    """``solve(goals[i], seeds[i])`` for every ``i``, as a :class:`~.batch.BatchResult`."""
    from .batch import _Rows
    k, n = len(goals), solver.chain.n
    S = None if seeds is None else np.broadcast_to(np.asarray(seeds, dtype=float), (k, n))
    rows = _Rows(k, n)
    for i, goal in enumerate(goals):
        rows.put(i, solve_goal(solver, goal, None if S is None else S[i]))
    return rows.result()
