"""The Python side of the compiled solve (:mod:`.fast_solve`): its fixed arguments, and
``solve`` in one compiled call on the common path.

Used by ``BlindSearchSolver.solve`` with the numba kernels without posture
terms (on chains longer than ``block_size``, with the block sweeps packed by
:func:`pack_sweeps`). Python does the shape
checks, builds the result and, when the first attempt fails, draws the
restarts' random starts (the same generator and order as the Python path)
and checks the time budget between chunks of restarts.
"""

from __future__ import annotations

import math
import time

import numpy as np

from ..result import CONVERGED, INVALID_TARGET, SearchResult
from .backend import c64
from .model_step import MAX_MODEL_STEPS, MODEL_DAMPING
from .problem import Budget
from .waypoints import waypoint_orientation_tolerance

# Restarts per compiled call: the time budget is checked between calls, so a
# solve can overrun its timeout by at most this many attempts.
RESTART_CHUNK = 4


def solve_structure(solver, fast, descent_args, resume_band: float, resumes: int,
                    pattern_cap: float, direct_restarts: int):
    """The packed :class:`~.fast_solve.SolveStructure` of a solver: ``(floats, ints)``.

    Args:
        solver: the ``BlindSearchSolver``.
        fast: the :mod:`.fast_solve` module.
        descent_args: the solver's ``compiled_descent`` tuple.
        resume_band, resumes: the solver's resume rule.
        pattern_cap: the largest pattern extrapolation per joint [steps].
        direct_restarts: restarts straight to the target before every odd one approaches
            in ``solver.fallback_steps``.
    """
    cfg, ch = solver.config, solver.chain
    _, st, lo, hi, sliding, rule, lags, gains, sweeps = descent_args
    f = np.array([cfg.etol, cfg.orientation_tolerance, cfg.waypoint_tolerance,
                  waypoint_orientation_tolerance(cfg.waypoint_tolerance, solver.length),
                  solver.approach_step, cfg.max_rotation_step, solver.reach, cfg.step_reduction,
                  MAX_MODEL_STEPS, MODEL_DAMPING, pattern_cap, resume_band,
                  cfg.Kp if cfg.metric == "paper" else cfg.Kp / solver.length ** 2,
                  0.0 if cfg.position_only else cfg.Ka, *solver.fallback_steps,
                  direct_restarts, *solver._wrap], dtype=np.float64)
    return fast.pack(fast.SolveStructure(
        st, lo, hi, sliding, np.array(solver._turns, dtype=np.bool_), rule, lags, gains,
        np.array(ch.first_joint_origin(), dtype=np.float64), f,
        np.array([cfg.cmax, resumes], dtype=np.int64),
        np.array([cfg.position_only, cfg.model_steps, cfg.pattern_moves,
                  cfg.metric == "paper"], dtype=np.bool_), sweeps))


def pack_sweeps(backend, sweeps):
    """The ``sweeps`` argument of ``fast_kernels.descend`` for a long chain's partitions.

    Args:
        backend: the solver's ``NumbaBackend``.
        sweeps: the solver's ``_sweeps``: partitions, each a list of ``BlockGrid``.

    Returns:
        ``(meta (b, SWEEP_COLS) int64, ints (N,) int64, bounds (2, K))``: one row per
        block, partition by partition in sweep order, its arrays at offsets into
        ``ints`` (joints, plans, slots, model index) and ``bounds`` (limits).
    """
    fk = backend.kernels
    rows, ints, lo, hi = [], [], [], []
    at, b_at = 0, 0
    for part, grids in enumerate(sweeps):
        for grid in grids:
            st = backend.block_structure(grid)
            row = np.zeros(fk.SWEEP_COLS, np.int64)
            row[fk.SW_PART], row[fk.SW_K], row[fk.SW_BOUNDS] = part, len(st.blk), b_at
            row[fk.SW_NPRE_ROWS], row[fk.SW_NSUF_ROWS] = len(st.pre_plan), len(st.suf_plan)
            row[fk.SW_NVARS], row[fk.SW_NINDEX] = len(st.var_slots), len(st.index)
            row[fk.SW_NPRE], row[fk.SW_FIRST], row[fk.SW_LAST] = st.n_pre, st.first, st.last
            for col, a in ((fk.SW_BLK, st.blk), (fk.SW_PRE, st.pre_plan),
                           (fk.SW_SUF, st.suf_plan), (fk.SW_SLOTS, st.var_slots),
                           (fk.SW_INDEX, st.index)):
                flat = np.asarray(a, np.int64).ravel()
                row[col], at = at, at + len(flat)
                ints.append(flat)
            lo.append(st.lo)
            hi.append(st.hi)
            b_at += len(st.blk)
            rows.append(row)
    return (np.array(rows, np.int64), np.concatenate(ints),
            np.array([np.concatenate(lo), np.concatenate(hi)], np.float64))



def solve(solver, fast, fb, ib, T, q_in, extra, t0: float) -> SearchResult:
    """``BlindSearchSolver.solve`` on the compiled path (shapes already checked).

    Args:
        solver: the ``BlindSearchSolver``; ``fast``: :mod:`.fast_solve`; ``fb, ib``: its
            packed :class:`~.fast_solve.SolveStructure`.
        T: ``(4, 4)``, ``q_in``: ``(n,)``, both as :func:`~.backend.c64` gives them;
            ``extra``: ``(k, n)`` or None.
        t0: the solve's start [s] (``time.perf_counter``).
    """
    q0 = np.empty(q_in.shape[0])
    code, clamped, p, o = fast.check_seed(fb, ib, q_in, T, q0)
    if code == fast.MET_BY_SEED:  # the common path: one compiled call, nothing else
        q0.setflags(write=False)
        return SearchResult.of(q0, True, p, o, 0, CONVERGED, time.perf_counter() - t0, 0,
                               clamped)
    if code == fast.NOT_MET:
        ex = solver._no_extra if extra is None else c64(extra)
        code, Q, err, used, p, o, met = fast.solve_start(fb, ib, q0, ex, T,
                                                         solver.config.max_iterations)
        return resume(solver, fast, fb, ib, T, q_in,
                      (code, Q[0], err, used, q0, clamped, Q[1], p, o, met), t0)
    return resume(solver, fast, fb, ib, T, q_in,
                  (code, q0, math.nan, 0, q0, clamped, q0, math.nan, math.nan, False), t0)


def resume(solver, fast, fb, ib, T, q_in, out, t0: float) -> SearchResult:
    """The result of a solve from its start's outcome ``out``, ``(code, q, err,
    iterations, seed, clamped, q_out, p, o, met)`` as ``fast_solve._solve_start`` gives
    it: at once on the common path, else after the restarts (or with the failure reason)."""
    cfg = solver.config
    code, q, err, used, seed, clamped, q_out, p, o, met = out
    if code == fast.MET_BY_SEED or (met and code == fast.SEARCHED):
        q_out.setflags(write=False)
        return SearchResult.of(q_out, True, p, o, used, CONVERGED, time.perf_counter() - t0,
                               0, clamped)
    budget = Budget(cfg.max_iterations, cfg.timeout - (time.perf_counter() - t0))
    if code == fast.BAD_SEED:
        solver._check_q(q_in, "q_seed")  # raises on the NaN or inf
    if code == fast.BAD_TARGET:
        from ..checks import target_problem
        return solver._result(q, T, False, f"{INVALID_TARGET}: {target_problem(T)}", 0, t0, 0,
                              clamped)
    budget.left -= used
    budget.used += used
    restarts = 0
    if code == fast.OUT_OF_REACH:
        from ..checks import reach_problem
        reason = reach_problem(solver.chain, T, cfg.etol, solver.reach)
        return _result(q_out, False, p, o, reason, budget, t0, 0, clamped)
    if not met and cfg.restarts and not budget.spent():
        q, restarts = _restarts(solver, fast, fb, ib, T, q, err, budget)
        q_out, p, o, met = fast.finish(fb, ib, q, seed, T)
    q = q_out
    reason = CONVERGED if met else solver._failure_reason(q, budget)
    return _result(q, met, p, o, reason, budget, t0, restarts, clamped)


def restarts_toward(solver, T, q_best, q_seed, budget: Budget):
    """The restarts of a compiled solve toward ``T`` alone, after a first attempt (made
    elsewhere) that ended at ``q_best (n,)``: the same random starts, in the same order,
    as :func:`solve` runs after its first attempt, while ``budget`` lasts.

    Returns:
        ``(q (n,) turned to q_seed, position error [m], orientation error [rad], met,
        restarts used)``.
    """
    fast, fb, ib = solver.compiled_solve
    T, q_best = c64(T), np.array(q_best, dtype=float)
    err = float(solver._problem(T, q_best).evaluate(q_best[None])[0][0])
    q, restarts = _restarts(solver, fast, fb, ib, T, q_best, err, budget)
    q_out, p, o, met = fast.finish(fb, ib, q, np.array(q_seed, dtype=float), T)
    return q_out, float(p), float(o), bool(met), restarts


def _restarts(solver, fast, fb, ib, T, q_best, err, budget: Budget):
    """Restarts from seeded random starts, in chunks, while the budget lasts.

    Returns:
        ``(q, restarts used)``: the best joints (not yet turned to the seed).
    """
    cfg, n = solver.config, solver.chain.n
    rng = np.random.default_rng(cfg.random_seed)
    lo, hi = solver._restart_box
    attempts = 0
    while attempts < cfg.restarts:
        c = min(RESTART_CHUNK, cfg.restarts - attempts)
        starts = rng.uniform(lo, hi, size=(c, n))
        q_best, err, used, done, met = fast.solve_restarts(fb, ib, starts, T, c64(q_best),
                                                           float(err), budget.left, attempts + 1)
        budget.left -= used
        budget.used += used
        attempts += done
        if met or budget.spent():
            break
    return q_best, attempts


def _result(q, ok, p, o, reason, budget, t0, restarts, clamped) -> SearchResult:
    assert np.all(np.isfinite(q)), "internal error: non-finite joints"
    q.setflags(write=False)
    return SearchResult(q, bool(ok), float(p), float(o), int(budget.used), reason,
                        time.perf_counter() - t0, int(restarts), clamped)
