"""The proxy clearance compiled with numba (imported only when numba is used).

Reads the flat parameters of :func:`.kernels.pack`.
"""

import math

import numpy as np
from numba import njit, prange

from .kernels import GROUP, HEADER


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
def _point(T, params, i):
    f = int(params[i])
    x, y, z = params[i + 1], params[i + 2], params[i + 3]
    if f < 0:
        return x, y, z
    return (T[f, 0, 0] * x + T[f, 0, 1] * y + T[f, 0, 2] * z + T[f, 0, 3],
            T[f, 1, 0] * x + T[f, 1, 1] * y + T[f, 1, 2] * z + T[f, 1, 3],
            T[f, 2, 0] * x + T[f, 2, 1] * y + T[f, 2, 2] * z + T[f, 2, 3])


@njit(cache=True, nogil=True)
def clearance_of_links(T, params, cutoff=math.inf):
    """``T (L, 4, 4)`` link frames -> clearance [m] (``inf`` if nothing is checked).

    Link pairs whose bounding spheres are at least ``cutoff`` [m] apart are skipped: the
    clearance is exact where the closest distance is below ``cutoff``, and at least
    ``cutoff`` minus the margin elsewhere (the clearance term passes its margin: it
    needs the value only where it is negative)."""
    S, SP, SO = int(params[1]), int(params[2]), int(params[3])
    c = np.empty((S, 3))
    base = HEADER
    for s in range(S):
        f = int(params[base + 5 * s])
        x, y, z = params[base + 5 * s + 1], params[base + 5 * s + 2], params[base + 5 * s + 3]
        if f < 0:
            c[s, 0], c[s, 1], c[s, 2] = x, y, z
        else:
            for k in range(3):
                c[s, k] = T[f, k, 0] * x + T[f, k, 1] * y + T[f, k, 2] * z + T[f, k, 3]
    best = math.inf
    pb = base + 5 * S
    sb = pb + 2 * SP
    ob = sb + 2 * SO
    gb = ob + 16 * int(params[4])
    for g in range(int(params[gb])):
        row = gb + 1 + GROUP * g
        ax, ay, az = _point(T, params, row + 2)
        bx, by, bz = _point(T, params, row + 7)
        rb = params[row + 11]
        d = math.sqrt((ax - bx) ** 2 + (ay - by) ** 2 + (az - bz) ** 2) - params[row + 6] - rb
        if d >= min(best, cutoff):
            continue  # these links' spheres cannot come closer than the best so far
        start, nb = int(params[row]), int(params[row + 13])
        for i in range(int(params[row + 12])):
            p0 = start + i * nb
            a = int(params[pb + 2 * p0])
            ra = params[base + 5 * a + 4]
            if math.sqrt((c[a, 0] - bx) ** 2 + (c[a, 1] - by) ** 2 + (c[a, 2] - bz) ** 2) \
                    - ra - rb >= min(best, cutoff):
                continue  # this sphere of link a cannot come closer either
            for p in range(p0, p0 + nb):
                b = int(params[pb + 2 * p + 1])
                dx, dy, dz = c[a, 0] - c[b, 0], c[a, 1] - c[b, 1], c[a, 2] - c[b, 2]
                d = math.sqrt(dx * dx + dy * dy + dz * dz) - ra - params[base + 5 * b + 4]
                best = min(best, d)
    for i in range(SO):
        s, o = int(params[sb + 2 * i]), int(params[sb + 2 * i + 1])
        q = ob + 16 * o
        px = params[q + 1] * c[s, 0] + params[q + 2] * c[s, 1] + params[q + 3] * c[s, 2] \
            + params[q + 10]
        py = params[q + 4] * c[s, 0] + params[q + 5] * c[s, 1] + params[q + 6] * c[s, 2] \
            + params[q + 11]
        pz = params[q + 7] * c[s, 0] + params[q + 8] * c[s, 1] + params[q + 9] * c[s, 2] \
            + params[q + 12]
        best = min(best, _obstacle(int(params[q]), px, py, pz, params[q + 13], params[q + 14],
                                   params[q + 15]) - params[base + 5 * s + 4])
    return best - params[0]


@njit(cache=True, nogil=True, parallel=False)
def clearance_batch(T_links, params):
    """``(B, L, 4, 4)`` -> ``(B,)`` clearance [m]."""
    out = np.empty(T_links.shape[0])
    for b in prange(T_links.shape[0]):
        out[b] = clearance_of_links(T_links[b], params)
    return out
