"""The one signature of every term's compiled form, and the decorator that compiles it.

Imported only by a term's :meth:`~.term.Term.compiled` (numba is optional).
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit, types

# f(T_links (L, 4, 4), q (n,), seed (n,), params (k,), out (P,)) -> cost
SIGNATURE = types.float64(types.float64[:, :, ::1], types.float64[::1], types.float64[::1],
                          types.float64[::1], types.float64[::1])
FUNCTION_TYPE = types.FunctionType(SIGNATURE)
# f(G, ew, src, element, offset (4, 4), lower (n,), upper (n,), q (n,), params (k,),
#   q_clamped (n,) out, T_near (4, 4) out) -> code: a term's nearest pose at the link
# frame of q clamped into the limits (link_frame's chain arrays); code -1: no such pose,
# else 1 when q was clamped, 0 when not
NEAREST_SIGNATURE = types.int64(
    types.float64[:, :, ::1], types.float64[:, ::1], types.int64[::1], types.int64,
    types.float64[:, ::1], types.float64[::1], types.float64[::1], types.float64[::1],
    types.float64[::1], types.float64[::1], types.float64[:, ::1])


def term_kernel(fn, cache: bool = True):
    """Compile ``fn`` to the one term signature (cached on disk unless ``cache`` is
    False, GIL released)."""
    return njit(SIGNATURE, cache=cache, nogil=True)(fn)


def compile_term(fn, *helpers: str):
    """Compile ``fn``, a module-level kernel of a term's file, to the term signature, with the
    named ``helpers`` of this module bound among its globals first.

    A kernel defined inside a function closes over the helpers it calls, and numba's disk
    cache never hits on such a closure: every process compiled it again (seconds a term). A
    module-level function that finds them among its globals is cached like any kernel.
    """
    fn.__globals__.update({name: globals()[name] for name in helpers})
    return term_kernel(fn)


def compile_nearest(fn, *helpers: str):
    """:func:`compile_term` for a term's nearest-pose kernel (:data:`NEAREST_SIGNATURE`);
    ``link_frame`` is bound too."""
    fn.__globals__.update({name: globals()[name] for name in helpers + ("link_frame",)})
    return njit(NEAREST_SIGNATURE, cache=True, nogil=True)(fn)


def helper(fn):
    """Compile a helper the term kernels call (inlined by numba's type inference)."""
    return njit(cache=True, nogil=True, inline="always")(fn)


@helper
def angle(ax, ay, az, bx, by, bz):
    """Angle [rad] between two 3-vectors, robust near 0 and pi."""
    cx, cy, cz = ay * bz - az * by, az * bx - ax * bz, ax * by - ay * bx
    return math.atan2(math.sqrt(cx * cx + cy * cy + cz * cz), ax * bx + ay * by + az * bz)


@helper
def rotation_angle(M):
    """Angle [rad] of a ``(3, 3)`` rotation, robust near 0 and pi."""
    vx, vy, vz = M[2, 1] - M[1, 2], M[0, 2] - M[2, 0], M[1, 0] - M[0, 1]
    return math.atan2(0.5 * math.sqrt(vx * vx + vy * vy + vz * vz),
                      0.5 * (M[0, 0] + M[1, 1] + M[2, 2] - 1.0))


@helper
def relative_rotation(T, i, target):
    """``R_link^T @ R_target`` ``(3, 3)`` of link ``i`` of ``T (L, 4, 4)`` and a flat
    row-major ``(16,)`` target."""
    M = np.empty((3, 3))
    for r in range(3):
        for c in range(3):
            M[r, c] = T[i, 0, r] * target[c] + T[i, 1, r] * target[4 + c] + \
                T[i, 2, r] * target[8 + c]
    return M


@helper
def distance(T, i, x, y, z):
    """Distance [m] from the origin of link ``i`` to the point ``(x, y, z)``."""
    dx, dy, dz = T[i, 0, 3] - x, T[i, 1, 3] - y, T[i, 2, 3] - z
    return math.sqrt(dx * dx + dy * dy + dz * dz)


@helper
def relative_angle(T, i, target):
    """Angle [rad] of ``R_link^T @ R_target`` (link ``i`` of ``T``, flat ``(16,)`` target),
    without building the matrix."""
    tr, vx, vy, vz = 0.0, 0.0, 0.0, 0.0
    for k in range(3):
        r0, r1, r2 = T[i, k, 0], T[i, k, 1], T[i, k, 2]
        t0, t1, t2 = target[4 * k], target[4 * k + 1], target[4 * k + 2]
        tr += r0 * t0 + r1 * t1 + r2 * t2
        vx += r2 * t1 - r1 * t2
        vy += r0 * t2 - r2 * t0
        vz += r1 * t0 - r0 * t1
    return math.atan2(0.5 * math.sqrt(vx * vx + vy * vy + vz * vz), 0.5 * (tr - 1.0))


@helper
def angle_to(T, i, ax, ay, az, bx, by, bz):
    """Angle [rad] between ``R_link @ (ax, ay, az)`` of link ``i`` and ``(bx, by, bz)``."""
    x = T[i, 0, 0] * ax + T[i, 0, 1] * ay + T[i, 0, 2] * az
    y = T[i, 1, 0] * ax + T[i, 1, 1] * ay + T[i, 1, 2] * az
    z = T[i, 2, 0] * ax + T[i, 2, 1] * ay + T[i, 2, 2] * az
    return angle(x, y, z, bx, by, bz)


@helper
def rotvec(M):
    """The rotation vector [rad] ``(3,)`` of a ``(3, 3)`` rotation, robust near 0 and pi."""
    angle = rotation_angle(M)
    w = np.array([M[2, 1] - M[1, 2], M[0, 2] - M[2, 0], M[1, 0] - M[0, 1]])
    if angle < 1e-9:
        return 0.5 * w
    if angle < math.pi - 1e-6:
        return w * (angle / (2.0 * math.sin(angle)))
    i = 0
    for k in range(1, 3):
        if M[k, k] > M[i, i]:
            i = k
    a = np.empty(3)
    for k in range(3):
        a[k] = 0.5 * (M[k, i] + (1.0 if k == i else 0.0))
    a /= math.sqrt(max(a[i], 1e-300))
    if a[0] * w[0] + a[1] * w[1] + a[2] * w[2] < 0:
        a = -a
    return a / math.sqrt(a[0] ** 2 + a[1] ** 2 + a[2] ** 2) * angle


@helper
def rodrigues(w, out):
    """The rotation of the rotation vector ``w (3,)`` [rad] into ``out (3, 3)``."""
    angle = math.sqrt(w[0] * w[0] + w[1] * w[1] + w[2] * w[2])
    if angle < 1e-12:
        s, v, kx, ky, kz = 1.0, 0.0, w[0], w[1], w[2]
    else:
        s, v = math.sin(angle), 1.0 - math.cos(angle)
        kx, ky, kz = w[0] / angle, w[1] / angle, w[2] / angle
    K = np.array([[0.0, -kz, ky], [kz, 0.0, -kx], [-ky, kx, 0.0]])
    for r in range(3):
        for c in range(3):
            kk = K[r, 0] * K[0, c] + K[r, 1] * K[1, c] + K[r, 2] * K[2, c]
            out[r, c] = (1.0 if r == c else 0.0) + s * K[r, c] + v * kk


@njit(cache=True, nogil=True)
def element(G, ew, e, v, out):
    """``F_e @ J_e(v)`` of element ``e`` of the compiled backend's chain arrays ``G, ew``
    at element value ``v`` into ``out (4, 4)``."""
    w1, w2, w3 = math.sin(v) * ew[e, 0], (1.0 - math.cos(v)) * ew[e, 0], v * ew[e, 1]
    for k in range(12):
        out[k // 4, k % 4] = G[e, 0, k] + w1 * G[e, 1, k] + w2 * G[e, 2, k] + w3 * G[e, 3, k]
    out[3, 0], out[3, 1], out[3, 2], out[3, 3] = 0.0, 0.0, 0.0, 1.0


@njit(cache=True, nogil=True)
def affine(A, B, out):
    """``out = A @ B`` for rigid transforms (last rows 0 0 0 1; ``out``'s left as it is)."""
    for r in range(3):
        for c in range(4):
            s = A[r, 3] if c == 3 else 0.0
            for k in range(3):
                s += A[r, k] * B[k, c]
            out[r, c] = s


@helper
def link_frame(G, ew, src, el, off, lo, hi, q_in, q, T):
    """``q_in`` clamped into ``[lo, hi]`` into ``q``, and the frame there of the link after
    element ``el`` (-1: none; fixed offset ``off (4, 4)``) into ``T (4, 4)``; returns
    whether ``q_in`` was clamped (the caller checks that ``q_in`` is finite)."""
    clamped = False
    for j in range(q.shape[0]):
        q[j] = min(max(q_in[j], lo[j]), hi[j])
        clamped = clamped or q[j] != q_in[j]
    link_pose(G, ew, src, el, off, q, T)
    return clamped


@helper
def link_pose(G, ew, src, el, off, q, T):
    """The frame at ``q`` of the link after element ``el`` (-1: none; fixed offset ``off
    (4, 4)``) into ``T (4, 4)``."""
    C, M, N = np.eye(4), np.empty((4, 4)), np.eye(4)
    for e in range(el + 1):
        element(G, ew, e, ew[e, 2] * q[src[e]] + ew[e, 3], M)
        affine(C, M, N)
        C[:3] = N[:3]
    affine(C, off, T)
    T[3, 0], T[3, 1], T[3, 2], T[3, 3] = 0.0, 0.0, 0.0, 1.0


@helper
def determinant(A):
    """The determinant of a square matrix (Gaussian elimination, partial pivoting; ``A``
    is overwritten)."""
    k, det = A.shape[0], 1.0
    for c in range(k):
        p = c
        for r in range(c + 1, k):
            if abs(A[r, c]) > abs(A[p, c]):
                p = r
        if A[p, c] == 0.0:
            return 0.0
        if p != c:
            for j in range(k):
                A[c, j], A[p, j] = A[p, j], A[c, j]
            det = -det
        det *= A[c, c]
        for r in range(c + 1, k):
            m = A[r, c] / A[c, c]
            for j in range(c, k):
                A[r, j] -= m * A[c, j]
    return det
