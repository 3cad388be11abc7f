"""``posture``: a soft pull toward a preferred posture (redundant chains)."""

from __future__ import annotations

import functools

import numpy as np

from .term import SoftTerm


class PostureTerm(SoftTerm):
    """Cost ``weight * sum(((q - q_ref) / joint_scale)^2)``; ``q_ref`` defaults to the
    solver's preferred posture (``SearchConfig.posture_weight`` is this term)."""

    kind = "posture"

    def prepare(self, ctx):
        q_ref = self.fields.get("q_ref")
        self.q_ref = ctx.q_preferred if q_ref is None else q_ref
        self.joint_scale = ctx.joint_scale

    def cost(self, T_links, q, seed):
        return self.weight * (((q - self.q_ref) / self.joint_scale) ** 2).sum(1)

    def classic(self):
        return ("soft", {"posture_weight": self.weight}, self.q_ref)

    def compiled(self):
        return _kernel(), np.concatenate([[self.weight], self.q_ref, self.joint_scale])


@functools.lru_cache(maxsize=None)
def _kernel():
    from .compiled import term_kernel

    @term_kernel
    def posture_kernel(T, q, seed, params, out):
        n = q.shape[0]
        s = 0.0
        for j in range(n):
            s += ((q[j] - params[1 + j]) / params[1 + n + j]) ** 2
        return params[0] * s
    return posture_kernel
