"""``manipulability``: a soft push away from singular configurations.

FK only: the Jacobian of the link frame is taken by forward differences of FK,
position rows divided by the chain's length scale so that it is dimensionless. The
compiled form does the same FK in the kernel (the chain's elements up to the link are
among its parameters).
"""

from __future__ import annotations

import functools
import math

import numpy as np

from .term import SoftTerm

STEP = 1e-6  # finite-difference step [rad] or [m / length scale]
# The measure at which the cost has fallen to half its largest value.
HALF = 0.1


def measure(chain, index: int, q: np.ndarray, length: float) -> np.ndarray:
    """``(B,)`` Yoshikawa's ``sqrt(det(J J^T))`` (``J^T J`` when ``n < 6``) of link ``index``.

    Args:
        chain: the chain.
        index: link index in ``chain.link_names``.
        q: ``(B, n)`` joints.
        length: length scale [m] of the position rows.
    """
    B, n = q.shape
    h = STEP * np.where(chain.is_sliding, length, 1.0)
    shifted = q[:, None, :] + np.eye(n)[None] * h  # (B, n, n)
    T0 = chain.fk_links(q)[:, index]
    T1 = chain.fk_links(shifted.reshape(-1, n))[:, index].reshape(B, n, 4, 4)
    dp = (T1[..., :3, 3] - T0[:, None, :3, 3]) / (h[None, :, None] * length)
    dR = T1[..., :3, :3] @ np.swapaxes(T0[:, None, :3, :3], -1, -2)
    dw = np.stack([dR[..., 2, 1] - dR[..., 1, 2], dR[..., 0, 2] - dR[..., 2, 0],
                   dR[..., 1, 0] - dR[..., 0, 1]], -1) / (2.0 * h[None, :, None])
    J = np.concatenate([dp, dw], -1)  # (B, n, 6): J^T
    G = np.swapaxes(J, -1, -2) @ J if n >= 6 else J @ np.swapaxes(J, -1, -2)
    return np.sqrt(np.maximum(np.linalg.det(G), 0.0))


class ManipulabilityTerm(SoftTerm):
    """Cost ``weight * HALF / (HALF + w)``, ``w`` Yoshikawa's measure of the link frame.

    Its compiled form (:meth:`compiled`) is the same measure, in numba.
    """

    kind = "manipulability"

    def links_read(self) -> list:
        return [self.index]

    def value_from_cost(self, cost):
        return None  # the measure, not the cost over the weight

    def cost(self, T_links, q, seed):
        return self.weight * HALF / (HALF + self.value(T_links, q, seed))

    def value(self, T_links, q, seed):
        return measure(self.ctx.chain, self.index, q, self.ctx.length)

    def compiled(self):
        ch, n = self.ctx.chain, self.ctx.chain.n
        G, ew, src, _ = ch.element_arrays()
        el = int(ch.link_element[self.index])
        h = STEP * np.where(ch.is_sliding, self.ctx.length, 1.0)
        return _kernel(), np.concatenate([
            [self.weight, HALF, self.ctx.length, n, el], h, ch.link_offset[self.index].ravel(),
            ew[:el + 1].ravel(), src[:el + 1], G[:el + 1].ravel()])


def _manipulability_kernel(T_links, q, seed, params, out):
    """The compiled cost (numba; its helpers are bound by ``compile_term``)."""
    length, n, el = params[2], int(params[3]), int(params[4])
    m = el + 1
    h = params[5:5 + n]
    off = params[5 + n:21 + n].reshape((4, 4))
    a = 21 + n
    ew = params[a:a + 4 * m].reshape((m, 4))
    src = params[a + 4 * m:a + 5 * m].astype(np.int64)
    G = params[a + 5 * m:a + 69 * m].reshape((m, 4, 16))
    T0, T1, x = np.empty((4, 4)), np.empty((4, 4)), q.copy()
    link_pose(G, ew, src, el, off, q, T0)
    J = np.empty((n, 6))  # J^T, as the numpy measure
    for j in range(n):
        x[j] = q[j] + h[j]
        link_pose(G, ew, src, el, off, x, T1)
        x[j] = q[j]
        for r in range(3):
            J[j, r] = (T1[r, 3] - T0[r, 3]) / (h[j] * length)
        d = np.empty((3, 3))  # R1 R0^T
        for r in range(3):
            for c in range(3):
                d[r, c] = T1[r, 0] * T0[c, 0] + T1[r, 1] * T0[c, 1] + T1[r, 2] * T0[c, 2]
        J[j, 3] = (d[2, 1] - d[1, 2]) / (2.0 * h[j])
        J[j, 4] = (d[0, 2] - d[2, 0]) / (2.0 * h[j])
        J[j, 5] = (d[1, 0] - d[0, 1]) / (2.0 * h[j])
    k = 6 if n >= 6 else n
    A = np.zeros((k, k))
    for r in range(k):
        for c in range(k):
            if n >= 6:
                for j in range(n):
                    A[r, c] += J[j, r] * J[j, c]
            else:
                for i in range(6):
                    A[r, c] += J[r, i] * J[c, i]
    w = math.sqrt(max(determinant(A), 0.0))
    return params[0] * params[1] / (params[1] + w)


@functools.lru_cache(maxsize=None)
def _kernel():
    from .compiled import compile_term

    return compile_term(_manipulability_kernel, "link_pose", "determinant")
