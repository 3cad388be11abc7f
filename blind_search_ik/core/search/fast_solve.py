"""The common path of one solve in compiled calls (numba): ``BlindSearchSolver.solve``
without posture terms (one block, or the block sweeps of a long chain), as the solver's Python
methods do it.

:func:`check_seed` does the seed clamp and check (the common path: the seed
meets the target); :func:`solve_start` the extra seeds, the start choice, the
reach check and the first attempt (approach, by default straight to the
target, descent, resume from a stall just above the tolerances, one
more descent through a limit that holds a joint whose range covers a turn)
in one call;
:func:`solve_restarts` runs further attempts from given random starts;
:func:`finish` turns the turn joints (continuous, or with a range over a whole turn) by
whole turns to the seed (:func:`nearest_turn`). The Python
methods of the solver (``_approach``, ``_resume``, ``_through_limits``,
``_search_with_restarts``)
stay the readable reference; tests compare the outcomes.

This file's kernels call those of :mod:`.fast_kernels`. numba's cache is
keyed on each function's own source file: after editing ``fast_kernels.py``
alone, touch this file too (a reinstall rewrites both).
"""

from __future__ import annotations

import math
from typing import NamedTuple

import numba
import numpy as np

from .fast_kernels import (RULE_SIZE, SWEEP_COLS, BlockStructure, descend, evaluate, fk_batch,
                           seed_check, seed_check_into, tip_errors)

# Indices into SolveStructure.f (floats), .i (ints) and .b (flags).
ETOL, OTOL, WP_TOL, WP_OTOL, MAX_STEP, MAX_ROT, REACH, REDUCTION = 0, 1, 2, 3, 4, 5, 6, 7
MODEL_MAX, DAMPING, PATTERN_CAP, BAND, W_POS, W_ANG = 8, 9, 10, 11, 12, 13
FALLBACK_STEP, FALLBACK_ROT, DIRECT_RESTARTS, WRAP = 14, 15, 16, 17  # WRAP: (n,) from there
CMAX, RESUMES = 0, 1
POSITION_ONLY, MODEL, PATTERN, PAPER = 0, 1, 2, 3
# check_seed's and solve_start's outcome codes
MET_BY_SEED, BAD_SEED, BAD_TARGET, OUT_OF_REACH, SEARCHED, NOT_MET = 0, 1, 2, 3, 4, 5


class SolveStructure(NamedTuple):
    """Everything the solve kernels need that is fixed per solver.

    ``st``: the whole chain's :class:`~.fast_kernels.BlockStructure`; ``lo,
    hi, sliding, turns (n,)``: limits, sliding joints, turn joints (``far.turn_joints``);
    ``rule``: as ``fast_kernels.descend``; ``lags, gains``: pattern moves;
    ``origin (3,)``: the first joint's origin [m]; ``f, i, b``: the settings
    at the indices named in this module; ``sweeps``: as ``fast_kernels.descend``
    (no rows: one block, ``st``).
    """

    st: BlockStructure
    lo: np.ndarray
    hi: np.ndarray
    sliding: np.ndarray
    turns: np.ndarray
    rule: np.ndarray
    lags: np.ndarray
    gains: np.ndarray
    origin: np.ndarray
    f: np.ndarray
    i: np.ndarray
    b: np.ndarray
    sweeps: tuple


# Header of the packed int buffer: the sizes, then the int settings and flags.
_H_M, _H_N, _H_K, _H_PRE, _H_SUF, _H_VARS, _H_IDX, _H_LAGS, _H_GAINS = range(9)
_H_NPRE, _H_FIRST, _H_LAST, _H_I, _H_B = 9, 10, 11, 12, 14
_H_BLOCKS, _H_SW_INTS, _H_SW_K = 18, 19, 20
_HEADER = 21


def pack(ss: SolveStructure):
    """``ss`` as two flat buffers ``(floats, ints)``: a call then unboxes two arrays,
    not some thirty (about 12 us less per call)."""
    st = ss.st
    m, n, k = st.G.shape[0], ss.lo.shape[0], st.blk.shape[0]
    head = [m, n, k, len(st.pre_plan), len(st.suf_plan), len(st.var_slots), len(st.index),
            len(ss.lags), len(ss.gains), st.n_pre, st.first, st.last, *ss.i, *ss.b]
    meta, sw_ints, bounds = ss.sweeps
    head += [meta.shape[0], len(sw_ints), bounds.shape[1]]
    assert len(head) == _HEADER
    assert len(ss.f) == WRAP + n, "the settings f: WRAP floats, then n (_chain_arrays reads so)"
    ints = np.concatenate([np.array(head, np.int64)] + [np.asarray(a, np.int64).ravel() for a in (
        st.src, st.blk, st.pre_plan, st.suf_plan, st.var_slots, st.index, ss.lags, ss.sliding,
        ss.turns, meta, sw_ints)])
    floats = np.concatenate([np.asarray(a, np.float64).ravel() for a in (
        st.G, st.ew, st.T_tail, ss.lo, ss.hi, ss.f, st.lo, st.hi, ss.rule, ss.gains, ss.origin,
        bounds)])  # what _chain_arrays reads comes first
    return floats, ints


@numba.njit(cache=True, nogil=True)
def _take(buf, at, size):
    return buf[at:at + size], at + size


@numba.njit(cache=True, nogil=True)
def _chain_arrays(fb, ib):
    """The seed check's part of :func:`pack`'s buffers (views, no copies): ``(src, G, ew,
    T_tail, lo, hi, f, where the rest of fb starts, where the rest of ib starts)``."""
    m, n = ib[_H_M], ib[_H_N]
    src, a = _take(ib, _HEADER, m)
    G, b = _take(fb, 0, 64 * m)
    ew, b = _take(fb, b, 4 * m)
    tail, b = _take(fb, b, 16)
    lo, b = _take(fb, b, n)
    hi, b = _take(fb, b, n)
    f, b = _take(fb, b, WRAP + n)
    return src, G.reshape((m, 4, 16)), ew.reshape((m, 4)), tail.reshape((4, 4)), lo, hi, f, b, a


@numba.njit(cache=True, nogil=True)
def _unpack(fb, ib):
    """The :class:`SolveStructure` of :func:`pack`'s buffers (views, no copies)."""
    src, G, ew, tail, lo, hi, f, b, a = _chain_arrays(fb, ib)
    n, k, r_pre, r_suf = ib[_H_N], ib[_H_K], ib[_H_PRE], ib[_H_SUF]
    blk, a = _take(ib, a, k)
    pre, a = _take(ib, a, 4 * r_pre)
    suf, a = _take(ib, a, 4 * r_suf)
    slots, a = _take(ib, a, ib[_H_VARS])
    index, a = _take(ib, a, ib[_H_IDX])
    lags, a = _take(ib, a, ib[_H_LAGS])
    sliding, a = _take(ib, a, n)
    turns, a = _take(ib, a, n)
    n_blocks, n_sw, n_k = ib[_H_BLOCKS], ib[_H_SW_INTS], ib[_H_SW_K]
    meta, a = _take(ib, a, n_blocks * SWEEP_COLS)
    sw_ints, a = _take(ib, a, n_sw)
    blo, b = _take(fb, b, k)
    bhi, b = _take(fb, b, k)
    rule, b = _take(fb, b, RULE_SIZE)
    gains, b = _take(fb, b, ib[_H_GAINS])
    origin, b = _take(fb, b, 3)
    bounds, b = _take(fb, b, 2 * n_k)
    sweeps = (meta.reshape((n_blocks, SWEEP_COLS)), sw_ints, bounds.reshape((2, n_k)))
    st = BlockStructure(G, ew, src, tail, blk, blo, bhi, pre.reshape((r_pre, 4)),
                        suf.reshape((r_suf, 4)), slots, ib[_H_NPRE], ib[_H_FIRST], ib[_H_LAST],
                        index)
    return SolveStructure(st, lo, hi, sliding != 0, turns != 0, rule, lags, gains, origin, f,
                          ib[_H_I:_H_I + 2], ib[_H_B:_H_B + 4] != 0, sweeps)


@numba.njit(cache=True, nogil=True)
def _errors(ss, q, T):
    """(position error [m], orientation error [rad]) of ``q (n,)`` against ``T``."""
    st = ss.st
    return tip_errors(st.G, st.ew, st.src, st.T_tail, q, T)


@numba.njit(cache=True, nogil=True)
def _total(ss, qs, T):
    """``(B,)`` total errors of ``qs (B, n)``."""
    st = ss.st
    return evaluate(st.G, st.ew, st.src, st.T_tail, qs, T, ss.f[W_POS], ss.f[W_ANG],
                    ss.b[PAPER])[1]


@numba.njit(cache=True, nogil=True)
def _meets(ss, p, o, pos_tol, ori_tol):
    return p <= pos_tol and (ss.b[POSITION_ONLY] or o <= ori_tol)


@numba.njit(cache=True, nogil=True)
def _descend(ss, q, err, T, pos_tol, ori_tol, left):
    """``solver._descend_compiled``: ``(q, err, iterations)``; ``err`` NaN: compute it."""
    if math.isnan(err):
        err = _total(ss, q.reshape((1, q.shape[0])), T)[0]
    p, o = _errors(ss, q, T)
    max_it = min(ss.i[CMAX], left) if left > 0 else 0
    f, b = ss.f, ss.b
    q, err, _, _, used = descend(
        ss.st, ss.lo, ss.hi, ss.sliding, q, err, p, o, T, f[W_POS], f[W_ANG], b[PAPER], pos_tol,
        ori_tol, b[POSITION_ONLY], ss.rule, max_it, b[MODEL], b[PATTERN], f[MODEL_MAX],
        f[DAMPING], f[PATTERN_CAP], ss.gains, ss.lags, f[REDUCTION], ss.sweeps)
    return q, err, used


@numba.njit(cache=True, nogil=True)
def _rotvec(R):
    """``kinematics.matrix_to_rotvec``."""
    vee = np.array([R[2, 1] - R[1, 2], R[0, 2] - R[2, 0], R[1, 0] - R[0, 1]])
    angle = math.atan2(0.5 * math.sqrt(vee[0] ** 2 + vee[1] ** 2 + vee[2] ** 2),
                       0.5 * (R[0, 0] + R[1, 1] + R[2, 2] - 1.0))
    if angle < 1e-9:
        return 0.5 * vee
    if angle < math.pi - 1e-6:
        return vee * (angle / (2.0 * math.sin(angle)))
    B = 0.5 * (R + np.eye(3))
    i = np.argmax(np.diag(B))
    axis = B[:, i] / math.sqrt(max(B[i, i], 1e-300))
    if axis[0] * vee[0] + axis[1] * vee[1] + axis[2] * vee[2] < 0:
        axis = -axis
    return axis / math.sqrt(axis[0] ** 2 + axis[1] ** 2 + axis[2] ** 2) * angle


@numba.njit(cache=True, nogil=True)
def interpolate_pose(T_a, T_b, s):
    """``kinematics.interpolate_pose``: a fraction ``s`` from ``T_a`` to ``T_b``."""
    R_a = np.ascontiguousarray(T_a[:3, :3])
    w = s * _rotvec(R_a.T @ np.ascontiguousarray(T_b[:3, :3]))
    angle = math.sqrt(w[0] ** 2 + w[1] ** 2 + w[2] ** 2)
    K = np.array([[0.0, -w[2], w[1]], [w[2], 0.0, -w[0]], [-w[1], w[0], 0.0]])
    if angle < 1e-12:
        R = np.eye(3) + K
    else:
        K = K / angle
        R = np.eye(3) + math.sin(angle) * K + (1.0 - math.cos(angle)) * (K @ K)
    out = np.eye(4)
    out[:3, :3] = R_a @ R
    for r in range(3):
        out[r, 3] = (1 - s) * T_a[r, 3] + s * T_b[r, 3]
    return out


@numba.njit(cache=True, nogil=True)
def _attempt(ss, q, err, T, left, fallback):
    """``solver._approach`` (in the fallback increments if ``fallback``), ``solver._resume``
    and ``solver._through_limits``: ``(q, err, iterations)``."""
    f = ss.f
    dist, angle = _errors(ss, q, T)
    angle = 0.0 if ss.b[POSITION_ONLY] else angle
    linear, angular = ((f[FALLBACK_STEP], f[FALLBACK_ROT]) if fallback
                       else (f[MAX_STEP], f[MAX_ROT]))
    pieces = max(1, math.ceil(dist / linear - 1e-9), math.ceil(angle / angular - 1e-9))
    used = 0
    if pieces > 1:
        st = ss.st
        T_start = fk_batch(st.G, st.ew, st.src, st.T_tail, q.reshape((1, q.shape[0])))[0]
        for i in range(1, pieces):
            q, _, u = _descend(ss, q, math.nan, interpolate_pose(T_start, T, i / pieces),
                               f[WP_TOL], f[WP_OTOL], left - used)
            used += u
        err = math.nan
    q, err, u = _resume(ss, *_descend(ss, q, err, T, f[ETOL], f[OTOL], left - used), T,
                        left - used)
    used += u
    return _through_limits(ss, q, err, T, left, used)


@numba.njit(cache=True, nogil=True)
def _through_limits(ss, q, err, T, left, used):
    """``solver._through_limits``: ``(q, err, iterations used in all)``."""
    f, n = ss.f, q.shape[0]
    q_from, held = q.copy(), False
    for j in range(n):
        turn = f[WRAP + j]
        if turn > 0.0 and q[j] - ss.lo[j] <= 1e-9:
            q_from[j], held = min(q[j] + turn, ss.hi[j]), True
        elif turn > 0.0 and ss.hi[j] - q[j] <= 1e-9:
            q_from[j], held = max(q[j] - turn, ss.lo[j]), True
    if not held or left - used <= 0:
        return q, err, used
    p, o = _errors(ss, q, T)
    if _meets(ss, p, o, f[ETOL], f[OTOL]):
        return q, err, used
    q_new, err_new, u = _resume(ss, *_descend(ss, q_from, math.nan, T, f[ETOL], f[OTOL],
                                              left - used), T, left - used)
    used += u
    if err_new < err:
        return q_new, err_new, used
    return q, err, used


@numba.njit(cache=True, nogil=True)
def _resume(ss, q, err, u0, T, left):
    """``solver._resume`` after a descent that used ``u0`` iterations of ``left``:
    ``(q, err, iterations in all, the descent's included)``."""
    f, used = ss.f, u0
    for _ in range(ss.i[RESUMES]):
        p, o = _errors(ss, q, T)
        if left - used <= 0 or _meets(ss, p, o, f[ETOL], f[OTOL]) or not _meets(
                ss, p, o, f[ETOL] * f[BAND], f[OTOL] * f[BAND]):
            break
        q_new, err_new, u = _descend(ss, q, err, T, f[ETOL], f[OTOL], left - used)
        used += u
        if not err_new < err:
            break
        q, err = q_new, err_new
    return q, err, used


@numba.njit(cache=True, nogil=True)
def _first_meeting(ss, q0, extra, T):
    """The first row of ``extra`` that meets the target (clamped, turn joints within
    pi of ``q0``), as ``solver._seed_that_meets`` after the seed ``q0`` did not:
    ``(row or -1, q, p, o, met)``."""
    st, f = ss.st, ss.f
    o_tol = _o_tol(ss.b[POSITION_ONLY], f)
    for r in range(extra.shape[0]):
        q, finite, _, _, pr, orr = seed_check(st.G, st.ew, st.src, st.T_tail, ss.lo, ss.hi,
                                              np.ascontiguousarray(extra[r]), T)
        if _seed_code(finite, pr, orr, f[ETOL], o_tol) != MET_BY_SEED:
            continue
        near = True
        for j in range(q.shape[0]):
            near = near and (not ss.turns[j] or abs(q[j] - q0[j]) <= np.pi)
        if near:
            return r, q, pr, orr, True
    return -1, q0, math.nan, math.nan, False


@numba.njit(cache=True, nogil=True)
def _o_tol(position_only, f):
    """The orientation tolerance [rad] a seed must meet: none when ``position_only``."""
    return math.inf if position_only else f[OTOL]


@numba.njit(cache=True, nogil=True)
def _seed_code(finite, p, o, etol, o_tol):
    """The outcome code of a seed check (``seed_check``'s ``finite, p, o``): the one rule
    for whether a seed, or an extra seed, meets the target."""
    if not finite:
        return BAD_SEED
    if math.isnan(p):  # not rigid (a rigid target far enough away overflows to p = inf)
        return BAD_TARGET
    return MET_BY_SEED if p <= etol and o <= o_tol else NOT_MET


@numba.njit(cache=True, nogil=True)
def check_seed(fb, ib, q_in, T, q0):
    """The seed clamp and check of a solve, before the rest of the buffers is unpacked
    (a seed that meets the target is the common path of tracking).

    Args:
        fb, ib: the solver's :class:`SolveStructure`, packed by :func:`pack`.
        q_in: ``(n,)`` the seed as given; ``T``: ``(4, 4)`` the target.
        q0: ``(n,)`` written: the clamped seed (the caller's new array: one array made in
            Python costs less than one returned from here); on ``BAD_SEED`` only up to the
            first NaN or inf, and the caller raises.

    Returns:
        ``(code, clamped, p, o)``: one of ``MET_BY_SEED, BAD_SEED, BAD_TARGET, NOT_MET``,
        whether the clamp changed the seed, and its position [m] and orientation [rad]
        errors (NaN on a bad seed or target).
    """
    src, G, ew, tail, lo, hi, f, _, _ = _chain_arrays(fb, ib)
    finite, clamped, _, p, o = seed_check_into(G, ew, src, tail, lo, hi, q_in, T, q0)
    code = _seed_code(finite, p, o, f[ETOL], _o_tol(ib[_H_B + POSITION_ONLY], f))
    return code, clamped, p, o


@numba.njit(cache=True, nogil=True)
def solve_start(fb, ib, q0, extra, T, left):
    """The first attempt of a solve whose seed :func:`check_seed` found ``NOT_MET``.

    Args:
        fb, ib: as :func:`check_seed`; ``q0``: its clamped seed.
        extra: ``(k, n)`` further starts; ``T``: ``(4, 4)`` the target; ``left``:
            iterations allowed.

    Returns:
        ``(code, Q (2, n), err, iterations, p, o, met)``: ``code`` one of
        ``MET_BY_SEED`` (by an extra seed), ``OUT_OF_REACH``, ``SEARCHED``; ``Q``
        rows ``q, q_out`` (one array: each array returned costs a boxing); ``q``
        the best point (that extra seed; out of reach: one descent; searched: the
        first attempt's best) and ``err`` its total error; ``q_out`` the answer
        (that extra seed as it is; else ``q`` turned as :func:`finish` does), ``p,
        o`` its errors and ``met`` whether it meets the target.
    """
    code, q, err, used, q_out, p, o, met = _search_start(_unpack(fb, ib), q0, extra, T, left)
    Q = np.empty((2, q.shape[0]))
    Q[0], Q[1] = q, q_out
    return code, Q, err, used, p, o, met


@numba.njit(cache=True, nogil=True)
def solve_many(fb, ib, Q, Ts, left):
    """:func:`_solve_start` (the seed check and the first attempt) for each row: seeds
    ``Q (k, n)``, targets ``Ts (k, 4, 4)``, no extra seeds, one call (no GIL) for a whole
    chunk of a batch.

    Returns:
        ``(codes, q, err, iterations, seed, clamped, q_out, p, o, met)``: the
        fields of :func:`_solve_start` as arrays, row ``i`` for target ``i``.
    """
    ss = _unpack(fb, ib)
    k, n = Q.shape
    codes, used = np.empty(k, np.int64), np.empty(k, np.int64)
    q, seed, q_out = np.empty((k, n)), np.empty((k, n)), np.empty((k, n))
    err, p, o = np.empty(k), np.empty(k), np.empty(k)
    clamped, met = np.empty(k, np.bool_), np.empty(k, np.bool_)
    extra = np.empty((0, n))
    for i in range(k):
        out = _solve_start(ss, Q[i].copy(), extra, Ts[i].copy(), left)
        codes[i], q[i], err[i], used[i], seed[i] = out[0], out[1], out[2], out[3], out[4]
        clamped[i], q_out[i], p[i], o[i], met[i] = out[5], out[6], out[7], out[8], out[9]
    return codes, q, err, used, seed, clamped, q_out, p, o, met


@numba.njit(cache=True, nogil=True)
def _solve_start(ss, q_in, extra, T, left):
    """:func:`check_seed` and :func:`solve_start` on unpacked buffers: ``(code, q, err,
    iterations, seed, clamped, q_out, p, o, met)``."""
    st, f = ss.st, ss.f
    q0, finite, clamped, _, p, o = seed_check(st.G, st.ew, st.src, st.T_tail, ss.lo, ss.hi,
                                              q_in, T)
    code = _seed_code(finite, p, o, f[ETOL], _o_tol(ss.b[POSITION_ONLY], f))
    if code == BAD_SEED or code == BAD_TARGET:
        return code, q0, math.nan, 0, q0, clamped, q0, math.nan, math.nan, False
    if code == MET_BY_SEED:
        return code, q0, math.nan, 0, q0, clamped, q0, p, o, True
    code, q, err, used, q_out, p, o, met = _search_start(ss, q0, extra, T, left)
    return code, q, err, used, q0, clamped, q_out, p, o, met


@numba.njit(cache=True, nogil=True)
def _search_start(ss, q0, extra, T, left):
    """:func:`solve_start` on unpacked buffers: ``(code, q, err, iterations, q_out, p, o,
    met)``."""
    f = ss.f
    _, q_hit, p_hit, o_hit, hit = _first_meeting(ss, q0, extra, T)
    if hit:
        return MET_BY_SEED, q_hit, math.nan, 0, q_hit, p_hit, o_hit, True
    n = q0.shape[0]
    starts = np.empty((1 + extra.shape[0], n))
    starts[0], m = q0, 1
    for r in range(extra.shape[0]):
        ok = True
        for j in range(n):  # as chain.clamp, then dropping rows that are not finite
            v = extra[r, j]
            ok = ok and not math.isnan(v)
            starts[m, j] = v if math.isnan(v) else min(max(v, ss.lo[j]), ss.hi[j])
            ok = ok and math.isfinite(starts[m, j])
        m += ok
    errs = _total(ss, starts[:m], T)
    k = np.argmin(errs)
    q, err = starts[k].copy(), errs[k]
    d = math.sqrt((T[0, 3] - ss.origin[0]) ** 2 + (T[1, 3] - ss.origin[1]) ** 2
                  + (T[2, 3] - ss.origin[2]) ** 2)
    if d > f[REACH] + f[ETOL]:
        q, err, used = _descend(ss, q, err, T, f[ETOL], f[OTOL], left)
        q_out, p, o, met = _finish(ss, q, q0, T)
        return OUT_OF_REACH, q, err, used, q_out, p, o, met
    q, err, used = _attempt(ss, q, err, T, left, False)
    q_out, p, o, met = _finish(ss, q, q0, T)
    return SEARCHED, q, err, used, q_out, p, o, met


@numba.njit(cache=True, nogil=True)
def solve_restarts(fb, ib, starts, T, q_best, best_err, left, first):
    """Attempts from ``starts (r, n)`` in order, as ``solver._search_with_restarts``,
    until the best meets the target or ``left`` iterations are spent; ``first`` is the
    number of the first (1: the first restart), which says which go in increments.

    Returns:
        ``(q_best, best_err, iterations, attempts run, met)``.
    """
    ss = _unpack(fb, ib)
    f, used, done = ss.f, 0, 0
    met = False
    for r in range(starts.shape[0]):
        a = first + r  # as far.in_increments
        q, err, u = _attempt(ss, starts[r].copy(), math.nan, T, left - used,
                             a > f[DIRECT_RESTARTS] and a % 2 == 1)
        used, done = used + u, done + 1
        if err < best_err:
            q_best, best_err = q, err
        p, o = _errors(ss, q_best, T)
        met = _meets(ss, p, o, f[ETOL], f[OTOL])
        if met or left - used <= 0:
            break
    return q_best, best_err, used, done, met


@numba.njit(cache=True, nogil=True)
def finish(fb, ib, q, seed, T):
    """``q`` with the turn joints (``far.turn_joints``) turned by whole turns to the ones
    nearest ``seed`` within the limits (as ``solver._nearest_turn``), its pose errors and
    whether it meets the target."""
    return _finish(_unpack(fb, ib), q, seed, T)


@numba.njit(cache=True, nogil=True)
def nearest_turn(q, seed, lo, hi):
    """``far.nearest_turn``, operation for operation (tests compare them bit for bit):
    ``q`` [rad] turned by whole turns to the one nearest ``seed`` within ``[lo, hi]``."""
    if lo == -np.inf and hi == np.inf:
        return seed + np.remainder(q - seed + np.pi, 2.0 * np.pi) - np.pi
    if not (lo <= q and q <= hi):
        return q
    turn = 2.0 * np.pi
    k = np.floor((seed - q) / turn + 0.5)
    k = min(max(k, np.ceil((lo - q) / turn)), np.floor((hi - q) / turn))
    c = q + k * turn
    if c < lo or c > hi:  # rounding at a limit: one turn less
        k -= np.sign(k)
        c = q + k * turn
    if c < lo or c > hi:
        return q
    return c


@numba.njit(cache=True, nogil=True)
def _finish(ss, q, seed, T):
    q = q.copy()
    for j in range(q.shape[0]):
        if ss.turns[j]:
            q[j] = nearest_turn(q[j], seed[j], ss.lo[j], ss.hi[j])
    p, o = _errors(ss, q, T)
    return q, p, o, _meets(ss, p, o, ss.f[ETOL], ss.f[OTOL])
