"""``limit_margin``: a soft push away from the joint limits."""

from __future__ import annotations

import functools

import numpy as np

from .term import SoftTerm

# Share of each joint's range, around its middle, where the term costs nothing.
FREE_SHARE = 0.5


class LimitMarginTerm(SoftTerm):
    """Cost ``weight * sum(4 * max(|u| - 0.5, 0)^2)`` with ``u = (2 q - lower - upper) /
    (upper - lower)``: 0 in the middle half of each range, 1 a joint at a limit.
    Joints with an infinite limit or no range add nothing."""

    kind = "limit_margin"

    def prepare(self, ctx):
        lo, hi = ctx.chain.lower, ctx.chain.upper
        bounded = np.isfinite(lo) & np.isfinite(hi) & (hi > lo)
        self.mid = np.where(bounded, 0.5 * (lo + hi), 0.0)
        self.inv_half = np.where(bounded, 2.0 / np.where(bounded, hi - lo, 1.0), 0.0)

    def cost(self, T_links, q, seed):
        u = np.abs((q - self.mid) * self.inv_half)
        excess = np.maximum(u - FREE_SHARE, 0.0) / (1.0 - FREE_SHARE)
        return self.weight * (excess ** 2).sum(1)

    def compiled(self):
        return _kernel(), np.concatenate([[self.weight, FREE_SHARE], self.mid, self.inv_half])


@functools.lru_cache(maxsize=None)
def _kernel():
    from .compiled import term_kernel

    @term_kernel
    def limit_margin_kernel(T, q, seed, params, out):
        n = q.shape[0]
        s = 0.0
        for j in range(n):
            u = abs((q[j] - params[2 + j]) * params[2 + n + j])
            e = max(u - params[1], 0.0) / (1.0 - params[1])
            s += e * e
        return params[0] * s
    return limit_margin_kernel
