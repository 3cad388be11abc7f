"""``BlindSearchSolver.solve`` of a goal: the kernels' path where the terms have one,
else the goal search (compiled when every term has a compiled form, else numpy)."""

from __future__ import annotations

import dataclasses
import math
import time

import numpy as np

from ..goals import Goal, Term
from ..result import CONVERGED, SearchResult
from .problem import Budget


def is_goal(x) -> bool:
    """Whether ``x`` is a goal, a term or a list of terms (not a bare pose)."""
    return isinstance(x, (Goal, Term)) or (
        isinstance(x, (list, tuple)) and bool(x) and isinstance(x[0], Term))


def bind(solver, goal):
    """``goal`` (or anything ``Goal.of`` takes) bound to ``solver``'s chain and settings."""
    cfg = solver.config
    return Goal.of(goal).bind(solver.chain, cfg.etol, cfg.orientation_tolerance, solver.length,
                              solver.q_preferred, solver.joint_scale)


def solve_goal(solver, goal, q_seed=None, extra_seeds=None) -> SearchResult:
    """Solve a goal; see :meth:`BlindSearchSolver.solve`."""
    t0 = time.perf_counter()
    bound = bind(solver, goal)
    seed = solver._mid if q_seed is None else solver._check_q(q_seed, "q_seed")
    classic = bound.classic()
    if classic is not None:  # the pose kernels, as a bare pose with these settings
        T, changes, q_pref = classic
        result = kernel_solver(solver, changes, q_pref).solve(T, q_seed, extra_seeds)
        _, errors, unmet = bound.report(result.q, solver.chain.clamp(seed))
        reason = result.reason if result.success or not unmet else \
            f"{result.reason}; unmet: {', '.join(unmet)}"
        return dataclasses.replace(result, term_errors=errors, reason=reason)
    q0 = solver.chain.clamp(seed)
    clamped = bool((q0 != seed).any())
    if extra_seeds is not None:
        starts = solver.chain.clamp(np.vstack([q0[None], np.asarray(extra_seeds, float)]))
        starts = starts[np.all(np.isfinite(starts), axis=1)]
        q_start = starts[int(np.argmin(bound.evaluate(starts, q0)[0]))]
    else:
        q_start = q0
    near = bound.nearest(solver.chain.fk_links(q_start[None])[0])
    # the goal search's kernels are compiled or loaded before the budget starts; with a
    # nearest pose, built only if the pose kernels do not meet the goal
    search = searcher(solver, bound) if near is None else None
    budget = Budget(solver.config.max_iterations, solver.config.timeout)
    if near is not None:  # the pose kernels toward the nearest pose that meets the goal
        result = _toward(solver, bound, near, q_start, budget, q0, t0, clamped)
        if result.success:
            return result
        retried = _retry(solver, bound, near, q0, budget, t0, clamped)
        if retried is not None:
            return retried
        q_start, search = np.array(result.q), searcher(solver, bound)
    q, restarts = search.run(q_start, q0, budget)
    q = solver.chain.clamp(solver._nearest_turn(q, seed))
    ok, errors, unmet = bound.report(q, q0)
    reason = CONVERGED if ok else \
        f"{solver._failure_reason(q, budget)}; unmet: {', '.join(unmet)}"
    p_err, o_err = _largest(bound, errors)
    q.setflags(write=False)
    return SearchResult(q, ok, p_err, o_err, budget.used, reason, time.perf_counter() - t0,
                        restarts, clamped, errors)


def _toward(solver, bound, near, q_start, budget: Budget, q0, t0, clamped) -> SearchResult:
    """Solve toward ``bound.nearest``'s pose with half the budget; success by the goal's
    own test."""
    T, changes, q_pref = near
    cfg = solver.config
    if solver.backend.kernels is not None:
        from .goal_compiled import preload
        preload(solver)  # a fallback search's kernels: loaded once, outside the budget
    changes = dict(changes, etol=min(max(changes["etol"], 1e-9), 1.0),
                   orientation_tolerance=min(max(changes.get(  # a position: unused
                       "orientation_tolerance", cfg.orientation_tolerance), 1e-9), 3.2),
                   max_iterations=max(1, cfg.max_iterations // 2),
                   timeout=max(1e-4, 0.5 * cfg.timeout))
    result = kernel_solver(solver, changes, q_pref).solve(T, q_start)
    budget.left -= result.iterations
    budget.used += result.iterations
    ok, errors, _ = bound.report(result.q, q0)
    p_err, o_err = _largest(bound, errors)
    return SearchResult(result.q, ok, p_err, o_err, result.iterations,
                        CONVERGED if ok else result.reason, time.perf_counter() - t0,
                        result.restarts, clamped, errors)


CHECK_RETRIES = 20  # pose-kernel solves from random starts when only a check is unmet
CHECK_SPREAD = 10   # the k-th start is within min(1, k / CHECK_SPREAD) of the half-range


def _retry(solver, bound, near, q0, budget: Budget, t0, clamped):
    """MoveIt's fix for a check-only term (the clearance) left unmet: the pose kernels
    from up to :data:`CHECK_RETRIES` random starts around the seed, the k-th within
    ``min(1, k / CHECK_SPREAD)`` of the limits' half-range of it (near answers first; the
    same starts for the same seed); the first answer that meets the goal, or None."""
    if not any(t.check_only for t in bound.hard):
        return None
    lo, hi = solver.chain.finite_box()
    rng = np.random.default_rng(np.frombuffer(np.asarray(q0, float).tobytes(), np.uint32))
    for k in range(1, CHECK_RETRIES + 1):
        if budget.spent():
            return None
        reach = 0.5 * (hi - lo) * min(1.0, k / CHECK_SPREAD)
        start = np.clip(q0 + rng.uniform(-reach, reach), lo, hi)
        result = _toward(solver, bound, near, start, budget, q0, t0, clamped)
        if result.success:
            return result
    return None


def searcher(solver, bound):
    """The compiled goal search when numba is on and every term has a compiled form,
    else the numpy one."""
    from .goal_search import GoalSearch
    if solver.backend.kernels is not None:
        from .goal_compiled import CompiledGoalSearch, compiled_terms, preload  # needs numba
        preload(solver)
        forms = compiled_terms(bound)
        if forms is not None:
            return CompiledGoalSearch(solver, bound, forms)
    return GoalSearch(solver, bound)


def kernel_solver(solver, changes: dict, q_pref):
    """``solver`` itself when ``changes`` and ``q_pref`` are its settings, else a solver
    with them (built once per setting and kept on ``solver``)."""
    cfg = solver.config
    same = all(getattr(cfg, k) == v for k, v in changes.items())
    if same and (q_pref is None or np.array_equal(q_pref, solver.q_preferred)):
        return solver
    cache = solver.__dict__.setdefault("_goal_solvers", {})
    key = (tuple(sorted(changes.items())), None if q_pref is None else q_pref.tobytes())
    if key not in cache:
        cache[key] = type(solver)(solver.chain, cfg.replace(**changes),
                                  solver.q_preferred if q_pref is None else q_pref)
    return cache[key]


def _largest(bound, errors: dict):
    """``(position error [m], orientation error [rad])``: the largest hard part of each
    unit (0 when the goal has none)."""
    p = o = 0.0
    for t in bound.hard:
        for suffix, unit in t.parts:
            value = errors[t.name if len(t.parts) == 1 else f"{t.name}.{suffix}"]
            if unit == "m":
                p = max(p, value) if math.isfinite(value) else math.inf
            else:
                o = max(o, value) if math.isfinite(value) else math.inf
    return p, o


def solve_goal_batch(solver, goals, seeds=None):
    """``solve(goals[i], seeds[i])`` for every ``i``, as a :class:`~.batch.BatchResult`."""
    from .batch import _Rows
    k, n = len(goals), solver.chain.n
    S = None if seeds is None else np.broadcast_to(np.asarray(seeds, dtype=float), (k, n))
    rows = _Rows(k, n)
    for i, goal in enumerate(goals):
        rows.put(i, solve_goal(solver, goal, None if S is None else S[i]))
    return rows.result()
