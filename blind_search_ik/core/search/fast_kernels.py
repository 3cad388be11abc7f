"""Compiled (numba) versions of the hot loops: batched FK and one block's grid search.

Optional: nothing imports this module unless ``SearchConfig.kernel`` asks for
it (see :func:`blind_search_ik.core.search.backend.compiled_kernels`). It computes what the
numpy path computes, in one call per FK batch or per block search instead of
tens of numpy calls on tiny arrays; only the rounding differs (tests compare
both paths). Compiled code is cached in ``__pycache__`` (``cache=True``), so
only the first run on a machine compiles (seconds); :func:`warm_up` does that.

Element arrays of a chain with ``m`` elements, shared by every kernel:
``G (m, 4, 16)`` the four fixed bases of ``F_e J_e`` (see
``kinematics.ElementKernel``), ``ew (m, 4)`` the columns rot, slide, mult and
offset, and ``src (m,)`` the joint variable of each element. All kernels live
in this one file: numba's cache is invalidated per source file, so a kernel
can never run with a stale copy of a helper it inlined.
"""

from __future__ import annotations

import math
from typing import NamedTuple

import numba
import numpy as np

from .grid import PLAN_BRANCH, PLAN_CONST, PLAN_FOLLOW


class BlockStructure(NamedTuple):
    """Everything :func:`grid_search` needs that depends only on the chain and the block.

    Built once per block by ``backend.NumbaBackend``; numba takes it as one
    typed tuple. ``G, ew, src, T_tail``: the chain's element arrays (module
    docstring); ``blk, lo, hi (k,)``: the block's joints and their limits;
    ``pre_plan, suf_plan (r, 4)``: the trees' plans (:func:`_tree`);
    ``var_slots``: block slot of each tree variable, prefix then suffix order;
    ``n_pre``: prefix variables; ``first, last``: first and last active
    element; ``index``: ``QuadraticModel.index``.
    """

    G: np.ndarray
    ew: np.ndarray
    src: np.ndarray
    T_tail: np.ndarray
    blk: np.ndarray
    lo: np.ndarray
    hi: np.ndarray
    pre_plan: np.ndarray
    suf_plan: np.ndarray
    var_slots: np.ndarray
    n_pre: int
    first: int
    last: int
    index: np.ndarray


@numba.njit(cache=True, nogil=True)
def _element(G, ew, e, v, out, o):
    """``out[o] = F_e J_e(v)`` for element ``e`` at value ``v`` [rad] or [m]."""
    s, c, t = math.sin(v) * ew[e, 0], (1.0 - math.cos(v)) * ew[e, 0], v * ew[e, 1]
    for k in range(12):
        out[o, k // 4, k % 4] = G[e, 0, k] + s * G[e, 1, k] + c * G[e, 2, k] + t * G[e, 3, k]
    out[o, 3, 0], out[o, 3, 1], out[o, 3, 2], out[o, 3, 3] = 0.0, 0.0, 0.0, 1.0


@numba.njit(cache=True, nogil=True)
def _mul(A, a, B, b, out, o):
    """``out[o] = A[a] @ B[b]`` in stacks of ``(4, 4)`` rigid transforms (last row
    ``0 0 0 1``); ``out[o]`` must not be one of the factors."""
    for r in range(3):
        a0, a1, a2 = A[a, r, 0], A[a, r, 1], A[a, r, 2]
        for c in range(4):
            out[o, r, c] = a0 * B[b, 0, c] + a1 * B[b, 1, c] + a2 * B[b, 2, c]
        out[o, r, 3] += A[a, r, 3]
    out[o, 3, 0], out[o, 3, 1], out[o, 3, 2], out[o, 3, 3] = 0.0, 0.0, 0.0, 1.0


@numba.njit(cache=True, nogil=True)
def fk_batch(G, ew, src, T_tail, qs):
    """``(B, n)`` joint values -> ``(B, 4, 4)`` ``T_base_tip`` (mimic elements included)."""
    out, W, tail = np.empty((qs.shape[0], 4, 4)), np.empty((3, 4, 4)), T_tail.reshape((1, 4, 4))
    for b in range(qs.shape[0]):
        t = 0  # W[t]: the product so far, W[2]: the element, W[1 - t]: scratch
        _element(G, ew, 0, qs[b, src[0]] * ew[0, 2] + ew[0, 3], W, t)
        for e in range(1, G.shape[0]):
            _element(G, ew, e, qs[b, src[e]] * ew[e, 2] + ew[e, 3], W, 2)
            _mul(W, t, W, 2, W, 1 - t)
            t = 1 - t
        _mul(W, t, tail, 0, out, b)
    return out


@numba.njit(cache=True, nogil=True)
def pose_errors(T, T_target):
    """``(4, 4)`` tip pose -> (position error [m], orientation error [rad]), as ``measure``."""
    return _errors_of_rows((T[0, 0], T[0, 1], T[0, 2], T[0, 3]),
                           (T[1, 0], T[1, 1], T[1, 2], T[1, 3]),
                           (T[2, 0], T[2, 1], T[2, 2], T[2, 3]), T_target)


@numba.njit(cache=True, nogil=True)
def seed_check(G, ew, src, T_tail, lo, hi, q_in, T_target):
    """The seed ``q_in (n,)`` clamped to ``lo, hi``, and how it meets ``T_target``.

    Returns:
        ``(q (n,), finite, clamped, rigid, position error [m], orientation error
        [rad])``: ``finite`` False if ``q_in`` has a NaN or inf (nothing else is
        then computed); ``clamped`` if clamping changed it; ``rigid`` if
        ``T_target`` passes ``checks.target_problem`` (finite, last row ``0 0 0
        1``, a rotation block); the errors are NaN when it does not.
    """
    q = np.empty_like(q_in)
    finite, clamped, rigid, p_err, o_err = seed_check_into(G, ew, src, T_tail, lo, hi, q_in,
                                                           T_target, q)
    return q, finite, clamped, rigid, p_err, o_err


@numba.njit(cache=True, nogil=True)
def seed_check_into(G, ew, src, T_tail, lo, hi, q_in, T_target, q):
    """:func:`seed_check` with the clamped seed written into ``q (n,)``: ``(finite,
    clamped, rigid, position error, orientation error)``."""
    clamped = False
    for i in range(q_in.shape[0]):
        if not math.isfinite(q_in[i]):
            return False, False, False, math.nan, math.nan
        q[i] = min(max(q_in[i], lo[i]), hi[i])
        clamped = clamped or q[i] != q_in[i]
    p_err, o_err = _seed_errors(G, ew, src, T_tail, q, T_target)
    return True, clamped, math.isfinite(p_err), p_err, o_err


@numba.njit(cache=True, nogil=True)
def _seed_errors(G, ew, src, T_tail, q, T_target):
    """Pose errors of ``q``, or NaN, NaN when ``T_target`` is not a rigid transform."""
    for i in range(4):
        for j in range(4):
            if not math.isfinite(T_target[i, j]):
                return math.nan, math.nan
    for j in range(4):
        if abs(T_target[3, j] - (1.0 if j == 3 else 0.0)) > 1e-9:
            return math.nan, math.nan
    R = T_target
    for i in range(3):
        for j in range(3):
            d = R[0, i] * R[0, j] + R[1, i] * R[1, j] + R[2, i] * R[2, j]
            if abs(d - (1.0 if i == j else 0.0)) > 1e-6:
                return math.nan, math.nan
    det = (R[0, 0] * (R[1, 1] * R[2, 2] - R[1, 2] * R[2, 1])
           - R[0, 1] * (R[1, 0] * R[2, 2] - R[1, 2] * R[2, 0])
           + R[0, 2] * (R[1, 0] * R[2, 1] - R[1, 1] * R[2, 0]))
    if det < 0:
        return math.nan, math.nan
    return tip_errors(G, ew, src, T_tail, q, T_target)


@numba.njit(cache=True, nogil=True)
def _entry(g, k, s, c, t):
    return g[0, k] + s * g[1, k] + c * g[2, k] + t * g[3, k]


@numba.njit(cache=True, nogil=True)
def _row(a0, a1, a2, a3, e):
    """Row ``(a0, a1, a2, a3)`` of a rigid transform times the rigid transform whose top
    three rows are ``e`` (12 values, row-major), as :func:`_mul` rounds it."""
    return (a0 * e[0] + a1 * e[4] + a2 * e[8], a0 * e[1] + a1 * e[5] + a2 * e[9],
            a0 * e[2] + a1 * e[6] + a2 * e[10], a0 * e[3] + a1 * e[7] + a2 * e[11] + a3)


@numba.njit(cache=True, nogil=True)
def tip_errors(G, ew, src, T_tail, q, T_target):
    """``pose_errors(fk_batch(..., q[None])[0], T_target)`` for one ``q (n,)``, with the
    product in registers: no arrays, about 2.5x faster on a 7-joint arm (the same rounding)."""
    r0, r1, r2 = (1.0, 0.0, 0.0, 0.0), (0.0, 1.0, 0.0, 0.0), (0.0, 0.0, 1.0, 0.0)
    for e in range(G.shape[0]):
        v = q[src[e]] * ew[e, 2] + ew[e, 3]
        s, c, t, g = math.sin(v) * ew[e, 0], (1.0 - math.cos(v)) * ew[e, 0], v * ew[e, 1], G[e]
        m = (_entry(g, 0, s, c, t), _entry(g, 1, s, c, t), _entry(g, 2, s, c, t),
             _entry(g, 3, s, c, t), _entry(g, 4, s, c, t), _entry(g, 5, s, c, t),
             _entry(g, 6, s, c, t), _entry(g, 7, s, c, t), _entry(g, 8, s, c, t),
             _entry(g, 9, s, c, t), _entry(g, 10, s, c, t), _entry(g, 11, s, c, t))
        r0, r1, r2 = _row(*r0, m), _row(*r1, m), _row(*r2, m)
    a = T_tail
    m = (a[0, 0], a[0, 1], a[0, 2], a[0, 3], a[1, 0], a[1, 1], a[1, 2], a[1, 3],
         a[2, 0], a[2, 1], a[2, 2], a[2, 3])
    r0, r1, r2 = _row(*r0, m), _row(*r1, m), _row(*r2, m)
    return _errors_of_rows(r0, r1, r2, T_target)


@numba.njit(cache=True, nogil=True)
def _errors_of_rows(r0, r1, r2, b):
    """(position error [m], orientation error [rad]) of the tip whose top rows are ``r0,
    r1, r2`` against ``b`` (4, 4): the one formula, for :func:`pose_errors` and
    :func:`tip_errors`."""
    d2 = (r0[3] - b[0, 3]) ** 2 + (r1[3] - b[1, 3]) ** 2 + (r2[3] - b[2, 3]) ** 2

    def m(i, j):  # (R_tip^T R_target)[i, j]
        return r0[i] * b[0, j] + r1[i] * b[1, j] + r2[i] * b[2, j]

    vee = math.sqrt((m(2, 1) - m(1, 2)) ** 2 + (m(0, 2) - m(2, 0)) ** 2
                    + (m(1, 0) - m(0, 1)) ** 2)
    return math.sqrt(d2), math.atan2(0.5 * vee, 0.5 * (m(0, 0) + m(1, 1) + m(2, 2) - 1.0))


@numba.njit(cache=True, nogil=True)
def evaluate(G, ew, src, T_tail, qs, T_target, w_pos, w_ang, paper):
    """FK and pose error of a batch, as ``Problem.evaluate`` without posture terms.

    Returns:
        ``(T (B, 4, 4), total (B,))`` with ``total = w_pos |e|^2`` (``|e|`` if
        ``paper``) ``+ w_ang (2 - x_E . x_T - y_E . y_T)``.
    """
    T = fk_batch(G, ew, src, T_tail, qs)
    total = np.empty(qs.shape[0])
    for b in range(qs.shape[0]):
        d2 = 0.0
        for i in range(3):
            d2 += (T[b, i, 3] - T_target[i, 3]) ** 2
        total[b] = w_pos * (math.sqrt(d2) if paper else d2)
        if w_ang != 0.0:
            dot = 0.0
            for i in range(3):
                dot += T[b, i, 0] * T_target[i, 0] + T[b, i, 1] * T_target[i, 1]
            total[b] += w_ang * (2.0 - dot)
    return T, total


@numba.njit(cache=True, nogil=True)
def _tree(G, ew, end, plan, tv, vals, size, forward):
    """All ``size`` variants ``(size, 4, 4)`` of a prefix (``end @ ...``) or suffix
    (``... @ end``) tree; ``end`` is ``(1, 4, 4)``.

    ``plan`` rows are ``(kind, element, column, slot)``: ``PLAN_CONST``
    multiplies the element at ``vals``, ``PLAN_BRANCH`` branches on its three
    test values from ``tv[slot]`` (forward: newest digit fastest; backward:
    slowest), ``PLAN_FOLLOW`` follows the digit of the earlier variable
    ``column`` (a mimic element).
    """
    cur, nxt, A = np.empty((size, 4, 4)), np.empty((size, 4, 4)), np.empty((3, 4, 4))
    cur[0] = end[0]
    N, branches = 1, 0
    for r in range(plan.shape[0]):
        kind, e, col, slot = plan[r, 0], plan[r, 1], plan[r, 2], plan[r, 3]
        const, branch = kind == PLAN_CONST, kind == PLAN_BRANCH
        for d in range(1 if const else 3):
            _element(G, ew, e, vals[e] if const else tv[slot, d] * ew[e, 2] + ew[e, 3], A, d)
        p = (3 ** (branches - 1 - col) if forward else 3 ** col) if kind == PLAN_FOLLOW else 1
        for i in range(N):
            for d in range(3 if branch else 1):
                x = d if branch else (0 if const else (i // p) % 3)
                o = (3 * i + d if forward else d * N + i) if branch else i
                if forward:
                    _mul(cur, i, A, x, nxt, o)
                else:
                    _mul(A, x, cur, i, nxt, o)
        if branch:
            N, branches = 3 * N, branches + 1
        cur, nxt = nxt, cur
    return cur


# model_step.FAR_MODEL_STEPS, here so that numba's cache of this file sees it
# (test_core_model_step checks that both are equal).
FAR_MODEL_STEPS = 8.0


@numba.njit(cache=True, nogil=True)
def _model_step(E, index, tv, max_steps, damping):
    """Move ``u (k,)`` [steps] to the minimum of the quadratic through the grid values
    ``E[index]``, as ``QuadraticModel.step`` (``damping``: ``MODEL_DAMPING``, the largest
    relative damping, see ``model_step.damping``; ``max_steps``: ``MAX_MODEL_STEPS``, see
    ``model_step.move_cap``); ``ok`` False when it has none."""
    k, e = tv.shape[0], E[index]
    top_damping, damping = damping, min(damping, math.sqrt(max(e[0], 0.0)))  # .damping
    p, t = k * (k - 1) // 2, 2 * k + 1
    H, g, u = np.empty((k, k)), np.empty(k), np.zeros(k)
    for i in range(k):
        g[i] = -0.5 * (e[1 + i] - e[1 + k + i])
        H[i, i] = e[1 + i] - 2.0 * e[0] + e[1 + k + i]
        for j in range(i + 1, k):
            H[i, j] = H[j, i] = 0.25 * (e[t] - e[t + p] - e[t + 2 * p] + e[t + 3 * p])
            t += 1
    free = 0
    for i in range(k):  # a joint clamped at a limit is held: u_i = 0
        if tv[i, 0] < tv[i, 1] and tv[i, 1] < tv[i, 2]:
            free += 1
            if not H[i, i] > 0.0:
                return u, False
        else:
            H[i, :], H[:, i], H[i, i], g[i] = 0.0, 0.0, 1.0, 0.0
    if free == 0:
        return u, False
    top = 0.0
    for i in range(k):
        if tv[i, 0] < tv[i, 1] and tv[i, 1] < tv[i, 2]:
            top = max(top, H[i, i])
    for i in range(k):
        if tv[i, 0] < tv[i, 1] and tv[i, 1] < tv[i, 2]:
            H[i, i] += damping * top
    for c in range(k):  # Gaussian elimination with partial pivoting
        piv = c + np.argmax(np.abs(H[c:, c]))
        if H[piv, c] == 0.0:
            return u, False
        for j in range(k):
            H[c, j], H[piv, j] = H[piv, j], H[c, j]
        g[c], g[piv] = g[piv], g[c]
        for r in range(c + 1, k):
            f = H[r, c] / H[c, c]
            for j in range(c, k):
                H[r, j] -= f * H[c, j]
            g[r] -= f * g[c]
    for c in range(k - 1, -1, -1):
        u[c] = g[c]
        for j in range(c + 1, k):
            u[c] -= H[c, j] * u[j]
        u[c] /= H[c, c]
    if not np.all(np.isfinite(u)):
        return np.zeros(k), False
    top = np.max(np.abs(u))
    cap = max_steps  # model_step.move_cap
    if damping > 0.0:
        cap = min(max_steps, FAR_MODEL_STEPS * math.sqrt(top_damping / damping))
    if top > cap:  # shortened along its direction, as QuadraticModel.step
        u *= cap / top
    return u, True


@numba.njit(cache=True, nogil=True)
def _digit(i, c, n_pre):
    """Digit (0, 1, 2 for -, 0, +) of variable column ``c`` in variant ``i`` of the
    prefix tree (``c < n_pre``; newest fastest) or the suffix tree (newest slowest)."""
    return (i // 3 ** (n_pre - 1 - c)) % 3 if c < n_pre else (i // 3 ** (c - n_pre)) % 3


@numba.njit(cache=True, nogil=True)
def _pair_errors(P, S, T_target, w_pos, w_ang, paper, reg_p, reg_s):
    """``(Np * Ns,)`` errors of every (prefix, suffix) pair, prefix-major, as
    ``grid._pair_errors`` (plus the posture terms of each side)."""
    n_s = S.shape[0]
    fs = np.empty((10, n_s))  # rows: s, x, y of the suffixes, and |s|^2
    for j in range(n_s):
        for c in range(3):
            fs[c, j], fs[3 + c, j], fs[6 + c, j] = S[j, c, 3], S[j, c, 0], S[j, c, 1]
        fs[9, j] = fs[0, j] ** 2 + fs[1, j] ** 2 + fs[2, j] ** 2
    E, fp = np.empty(P.shape[0] * n_s), np.empty(9)
    for i in range(P.shape[0]):
        base = 0.0
        for c in range(9):  # R^T d, R^T x_T, R^T y_T
            fp[c] = 0.0
        for r in range(3):
            d = P[i, r, 3] - T_target[r, 3]
            base += d * d
            for c in range(3):
                fp[c] += d * P[i, r, c]
                fp[3 + c] += T_target[r, 0] * P[i, r, c]
                fp[6 + c] += T_target[r, 1] * P[i, r, c]
        if not paper:  # feats_pre of grid._pair_errors
            for c in range(9):
                fp[c] *= 2.0 * w_pos if c < 3 else -w_ang
        a = w_pos * base + 2.0 * w_ang
        for j in range(n_s):
            if paper:
                ds = fp[0] * fs[0, j] + fp[1] * fs[1, j] + fp[2] * fs[2, j]
                err = w_pos * math.sqrt(max(base + fs[9, j] + 2.0 * ds, 0.0))
                if w_ang != 0.0:
                    err += w_ang * (2.0 - (fp[3] * fs[3, j] + fp[4] * fs[4, j] + fp[5] * fs[5, j])
                                    - (fp[6] * fs[6, j] + fp[7] * fs[7, j] + fp[8] * fs[8, j]))
            else:
                dot = 0.0
                for c in range(9):
                    dot += fp[c] * fs[c, j]
                err = (a + w_pos * fs[9, j]) + dot
            E[i * n_s + j] = err + reg_p[i] + reg_s[j]
    return E


@numba.njit(cache=True, nogil=True)
def grid_search(st, q, step, T_target, w_pos, w_ang, paper, reg, model, max_steps, damping):
    """``BlockGrid.search_numpy`` in one call.

    Args:
        st: the block's :class:`BlockStructure`.
        q, step: ``(n,)`` joints and steps; ``T_target (4, 4)``.
        reg: ``(k, 3)`` posture term of each joint at its three test values.

    Returns:
        ``(q_best (n,), e_best, q_model (n,), has_model)``.
    """
    G, ew, src, T_tail, blk, lo, hi = st.G, st.ew, st.src, st.T_tail, st.blk, st.lo, st.hi
    var_slots, n_pre, first, last = st.var_slots, st.n_pre, st.first, st.last
    k, m, n_vars = blk.shape[0], G.shape[0], var_slots.shape[0]
    tv = np.empty((k, 3))  # clamped test values q - step, q, q + step
    for s in range(k):
        for d in range(3):
            tv[s, d] = min(max(q[blk[s]] + (d - 1.0) * step[blk[s]], lo[s]), hi[s])
    vals = np.empty(m)
    for e in range(m):
        vals[e] = q[src[e]] * ew[e, 2] + ew[e, 3]
    W = np.empty((2, 4, 4))  # the element, scratch
    left, right = np.eye(4).reshape((1, 4, 4)), T_tail.copy().reshape((1, 4, 4))
    for e in range(first):
        _element(G, ew, e, vals[e], W, 0)
        _mul(left, 0, W, 0, W, 1)
        left[0] = W[1]
    for e in range(m - 1, last, -1):
        _element(G, ew, e, vals[e], W, 0)
        _mul(W, 0, right, 0, W, 1)
        right[0] = W[1]
    n_p, n_s = 3 ** n_pre, 3 ** (n_vars - n_pre)
    P = _tree(G, ew, left, st.pre_plan, tv, vals, n_p, True)
    S = _tree(G, ew, right, st.suf_plan, tv, vals, n_s, False)
    reg_p, reg_s = np.zeros(n_p), np.zeros(n_s)
    for c in range(n_vars):
        side = reg_p if c < n_pre else reg_s
        for i in range(side.shape[0]):
            side[i] += reg[var_slots[c], _digit(i, c, n_pre)]
    E = _pair_errors(P, S, T_target, w_pos, w_ang, paper, reg_p, reg_s)
    best = np.argmin(E)
    q_best, q_model = q.copy(), q.copy()
    for c in range(n_vars):
        i = best // n_s if c < n_pre else best % n_s
        q_best[blk[var_slots[c]]] = tv[var_slots[c], _digit(i, c, n_pre)]
    if not model:
        return q_best, E[best], q_model, False
    u, ok = _model_step(E, st.index, tv, max_steps, damping)
    for j in range(k):
        q_model[blk[j]] = min(max(q[blk[j]] + u[j] * step[blk[j]], lo[j]), hi[j])
    return q_best, E[best], q_model, ok


# Columns of a block's row in the packed sweeps (``compiled.pack_sweeps``).
(SW_PART, SW_BLK, SW_K, SW_PRE, SW_NPRE_ROWS, SW_SUF, SW_NSUF_ROWS, SW_SLOTS, SW_NVARS,
 SW_NPRE, SW_FIRST, SW_LAST, SW_INDEX, SW_NINDEX, SW_BOUNDS) = range(15)
SWEEP_COLS = 15
RULE_SIZE = 9  # entries of descend's ``rule``


@numba.njit(cache=True, nogil=True)
def _block(st, sweeps, b):
    """The :class:`BlockStructure` of packed block ``b`` (views, no copies)."""
    meta, ints, bounds = sweeps
    r = meta[b]
    k, blk0, b0 = r[SW_K], r[SW_BLK], r[SW_BOUNDS]
    pre = ints[r[SW_PRE]:r[SW_PRE] + 4 * r[SW_NPRE_ROWS]].reshape((r[SW_NPRE_ROWS], 4))
    suf = ints[r[SW_SUF]:r[SW_SUF] + 4 * r[SW_NSUF_ROWS]].reshape((r[SW_NSUF_ROWS], 4))
    return BlockStructure(st.G, st.ew, st.src, st.T_tail, ints[blk0:blk0 + k],
                          bounds[0, b0:b0 + k], bounds[1, b0:b0 + k], pre, suf,
                          ints[r[SW_SLOTS]:r[SW_SLOTS] + r[SW_NVARS]], r[SW_NPRE],
                          r[SW_FIRST], r[SW_LAST],
                          ints[r[SW_INDEX]:r[SW_INDEX] + r[SW_NINDEX]])


@numba.njit(cache=True, nogil=True)
def _sweep(st, sweeps, part, q, step, T_target, w_pos, w_ang, paper, model, max_steps,
           damping):
    """``solver._sweep`` over the blocks of partition ``part``: each block's best
    combination (or its model step, when that has the lower error) starts the next."""
    meta = sweeps[0]
    for b in range(meta.shape[0]):
        if meta[b, SW_PART] != part:
            continue
        bst = _block(st, sweeps, b)
        reg = np.zeros((meta[b, SW_K], 3))
        q_best, _, q_model, ok = grid_search(bst, q, step, T_target, w_pos, w_ang, paper,
                                             reg, model, max_steps, damping)
        q = q_best
        if model and ok:
            pair = np.empty((2, q.shape[0]))
            pair[0], pair[1] = q_best, q_model
            errs = evaluate(st.G, st.ew, st.src, st.T_tail, pair, T_target, w_pos, w_ang,
                            paper)[1]
            q = q_model if errs[1] < errs[0] else q_best
    return q


@numba.njit(cache=True, nogil=True)
def descend(st, lo, hi, sliding, q, err, p_err, o_err, T_target, w_pos, w_ang, paper,
            pos_tol, ori_tol, position_only, rule, max_it, model, pattern, max_steps, damping,
            pattern_cap, gains, lags, step_reduction, sweeps):
    """Steps 4-7 of Algorithm 1 in one call, as ``BlindSearchSolver._descend`` without
    posture terms (``solver._descend`` is the reference).

    Args:
        st: the :class:`BlockStructure` of the whole chain (one block), or of any
            block when ``sweeps`` has blocks (then only its chain arrays are used).
        lo, hi, sliding: ``(n,)`` limits and the sliding-joint mask.
        q, err, p_err, o_err: the start, its total error and its pose errors.
        rule: ``(auto (1.0 or 0.0), step_gain, k, rotary_step, sliding_step, length,
            stall window [iterations], stall progress, stall band)``: the step rule, and
            the stop of a stalled descent (``solver._descend``): outside ``band`` times
            the tolerances, an error that fell by less than the fraction ``progress``
            over the last ``window`` iterations.
        max_it: iterations allowed (``min(cmax, budget left)``).
        gains, lags: the pattern gains and lags.
        sweeps: ``(meta (b, SWEEP_COLS), ints, bounds (2, K))``: the blocks of the
            alternating partitions of a long chain, packed by ``compiled.pack_sweeps``
            (no rows: one block, ``st``); iteration ``c`` sweeps partition
            ``c % partitions``, as ``solver._sweep``.

    Returns:
        ``(q, err, p_err, o_err, iterations)``.
    """
    n = q.shape[0]
    G, ew, src, T_tail = st.G, st.ew, st.src, st.T_tail
    history = np.empty((max_it + 1, n))
    history[0] = q
    h_len, scale, used = 1, 1.0, 0
    step = np.empty(n)
    n_lags, n_gains = lags.shape[0], gains.shape[0]
    cand = np.empty((2 + n_lags * n_gains, n))
    reg = np.zeros((st.blk.shape[0], 3))
    n_blocks = sweeps[0].shape[0]
    n_parts = 1 if n_blocks == 0 else sweeps[0][n_blocks - 1, 0] + 1
    q_model = q
    window, progress, band = int(rule[6]), rule[7], rule[8]
    err_at = np.empty(max_it + 1)  # err_at[c]: the error before iteration c
    for c in range(max_it):
        if p_err <= pos_tol and (position_only or o_err <= ori_tol):
            break
        err_at[c] = err
        if c >= window and err > (1.0 - progress) * err_at[c - window] and not (
                p_err <= band * pos_tol and (position_only or o_err <= band * ori_tol)):
            break  # stalled far from the tolerances: a local minimum
        o = 0.0 if position_only else o_err
        if rule[0] > 0.0:
            e = p_err / rule[5]  # as solver._step (not hypot: its last bit differs)
            delta = rule[1] * math.sqrt(e * e + o * o)
            rot, slide = min(delta, rule[3]), min(delta * rule[5], rule[4])
        else:
            e = p_err + rule[5] * o
            rot, slide = min(rule[2] * e, rule[3]), min(e, rule[4])
        smax = 0.0
        for j in range(n):
            step[j] = (slide if sliding[j] else rot) * scale
            smax = max(smax, step[j])
        if smax < 1e-14:
            break
        used += 1
        if n_blocks == 0:
            q_try, _, q_model, has_model = grid_search(st, q, step, T_target, w_pos, w_ang,
                                                       paper, reg, model, max_steps, damping)
        else:
            q_try = _sweep(st, sweeps, c % n_parts, q, step, T_target, w_pos, w_ang, paper,
                           model, max_steps, damping)
            has_model = False
        m = 1
        cand[0] = q_try
        if pattern:
            for a in range(n_lags):
                if h_len < lags[a]:
                    continue
                anchor = history[h_len - lags[a]]
                for g in range(n_gains):
                    for j in range(n):
                        cap = pattern_cap * step[j]
                        ext = min(max(gains[g] * (q_try[j] - anchor[j]), -cap), cap)
                        cand[m, j] = min(max(q_try[j] + ext, lo[j]), hi[j])
                    m += 1
        if model and has_model:
            cand[m] = q_model
            m += 1
        T_tips, errs = evaluate(G, ew, src, T_tail, cand[:m], T_target, w_pos, w_ang, paper)
        k = np.argmin(errs)
        if errs[k] < err:
            q, err = cand[k].copy(), errs[k]
            p_err, o_err = pose_errors(T_tips[k], T_target)
            history[h_len] = q
            h_len += 1
            scale = min(1.0, scale / step_reduction)
        else:
            scale *= step_reduction
    return q, err, p_err, o_err, used


# ---------------------------------------------------------------------- Python side
def chain_arrays(chain) -> tuple:
    """The element arrays ``(G, ew, src, T_tail)`` of a ``Chain`` (``Chain.element_arrays``)."""
    return chain.element_arrays()


def warm_up() -> None:
    """Compile every kernel, or load it from the cache: one call each on a 1-joint chain.

    ``backend.compiled_kernels`` calls this once per process, so that solver
    construction, not a solve's time budget, pays for it (cached: about 0.3 s;
    first run on a machine: seconds).
    """
    G, ew, src = np.zeros((1, 4, 16)), np.array([[1.0, 0.0, 1.0, 0.0]]), np.zeros(1, np.int64)
    eye, q = np.eye(4), np.zeros(1)
    fk_batch(G, ew, src, eye, q[None])
    evaluate(G, ew, src, eye, q[None], eye, 1.0, 1.0, False)
    pose_errors(eye, eye)
    seed_check(G, ew, src, eye, q - 1.0, q + 1.0, q, eye)
    plan = np.array([[PLAN_BRANCH, 0, 0, 0]], dtype=np.int64)
    s = BlockStructure(G, ew, src, eye, src, q - 1.0, q + 1.0, plan[:0], plan, src, 0, 0, 0,
                       np.array([1, 2, 0], dtype=np.int64))
    grid_search(s, q, q + 0.1, eye, 1.0, 1.0, False, np.zeros((1, 3)), True, 8.0, 2e-3)
    rule = np.array([1.0, 0.5, 3.49, 0.3, 0.1, 1.0, 20.0, 1e-3, 10.0])
    descend(s, q - 1.0, q + 1.0, np.zeros(1, np.bool_), q.copy(), 1.0, 1.0, 1.0, eye, 1.0, 1.0,
            False, 1e-5, 1e-4, False, rule, 2, True, True, 8.0, 2e-3, 64.0,
            np.array([1.0, 2.0]), np.array([1, 2], dtype=np.int64), 0.35, no_sweeps())
    meta = np.zeros((1, SWEEP_COLS), np.int64)
    meta[0, SW_K], meta[0, SW_NSUF_ROWS], meta[0, SW_SLOTS], meta[0, SW_NVARS] = 1, 1, 5, 1
    meta[0, SW_SUF], meta[0, SW_INDEX], meta[0, SW_NINDEX] = 1, 6, 3
    ints = np.array([0, PLAN_BRANCH, 0, 0, 0, 0, 1, 2, 0], np.int64)
    descend(s, q - 1.0, q + 1.0, np.zeros(1, np.bool_), q.copy(), 1.0, 1.0, 1.0, eye, 1.0, 1.0,
            False, 1e-5, 1e-4, False, rule, 2, True, True, 8.0, 2e-3, 64.0,
            np.array([1.0, 2.0]), np.array([1, 2], dtype=np.int64), 0.35,
            (meta, ints, np.array([[-1.0], [1.0]])))


def no_sweeps():
    """The ``sweeps`` argument of :func:`descend` for one block: no rows."""
    return (np.zeros((0, SWEEP_COLS), np.int64), np.zeros(0, np.int64), np.zeros((2, 0)))
