"""``line``: a link origin on a line given in the base frame."""

from __future__ import annotations

import functools
import math

import numpy as np

from .term import METRE, Term, frame


class LineTerm(Term):
    """Error: the distance [m] of the link origin to the line through ``point``
    along ``direction`` (unit, base frame)."""

    kind = "line"
    parts = (("position", METRE),)

    def errors(self, T_links, q):
        _, p = frame(T_links, self.index)
        d = p - self.fields["point"]
        u = self.fields["direction"]
        return np.linalg.norm(d - (d @ u)[:, None] * u, axis=-1)[:, None]

    def compiled(self):
        params = np.concatenate([[self.index], self.scales, self.fields["point"],
                                 self.fields["direction"]])
        return _kernel(), params


@functools.lru_cache(maxsize=None)
def _kernel():
    from .compiled import term_kernel

    @term_kernel
    def line_kernel(T, q, seed, params, out):
        i = int(params[0])
        dx, dy, dz = T[i, 0, 3] - params[2], T[i, 1, 3] - params[3], T[i, 2, 3] - params[4]
        along = dx * params[5] + dy * params[6] + dz * params[7]
        ex, ey, ez = dx - along * params[5], dy - along * params[6], dz - along * params[7]
        s = ex * ex + ey * ey + ez * ez
        out[0] = math.sqrt(s)
        return (out[0] / params[1]) ** 2
    return line_kernel
