"""``plane``: a link origin on a plane given in the base frame."""

from __future__ import annotations

import functools

import numpy as np

from .term import METRE, Term, frame


class PlaneTerm(Term):
    """Error: the distance [m] of the link origin to the plane through ``point``
    with normal ``normal`` (unit, base frame)."""

    kind = "plane"
    parts = (("position", METRE),)

    def errors(self, T_links, q):
        _, p = frame(T_links, self.index)
        return np.abs((p - self.fields["point"]) @ self.fields["normal"])[:, None]

    def compiled(self):
        params = np.concatenate([[self.index], self.scales, self.fields["point"],
                                 self.fields["normal"]])
        return _kernel(), params


@functools.lru_cache(maxsize=None)
def _kernel():
    from .compiled import term_kernel

    @term_kernel
    def plane_kernel(T, q, seed, params, out):
        i = int(params[0])
        d = 0.0
        for k in range(3):
            d += (T[i, k, 3] - params[2 + k]) * params[5 + k]
        out[0] = abs(d)
        return (out[0] / params[1]) ** 2
    return plane_kernel
