"""``manipulability``: a soft push away from singular configurations.

FK only: the Jacobian of the link frame is taken by forward differences of FK,
position rows divided by the chain's length scale so that it is dimensionless.
"""

from __future__ import annotations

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

    Numpy path only: a goal with this term is searched by the numpy search.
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
