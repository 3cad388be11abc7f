"""The proxy clearance compiled with numba (imported only when numba is used).

Reads the flat parameters of :func:`.kernels.pack`. A broad phase first: each body's
bounding sphere is placed, and each group (a link pair, or a body against a primitive)
gets a lower bound of its distance from the bounding spheres (the primitives' signed
distances are 1-Lipschitz, so a primitive is no closer to any sphere of a body than to
the body's bounding sphere). The group of the smallest bound is measured first, then
every group whose bound is below the closest distance so far (and the cutoff); inside a
link pair, only the spheres of each link that are closer than that to the other link's
bounding sphere are measured. A sphere's centre is placed only when its link is measured.
The result is the same minimum as measuring every pair.
"""

import math

import numpy as np
from numba import njit, prange

from .kernels import BODY, HEADER, PRIMITIVE, SPHERE

COUNTS = 3  # sphere-sphere distances, sphere-primitive distances, groups measured


@njit(cache=True, nogil=True, inline="always")
def _obstacle(kind, x, y, z, a, b, c):
    if kind == 0:  # box of half sizes a, b, c
        dx, dy, dz = abs(x) - a, abs(y) - b, abs(z) - c
        out = math.sqrt(max(dx, 0.0) ** 2 + max(dy, 0.0) ** 2 + max(dz, 0.0) ** 2)
        return out + min(max(dx, max(dy, dz)), 0.0)
    if kind == 1:  # sphere of radius a
        return math.sqrt(x * x + y * y + z * z) - a
    if kind == 2:  # cylinder of radius a, half length b
        dr, dz = math.sqrt(x * x + y * y) - a, abs(z) - b
        return math.sqrt(max(dr, 0.0) ** 2 + max(dz, 0.0) ** 2) + min(max(dr, dz), 0.0)
    return z  # half-space z <= 0


@njit(cache=True, nogil=True, inline="always")
def _primitive_distance(params, o, x, y, z):
    """Signed distance [m] of the base-frame point (x, y, z) to primitive ``o``."""
    q = HEADER + SPHERE * int(params[1]) + BODY * int(params[2]) + PRIMITIVE * o
    px = params[q + 1] * x + params[q + 2] * y + params[q + 3] * z + params[q + 10]
    py = params[q + 4] * x + params[q + 5] * y + params[q + 6] * z + params[q + 11]
    pz = params[q + 7] * x + params[q + 8] * y + params[q + 9] * z + params[q + 12]
    return _obstacle(int(params[q]), px, py, pz, params[q + 13], params[q + 14],
                     params[q + 15])


@njit(cache=True, nogil=True, inline="always")
def _place(T, f, x, y, z, out, i):
    """The point (x, y, z) of link frame ``f`` (-1: the base) into ``out[i:i + 3]``."""
    if f < 0:
        out[i], out[i + 1], out[i + 2] = x, y, z
    else:
        for k in range(3):
            out[i + k] = T[f, k, 0] * x + T[f, k, 1] * y + T[f, k, 2] * z + T[f, k, 3]


@njit(cache=True, nogil=True, inline="always")
def _body_spheres(T, params, body, work, done_at):
    """Place the sphere centres of ``body`` (once) into ``work[3 s:3 s + 3]``."""
    if work[done_at + body] != 0.0:
        return
    work[done_at + body] = 1.0
    r = HEADER + SPHERE * int(params[1]) + BODY * body
    f = int(params[r])
    for s in range(int(params[r + 1]), int(params[r + 2])):
        p = HEADER + SPHERE * s
        _place(T, f, params[p + 1], params[p + 2], params[p + 3], work, 3 * s)


@njit(cache=True, nogil=True)
def _pair(T, params, a, b, limit, work, done_at, keep_at, counts_at):
    """The smallest distance [m] of the sphere pairs of bodies a and b measured: exact
    when the pair is closer than ``limit``, else at least ``limit`` (``inf``: none)."""
    S = int(params[1])
    ra_, rb_ = HEADER + SPHERE * S + BODY * a, HEADER + SPHERE * S + BODY * b
    _body_spheres(T, params, a, work, done_at)
    _body_spheres(T, params, b, work, done_at)
    ca, cb = 3 * S + 3 * a, 3 * S + 3 * b  # bounding centres
    Ra, Rb = params[ra_ + 6], params[rb_ + 6]
    kept = 0
    for j in range(int(params[rb_ + 1]), int(params[rb_ + 2])):  # b's spheres near a
        dx, dy, dz = work[3 * j] - work[ca], work[3 * j + 1] - work[ca + 1], \
            work[3 * j + 2] - work[ca + 2]
        if math.sqrt(dx * dx + dy * dy + dz * dz) - params[HEADER + SPHERE * j + 4] - Ra \
                < limit:
            work[keep_at + kept] = j
            kept += 1
    if kept == 0:
        return math.inf
    best, measured = math.inf, 0
    for i in range(int(params[ra_ + 1]), int(params[ra_ + 2])):
        x, y, z, ri = work[3 * i], work[3 * i + 1], work[3 * i + 2], \
            params[HEADER + SPHERE * i + 4]
        if math.sqrt((x - work[cb]) ** 2 + (y - work[cb + 1]) ** 2
                     + (z - work[cb + 2]) ** 2) - ri - Rb >= min(best, limit):
            continue  # this sphere of a cannot beat the best so far
        for k in range(kept):
            j = int(work[keep_at + k])
            dx, dy, dz = x - work[3 * j], y - work[3 * j + 1], z - work[3 * j + 2]
            d = math.sqrt(dx * dx + dy * dy + dz * dz) - ri - params[HEADER + SPHERE * j + 4]
            best = min(best, d)
        measured += kept
    work[counts_at] += measured
    return best


@njit(cache=True, nogil=True)
def _against(T, params, a, o, work, done_at, counts_at):
    """The smallest distance [m] of body a's spheres to primitive o."""
    r = HEADER + SPHERE * int(params[1]) + BODY * a
    _body_spheres(T, params, a, work, done_at)
    best = math.inf
    first, end = int(params[r + 1]), int(params[r + 2])
    for s in range(first, end):
        d = _primitive_distance(params, o, work[3 * s], work[3 * s + 1], work[3 * s + 2])
        best = min(best, d - params[HEADER + SPHERE * s + 4])
    work[counts_at + 1] += end - first
    return best


@njit(cache=True, nogil=True)
def _measure(T, params, k, limit, work, done_at, keep_at, counts_at):
    """The smallest distance [m] of group ``k`` (link pairs, then bodies against
    primitives) measured: exact when it is below ``limit``, else at least ``limit``."""
    S, NB, O, G = int(params[1]), int(params[2]), int(params[3]), int(params[4])
    gb = HEADER + SPHERE * S + BODY * NB + PRIMITIVE * O
    work[counts_at + 2] += 1
    if k < G:
        return _pair(T, params, int(params[gb + 2 * k]), int(params[gb + 2 * k + 1]), limit,
                     work, done_at, keep_at, counts_at)
    h = gb + 2 * G + 2 * (k - G)
    return _against(T, params, int(params[h]), int(params[h + 1]), work, done_at, counts_at)


@njit(cache=True, nogil=True)
def _bounds(T, params, work, lb_at, done_at):
    """Place the bounding spheres; each group's lower bound into ``work[lb_at + k]``."""
    S, NB, O, G, H = int(params[1]), int(params[2]), int(params[3]), int(params[4]), \
        int(params[5])
    bb = HEADER + SPHERE * S
    for i in range(NB):
        r = bb + BODY * i
        _place(T, int(params[r]), params[r + 3], params[r + 4], params[r + 5], work, 3 * S + 3 * i)
        work[done_at + i] = 0.0
    gb = bb + BODY * NB + PRIMITIVE * O
    for k in range(G):
        a, b = int(params[gb + 2 * k]), int(params[gb + 2 * k + 1])
        ca, cb = 3 * S + 3 * a, 3 * S + 3 * b
        d = math.sqrt((work[ca] - work[cb]) ** 2 + (work[ca + 1] - work[cb + 1]) ** 2
                      + (work[ca + 2] - work[cb + 2]) ** 2)
        work[lb_at + k] = d - params[bb + BODY * a + 6] - params[bb + BODY * b + 6]
    for k in range(H):
        a, o = int(params[gb + 2 * G + 2 * k]), int(params[gb + 2 * G + 2 * k + 1])
        ca = 3 * S + 3 * a
        work[lb_at + G + k] = _primitive_distance(params, o, work[ca], work[ca + 1],
                                                  work[ca + 2]) - params[bb + BODY * a + 6]


@njit(cache=True, nogil=True)
def _work(params):
    """The scratch of one evaluation: centres, bounding centres, placed flags, bounds,
    kept spheres, counts; and where each part starts."""
    S, NB, G, H, M = int(params[1]), int(params[2]), int(params[4]), int(params[5]), \
        int(params[6])
    done_at = 3 * S + 3 * NB
    lb_at = done_at + NB
    keep_at = lb_at + G + H
    counts_at = keep_at + M
    work = np.empty(counts_at + COUNTS)
    work[counts_at:] = 0.0
    return work, done_at, lb_at, keep_at, counts_at


@njit(cache=True, nogil=True)
def _clearance(T, params, cutoff, work, done_at, lb_at, keep_at, counts_at):
    groups = int(params[4]) + int(params[5])
    _bounds(T, params, work, lb_at, done_at)
    first = -1
    for k in range(groups):
        if work[lb_at + k] < cutoff and (first < 0 or work[lb_at + k] < work[lb_at + first]):
            first = k
    if first < 0:  # nothing checked, or nothing nearer than the cutoff
        return math.inf
    best = _measure(T, params, first, cutoff, work, done_at, keep_at, counts_at)
    for k in range(groups):
        limit = min(best, cutoff)
        if k != first and work[lb_at + k] < limit:
            best = min(best, _measure(T, params, k, limit, work, done_at, keep_at, counts_at))
    return best


@njit(cache=True, nogil=True)
def clearance_of_links(T, params, cutoff=math.inf):
    """``T (L, 4, 4)`` link frames -> clearance [m] (``inf`` if nothing is checked).

    Groups whose bounding spheres are at least ``cutoff`` [m] apart are skipped: the
    clearance is exact where the closest distance is below ``cutoff``, and elsewhere the
    smallest distance measured (never below the exact clearance, at least ``cutoff``
    minus the margin; ``inf`` when nothing is measured). The clearance term passes its
    margin: it needs the value only where it is negative."""
    work, done_at, lb_at, keep_at, counts_at = _work(params)
    return _clearance(T, params, cutoff, work, done_at, lb_at, keep_at, counts_at) - params[0]


@njit(cache=True, nogil=True)
def clearance_counts(T, params, cutoff=math.inf):
    """:func:`clearance_of_links` and its work: ``(clearance [m], counts (3,))``, the
    sphere-sphere distances, sphere-primitive distances and groups measured."""
    work, done_at, lb_at, keep_at, counts_at = _work(params)
    d = _clearance(T, params, cutoff, work, done_at, lb_at, keep_at, counts_at) - params[0]
    return d, work[counts_at:counts_at + COUNTS].astype(np.int64)


@njit(cache=True, nogil=True)
def near_groups(T, params, below, flags):
    """``flags[k]`` (``(G + H,)`` bool, out): whether group ``k``'s proxy distance is
    below ``below`` [m] (:func:`.kernels.group_keys` names them)."""
    work, done_at, lb_at, keep_at, counts_at = _work(params)
    _bounds(T, params, work, lb_at, done_at)
    for k in range(int(params[4]) + int(params[5])):
        flags[k] = work[lb_at + k] < below and \
            _measure(T, params, k, below, work, done_at, keep_at, counts_at) < below


@njit(cache=True, nogil=True, parallel=False)
def clearance_batch(T_links, params):
    """``(B, L, 4, 4)`` -> ``(B,)`` clearance [m]."""
    out = np.empty(T_links.shape[0])
    for b in prange(T_links.shape[0]):
        out[b] = clearance_of_links(T_links[b], params)
    return out
