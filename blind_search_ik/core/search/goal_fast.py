"""A goal solve's fixed costs in one compiled call each: the link frames at one
configuration (for the nearest pose) and the terms' errors there (for the report).

Both use the terms' compiled forms (:meth:`~blind_search_ik.core.goals.term.Term.compiled`)
and the chain arrays of the compiled backend; the terms' kernels are gathered into a
typed List once per tuple of kernels (:func:`function_list`). Needs numba.
"""

from __future__ import annotations

import numpy as np
from numba import njit

from ..goals.compiled import affine, element
from .goal_compiled import _function_list, links_from

_LISTS: dict = {}
_LAYOUTS: dict = {}  # forms_of's offsets and flags per layout of kernels and sizes
_LISTS_KEPT = 64  # typed Lists kept (one per tuple of kernels; user kernels make more)


def function_list(kernels: tuple):
    """The typed List of the term kernels ``kernels``, built once per tuple."""
    out = _LISTS.get(kernels)
    if out is None:
        if len(_LISTS) >= _LISTS_KEPT:
            _LISTS.clear()
        out = _LISTS[kernels] = _function_list(kernels)
    return out


def forms_of(bound):
    """``(functions, params, param offsets, error offsets, hard flags)`` of ``bound``'s
    compiled forms (as ``goal_compiled.compiled_terms``), or None when a term has none.
    Kept on ``bound``; the offsets and flags, which depend only on the kernels and the
    sizes, are built once per such layout and shared (never written)."""
    cached = bound.__dict__.get("_forms", False)
    if cached is not False:
        return cached
    fns, params = [], []
    for t in bound.terms:
        try:
            fn, p = t.compiled()
        except NotImplementedError:
            bound._forms = None
            return None
        fns.append(fn)
        params.append(p)
    key = (tuple(fns), tuple(len(p) for p in params),
           tuple(len(t.parts) if t.hard else -1 for t in bound.terms))
    layout = _LAYOUTS.get(key)
    if layout is None:
        layout = _layout(key)
    flat = params[0] if len(params) == 1 else np.concatenate(params)
    bound._forms = (layout[0], np.ascontiguousarray(flat, dtype=np.float64)) + layout[1:]
    return bound._forms


def _layout(key):
    """``(typed List of the kernels, param offsets, error offsets, hard flags)`` of a
    :func:`forms_of` key ``(kernels, params' sizes, parts per term or -1 for a soft one)``,
    kept in ``_LAYOUTS``."""
    kernels, sizes, parts = key
    poffs, eoffs = [0], [0]
    for size, k in zip(sizes, parts):
        poffs.append(poffs[-1] + size)
        eoffs.append(eoffs[-1] + max(k, 0))
    arrays = [np.array(poffs, np.int64), np.array(eoffs, np.int64),
              np.array([k >= 0 for k in parts], np.bool_)]
    if len(_LAYOUTS) >= _LISTS_KEPT:
        _LAYOUTS.clear()
    _LAYOUTS[key] = layout = (function_list(kernels), *arrays)
    return layout


def chain_args(solver, bound):
    """``(G, ew, src, link_element, link_offset, needed)``: the compiled backend's chain
    arrays and the mask of the link frames ``bound``'s terms read (one mask per set of
    links, kept on ``solver``)."""
    base = solver.__dict__.get("_goal_chain_args")
    if base is None:
        G, ew, src, _ = solver.backend._arrays
        ch = solver.chain
        base = solver._goal_chain_args = (G, ew, src, np.array(ch.link_element, np.int64),
                                          np.array(ch.link_offset, dtype=float))
        solver._goal_needed = {}
    links = tuple(i for t in bound.terms for i in t.links_read())
    needed = solver._goal_needed.get(links)
    if needed is None:
        needed = np.zeros(len(solver.chain.link_names), np.bool_)
        needed[list(links)] = True
        if len(solver._goal_needed) >= _LISTS_KEPT:
            solver._goal_needed.clear()
        solver._goal_needed[links] = needed
    return base + (needed,)


def frames(solver, bound, q: np.ndarray, index: int) -> np.ndarray:
    """``(L, 4, 4)`` link frames at ``q (n,)``; only link ``index`` is computed."""
    G, ew, src, link_el, link_off = chain_args(solver, bound)[:5]
    needed = np.zeros(len(link_el), np.bool_)
    needed[index] = True
    T = np.zeros((len(link_el), 4, 4))
    links_at(G, ew, src, link_el, link_off, needed, np.array(q, dtype=float), T)
    return T


def nearest(solver, bound, q_seed):
    """``(bound.nearest at q0, q0, clamped, seed)``: ``seed`` the seed ``q_seed (n,)`` as
    an array (None: mid-limits), ``q0`` it clamped into the limits, with the one hard
    term's compiled nearest pose (one compiled call); None when the term has no compiled
    nearest pose.

    Raises:
        ValueError: for a seed of the wrong shape, or with NaN or inf.
    """
    term = bound.hard[0]
    form = term.nearest_compiled()
    if form is None:
        return None
    base = solver.__dict__.get("_goal_near_args")
    if base is None:
        G, ew, src, link_el, link_off = chain_args(solver, bound)[:5]
        base = solver._goal_near_args = (G, ew, src, link_el, link_off,
                                         np.array(solver.chain.lower, dtype=float),
                                         np.array(solver.chain.upper, dtype=float))
    G, ew, src, link_el, link_off, lo, hi = base
    seed = solver._mid if q_seed is None else np.array(q_seed, dtype=float)
    if seed.shape != lo.shape:
        solver._check_q(seed, "q_seed")  # raises, saying what was expected
    q0, T = np.empty(len(lo)), np.empty((4, 4))
    code = form[0](G, ew, src, int(link_el[term.index]), link_off[term.index], lo, hi,
                   seed, form[1], q0, T)
    if code == -2:
        solver._check_q(seed, "q_seed")  # raises on the NaN or inf
    return bound.toward(T if code >= 0 else None), q0, code == 1, seed


def report(solver, bound, q: np.ndarray, seed: np.ndarray):
    """``BoundGoal.report(q, seed)`` from the terms' compiled forms (one compiled call),
    or from numpy when a term has no compiled form or a soft term's value is not its
    cost over its weight (:meth:`Term.value_from_cost`). A check-only term its compiled
    form finds unmet is tested by its own numpy form (the clearance: coal)."""
    forms = forms_of(bound) if solver.backend.kernels is not None else None
    if forms is None:
        return bound.report(q, seed)
    E = np.empty(int(forms[3][-1]))
    costs = np.empty(len(bound.terms))
    args = chain_args(solver, bound)
    q = np.array(q, dtype=float)
    T_links = np.zeros((len(args[3]), 4, 4))
    links_at(*args, q, T_links)  # the frames the terms read (zeros elsewhere)
    values_of(*forms, T_links, q, np.array(seed, dtype=float), E, costs)
    errors, unmet, at, E = {}, [], 0, E.tolist()
    for t, cost in zip(bound.terms, costs.tolist()):
        if not t.hard:
            value = t.value_from_cost(cost)
            if value is None:
                return bound.report(q, seed)
            errors[t.name] = value
            continue
        if t.check_only and not all(e <= tol for e, tol in zip(E[at:at + len(t.parts)],
                                                               t.tolerances.tolist())):
            # its compiled form is cautious (the clearance's proxies): its own test decides
            E[at:at + len(t.parts)] = t.errors(T_links[None], q[None])[0].tolist()
        single = len(t.parts) == 1
        for (suffix, unit), tol in zip(t.parts, t.tolerances.tolist()):
            value = E[at]
            at += 1
            key = t.name if single else f"{t.name}.{suffix}"
            errors[key] = value
            if not value <= tol:
                unmet.append(f"{key} ({value:.3g} {unit} > {tol:.3g} {unit})")
    return not unmet, errors, unmet


@njit(cache=True, nogil=True)
def links_at(G, ew, src, link_el, link_off, needed, q, T):
    """The needed link frames at ``q`` into ``T (L, 4, 4)`` (FK of every element)."""
    m = G.shape[0]
    C = np.zeros((m + 1, 4, 4))
    for k in range(4):
        C[0, k, k] = 1.0
    M = np.zeros((4, 4))
    for e in range(m):
        element(G, ew, e, ew[e, 2] * q[src[e]] + ew[e, 3], M)
        affine(C[e], M, C[e + 1])
        C[e + 1, 3, 3] = 1.0
    for i in range(T.shape[0]):
        T[i, 3, 3] = 1.0
    links_from(C, link_el, link_off, needed, T)


@njit(cache=True, nogil=True)
def values_of(fns, params, poffs, eoffs, hard, T, q, seed, E, costs):
    """Each term's cost at ``q`` (its link frames ``T (L, 4, 4)``) into ``costs``, the hard
    errors into ``E``."""
    for i in range(len(fns)):
        costs[i] = fns[i](T, q, seed, params[poffs[i]:poffs[i + 1]], E[eoffs[i]:eoffs[i + 1]])
