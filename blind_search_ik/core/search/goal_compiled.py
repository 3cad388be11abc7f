"""The goal search's descent compiled (numba): FK of the link frames, the terms' compiled
forms called through one function type, the block grids and pattern moves in one call.

The same search as :class:`~.goal_search.GoalSearch` (whose restarts it keeps), up to
rounding. A goal uses it when numba is on and every term has a compiled form.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit, typed

from ..goals.compiled import FUNCTION_TYPE, affine, element
from .far import RESUME_BAND
from .problem import Budget
from .goal_search import STALL_PROGRESS, STALL_WINDOW, GoalSearch

_LAGS = np.array([1, 2, 4, 8], dtype=np.int64)
_CAP = 64.0  # the solver's PATTERN_CAP


def compiled_terms(bound):
    """``(functions, params, param offsets, error offsets, hard flags)`` of a bound goal's
    compiled forms, or None when a term has none (the goal then runs on numpy)."""
    fns, params, poffs, eoffs, hard = [], [], [0], [0], []
    for t in bound.terms:
        try:
            fn, p = t.compiled()
        except NotImplementedError:
            return None
        fns.append(fn)
        params.append(np.asarray(p, dtype=np.float64))
        poffs.append(poffs[-1] + len(p))
        eoffs.append(eoffs[-1] + len(t.parts) if t.hard else eoffs[-1])
        hard.append(t.hard)
    return (_function_list(tuple(fns)), np.ascontiguousarray(np.concatenate(params)),
            np.array(poffs, np.int64),
            np.array(eoffs, np.int64), np.array(hard, np.bool_))


@njit(cache=True)
def _function_list(fns):
    """A typed List of the term kernels of the tuple ``fns`` (one function type).

    Built in a cached compiled function: appending to a typed List from Python compiles
    its methods again in every process (about a second), this loads from numba's cache
    (one version per number of terms)."""
    out = typed.List.empty_list(FUNCTION_TYPE)
    for i in range(len(fns)):
        out.append(fns[i])
    return out


_LOADED: list = []
# Goals of up to this many terms find their typed List's code in the cache after the
# warm-up (preload): a longer goal compiles it once (a second or two), then it is cached.
PRELOADED_TERMS = 6


def preload(solver) -> None:
    """Compile or load the descent and every built-in term kernel once per process (a
    short goal solve on a one-link view of ``solver``'s chain), so that no budget pays
    for it."""
    if _LOADED:
        return
    from ..goals import Goal, build_term
    ch = solver.chain
    T = ch.fk(ch.mid)
    goal = Goal([build_term(kind, **fields) for kind, fields in (
        ("pose", dict(target=T)), ("position", dict(point=T[:3, 3])),
        ("free_axis", dict(target=T, axis=[0, 0, 1])), ("axis_bounds", dict(target=T)),
        ("look_at", dict(point=[1.0, 0, 0], axis=[0, 0, 1])),
        ("plane", dict(point=[0, 0, 0], normal=[0, 0, 1])),
        ("line", dict(point=[0, 0, 0], direction=[1, 0, 0])), ("posture", {}),
        ("displacement", {}), ("limit_margin", {}))])
    bound = goal.bind(ch, 1e-5, 1e-4, solver.length, solver.q_preferred, solver.joint_scale)
    forms = compiled_terms(bound)
    CompiledGoalSearch(solver, bound, forms)
    kernels = tuple(t.compiled()[0] for t in bound.terms)  # a tuple: no typed List in Python
    for k in range(1, PRELOADED_TERMS + 1):
        _function_list(kernels[:k])
    _LOADED.append(True)


class CompiledGoalSearch(GoalSearch):
    """:class:`GoalSearch` with :meth:`descend` in one compiled call."""

    def __init__(self, solver, goal, forms):
        super().__init__(solver, goal)
        ch, cfg = solver.chain, self.cfg
        self.forms = forms
        G, ew, src, _ = solver.backend._arrays  # the compiled backend's chain arrays
        needed = np.zeros(len(ch.link_names), np.bool_)
        for t in goal.terms:
            needed[t.links_read()] = True
        self.chain_args = (G, ew, src, np.array(ch.link_element, np.int64),
                           np.ascontiguousarray(ch.link_offset), needed)
        self.limits = (np.array(ch.lower, float), np.array(ch.upper, float),
                       np.array(self.sliding, np.bool_))
        self.rule = np.array([cfg.step_gain, cfg.rotary_step, cfg.sliding_step, solver.length,
                              cfg.step_reduction, STALL_WINDOW, STALL_PROGRESS, RESUME_BAND,
                              _CAP, 1.0 if cfg.pattern_moves else 0.0])
        self.block_cuts = np.array([b[0] for b in self.blocks] + [ch.n], np.int64)
        if not _LOADED:  # compile or load, outside a budget
            self.descend(ch.mid, ch.mid, Budget(0, math.inf))

    def descend(self, q, seed, budget, soft: bool = True):
        max_it = 0 if budget.spent() else min(self.cfg.cmax, budget.left)
        q, cost, E, used = descend(*self.forms, np.ascontiguousarray(self.tol, dtype=float),
                                   np.ascontiguousarray(self.scales, dtype=float),
                                   *self.chain_args, *self.limits, self.rule, self.block_cuts,
                                   _LAGS, np.array(q, dtype=float), np.array(seed, dtype=float),
                                   int(max_it), bool(soft))
        budget.left -= used
        budget.used += used
        return q, cost, E


@njit(cache=True, nogil=True)
def links_from(C, link_el, link_off, needed, T):
    """The needed link frames into ``T`` from the cumulative products ``C``."""
    for i in range(link_el.shape[0]):
        if needed[i]:
            affine(C[link_el[i] + 1], link_off[i], T[i])


@njit(cache=True, nogil=True)
def terms_cost(fns, params, poffs, eoffs, hard, T, q, seed, soft, E, bound):
    """The terms' summed cost at link frames ``T``; the hard errors into ``E``.

    Every term's cost is >= 0: once the sum reaches ``bound`` the later terms are not
    computed (the sum so far is returned, and ``E`` is left partly written), so a
    candidate that cannot beat the best so far skips the costly terms (clearance)."""
    cost = 0.0
    for i in range(len(fns)):
        if soft or hard[i]:
            cost += fns[i](T, q, seed, params[poffs[i]:poffs[i + 1]], E[eoffs[i]:eoffs[i + 1]])
            if cost >= bound:
                return cost
    return cost


@njit(cache=True, nogil=True)
def total(fns, params, poffs, eoffs, hard, chain, q, seed, soft, C, M, T, E,
          bound=math.inf):
    """The goal's cost at ``q`` (FK of every element); its hard errors into ``E`` (see
    :func:`terms_cost` for ``bound``)."""
    G, ew, src, link_el, link_off, needed = chain
    for e in range(G.shape[0]):
        element(G, ew, e, ew[e, 2] * q[src[e]] + ew[e, 3], M)
        affine(C[e], M, C[e + 1])
    links_from(C, link_el, link_off, needed, T)
    return terms_cost(fns, params, poffs, eoffs, hard, T, q, seed, soft, E, bound)


@njit(cache=True, nogil=True)
def block_search(fns, params, poffs, eoffs, hard, chain, first_e, lo, hi, a, z, step, q,
                 seed, soft, c_best, C, Mv, T, E, vals, dig, cand, q_best):
    """The best of the 3^(z - a) - 1 combinations of joints ``a..z-1`` around ``q`` into
    ``q_best`` (left as it is when none beats ``c_best``); returns its cost.

    Odometer order, the last joint fastest: a candidate recomputes the products from
    the first element its changed joints drive (``first_e``), with the 3 element
    matrices of each joint's values computed once.
    """
    G, ew, src, link_el, link_off, needed = chain
    n, m = q.shape[0], G.shape[0]
    for j in range(n):
        vals[j, 0] = q[j]
        vals[j, 1] = min(max(q[j] + step[j], lo[j]), hi[j])
        vals[j, 2] = min(max(q[j] - step[j], lo[j]), hi[j])
        dig[j] = 0
        cand[j] = q[j]
    for e in range(m):
        j = src[e]
        for d in range(3 if a <= j < z else 1):
            element(G, ew, e, ew[e, 2] * vals[j, d] + ew[e, 3], Mv[e, d])
        affine(C[e], Mv[e, 0], C[e + 1])
    for code in range(1, 3 ** (z - a)):
        j = z - 1
        while True:
            dig[j] += 1
            if dig[j] == 3:
                dig[j] = 0
                cand[j] = vals[j, 0]
                j -= 1
            else:
                cand[j] = vals[j, dig[j]]
                break
        for e in range(first_e[j], m):
            affine(C[e], Mv[e, dig[src[e]]], C[e + 1])
        links_from(C, link_el, link_off, needed, T)
        c = terms_cost(fns, params, poffs, eoffs, hard, T, cand, seed, soft, E, c_best)
        if c < c_best:
            c_best = c
            q_best[:] = cand
    return c_best


@njit(cache=True, nogil=True)
def _met(E, tol, band):
    for p in range(E.shape[0]):
        if not E[p] <= band * tol[p]:
            return False
    return True


@njit(cache=True, nogil=True)
def _step(E, scales, rule, sliding, scale, out):
    h = 0.0
    for p in range(E.shape[0]):
        h += (E[p] / scales[p]) ** 2
    delta = rule[0] * math.sqrt(h) if E.shape[0] else rule[1]
    for j in range(out.shape[0]):
        out[j] = scale * (min(delta * rule[3], rule[2]) if sliding[j] else min(delta, rule[1]))


@njit(cache=True, nogil=True)
def scratch(G, link_el, P):
    """The work arrays of one goal-cost evaluation: ``C`` (m + 1, 4, 4) the chain's running
    products (identities), ``M`` (4, 4), ``T`` (links, 4, 4) the link poses (bottom row
    set), ``E`` and ``E_try`` (P,) the hard terms' errors."""
    C = np.zeros((G.shape[0] + 1, 4, 4))
    for k in range(4):
        C[:, k, k] = 1.0
    M, T = np.zeros((4, 4)), np.zeros((link_el.shape[0], 4, 4))
    for i in range(T.shape[0]):
        T[i, 3, 3] = 1.0
    return C, M, T, np.zeros(P), np.zeros(P)


@njit(cache=True, nogil=True)
def descend(fns, params, poffs, eoffs, hard, tol, scales, G, ew, src, link_el, link_off,
            needed, lo, hi, sliding, rule, cuts, lags, q, seed, max_it, soft):
    """One descent of :meth:`GoalSearch.descend`; returns ``(q, cost, E, iterations)``."""
    chain = (G, ew, src, link_el, link_off, needed)
    n, P, H = q.shape[0], tol.shape[0], 9
    C, M, T, E, E_try = scratch(G, link_el, P)
    m = G.shape[0]
    Mv, vals, dig = np.zeros((m, 3, 4, 4)), np.empty((n, 3)), np.zeros(n, np.int64)
    first_e = np.full(n, m, np.int64)  # the first element driven by joint j or a later one
    for e in range(m - 1, -1, -1):
        for j in range(src[e] + 1):
            first_e[j] = e
    cost = total(fns, params, poffs, eoffs, hard, chain, q, seed, soft, C, M, T, E)
    hist = np.empty((H, n))  # ring of the last accepted points
    hist[0], n_hist = q, 1
    cost_at = np.empty(max_it + 1)
    step, cand, q_try, best = np.empty(n), np.empty(n), np.empty(n), np.empty(n)
    scale, used = 1.0, 0
    for c in range(max_it):
        if _met(E, tol, 1.0):
            break
        cost_at[c] = cost
        if c >= rule[5] and cost > (1.0 - rule[6]) * cost_at[c - int(rule[5])] and \
                not _met(E, tol, rule[7]):
            break
        _step(E, scales, rule, sliding, scale, step)
        if step.max() < 1e-14:
            break
        used += 1
        q_try[:] = q
        c_try = cost
        for b in range(cuts.shape[0] - 1):  # each block from the previous block's winner
            best[:] = q_try
            c_try = block_search(fns, params, poffs, eoffs, hard, chain, first_e, lo, hi,
                                 cuts[b], cuts[b + 1], step, best, seed, soft, c_try, C, Mv,
                                 T, E_try, vals, dig, cand, q_try)
        # the best of the grid and of its pattern moves
        k_cost, k_q = c_try, q_try.copy()
        if rule[9] > 0.0:
            for li in range(lags.shape[0]):
                lag = lags[li]
                if n_hist < lag:
                    break
                anchor = hist[(n_hist - lag) % H]
                for g in range(lags.shape[0]):
                    gain = float(lags[g])
                    for j in range(n):
                        mv = gain * (q_try[j] - anchor[j])
                        cap = rule[8] * step[j]
                        mv = min(max(mv, -cap), cap)
                        cand[j] = min(max(q_try[j] + mv, lo[j]), hi[j])
                    e = total(fns, params, poffs, eoffs, hard, chain, cand, seed, soft, C, M, T,
                              E_try, k_cost)
                    if e < k_cost:
                        k_cost, k_q = e, cand.copy()
        if k_cost < cost:
            q = k_q
            cost = total(fns, params, poffs, eoffs, hard, chain, q, seed, soft, C, M, T, E)
            hist[n_hist % H] = q
            n_hist += 1
            scale = min(1.0, scale / rule[4])
        else:
            scale *= rule[4]
    return q, cost, E, used
