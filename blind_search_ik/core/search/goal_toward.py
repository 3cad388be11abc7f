"""The pose kernels toward the nearest pose that meets a goal's one hard term.

A ``free_axis`` or ``axis_bounds`` term is met by a family of poses; the one nearest
the seed's (``Term.nearest_pose``) is the pose kernels' first target (one descent from
the seed, no restarts), within half the budget, and the goal's own test decides. When
it is missed: the term's given target, which meets it too, with the kernels' restarts
(the nearest pose can need a joint past its limit, where the given one does not); then
restarts from random seeds within the limits (the solver's generator and box), each
toward the nearest pose at its own seed.
"""

from __future__ import annotations

import math
import time

import numpy as np

from ..result import CONVERGED, SearchResult
from .problem import Budget


def toward(solver, bound, near, q_start, budget: Budget, q0, t0, clamped) -> SearchResult:
    """Solve toward ``near = bound.nearest(...)`` from ``q_start``, then from restarts,
    within half the budget; success by the goal's own test. ``q0``: the clamped seed."""
    cfg = solver.config
    T, changes, q_pref = near
    given = bound.hard[0].fields.get("target")  # meets the term too
    # the nearest pose is the given one (a pose and a check-only term): its descent with
    # the kernels' restarts at once (without them, a missed first descent was run again)
    attempt = 1 if given is not None and np.array_equal(T, given) else 0
    kernels = toward_solver(solver, changes, q_pref, cfg.restarts if attempt else 0)
    result = kernels.solve(T, q_start)
    budget.left -= result.iterations
    budget.used += result.iterations
    ok, errors, _ = report(solver, bound, result.q, q0)
    rng, half = None, max(1, cfg.max_iterations // 2)
    if not ok and given is not None and not attempt:  # the given pose, with restarts
        attempt = 1
        result = toward_solver(solver, changes, q_pref, cfg.restarts).solve(given, q_start)
        budget.left -= result.iterations
        budget.used += result.iterations
        ok, errors, _ = report(solver, bound, result.q, q0)
    while not ok and attempt < cfg.restarts and budget.used < half and \
            time.perf_counter() - t0 < 0.5 * cfg.timeout:
        rng = rng or np.random.default_rng(cfg.random_seed)
        attempt += 1
        found = nearest_at(solver, bound, rng.uniform(*solver._restart_box))
        if found is None:
            continue
        (T, changes, q_pref), q_r = found
        kernels = toward_solver(solver, changes, q_pref)
        result = kernels.solve(T, q_r)
        budget.left -= result.iterations
        budget.used += result.iterations
        ok, errors, _ = report(solver, bound, result.q, q0)
    p_err, o_err = largest(bound, errors)
    out = SearchResult.of(result.q, ok, p_err, o_err, budget.used,
                          CONVERGED if ok else result.reason, time.perf_counter() - t0,
                          attempt, clamped)
    out.__dict__["term_errors"] = errors
    return out


def nearest_at(solver, bound, q):
    """``(bound.nearest at q, q clamped)``, compiled when it can; None when there is no
    nearest pose there."""
    found = fast_nearest(solver, bound, q)
    if found is not None:
        return None if found[0] is None else (found[0], found[1])
    q = solver.chain.clamp(q)
    near = bound.nearest(solver.chain.fk_links(q[None])[0])
    return None if near is None else (near, q)


def toward_solver(solver, changes: dict, q_pref, restarts: int = 0):
    """The pose kernels' solver for :func:`toward`: ``changes`` with tolerances the
    kernels take, half the budget and ``restarts`` of its own (kept on ``solver`` per
    setting)."""
    cache = solver.__dict__.setdefault("_toward_solvers", {})
    key = (tuple(changes.items()), None if q_pref is None else q_pref.tobytes(), restarts)
    found = cache.get(key)
    if found is None:
        cfg = solver.config
        if solver.backend.kernels is not None:
            from .goal_polish_compiled import preload
            preload(solver)  # a fallback search's kernels: loaded once, outside the budget
        full = dict(changes, etol=min(max(changes["etol"], 1e-9), 1.0),
                    orientation_tolerance=min(max(changes["orientation_tolerance"], 1e-9), 3.2),
                    max_iterations=max(1, cfg.max_iterations // 2),
                    timeout=max(1e-4, 0.5 * cfg.timeout), restarts=restarts)
        found = cache[key] = kernel_solver(solver, full, q_pref)
    return found


def report(solver, bound, q, seed):
    """``bound.report(q, seed)``, from the terms' compiled forms when it can (a check-only
    term its compiled form finds unmet: its own test of one configuration decides, coal
    for the clearance)."""
    if solver.backend.kernels is None:
        return bound.report(q, seed)
    from .goal_fast import report as compiled_report
    return compiled_report(solver, bound, q, seed)


def fast_nearest(solver, bound, q_seed):
    """``goal_fast.nearest`` when numba is on and the goal's one hard term has a compiled
    nearest pose, else None."""
    if solver.backend.kernels is None or len(bound.hard) != 1:
        return None
    from .goal_fast import nearest
    return nearest(solver, bound, q_seed)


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


def largest(bound, errors: dict):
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
