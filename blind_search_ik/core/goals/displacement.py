"""``displacement``: a soft pull toward the seed (small joint motion)."""

from __future__ import annotations

import functools

import numpy as np

from .term import SoftTerm


class DisplacementTerm(SoftTerm):
    """Cost ``weight * sum(((q - seed) / joint_scale)^2)`` (``SearchConfig.displacement_weight``
    is this term)."""

    kind = "displacement"

    def prepare(self, ctx):
        self.joint_scale = ctx.joint_scale

    def cost(self, T_links, q, seed):
        return self.weight * (((q - seed) / self.joint_scale) ** 2).sum(1)

    def classic(self):
        return ("soft", {"displacement_weight": self.weight}, None)

    def compiled(self):
        return _kernel(), np.concatenate([[self.weight], self.joint_scale])


@functools.lru_cache(maxsize=None)
def _kernel():
    from .compiled import term_kernel

    @term_kernel
    def displacement_kernel(T, q, seed, params, out):
        s = 0.0
        for j in range(q.shape[0]):
            s += ((q[j] - seed[j]) / params[1 + j]) ** 2
        return params[0] * s
    return displacement_kernel
