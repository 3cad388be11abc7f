"""``position``: a link origin at a point, orientation free (MoveIt's position_only_ik)."""

from __future__ import annotations

import functools

import numpy as np

from .term import METRE, Term, frame


class PositionTerm(Term):
    """The link origin at ``point`` ``(3,)`` (or the origin of ``target`` ``(4, 4)``).

    Error: the distance [m] between the link origin and the point.
    """

    kind = "position"
    parts = (("position", METRE),)

    def errors(self, T_links, q):
        _, p = frame(T_links, self.index)
        return np.linalg.norm(p - self.fields["point"], axis=-1)[:, None]

    def classic(self):
        if self.link is not None and self.link != self.ctx.chain.tip_link:
            return None
        T = np.eye(4)
        T[:3, 3] = self.fields["point"]
        return ("pose", {"etol": float(self.tolerances[0]), "position_only": True},
                self.fields.get("target", T))

    def compiled(self):
        return _kernel(), np.concatenate([[self.index], self.scales, self.fields["point"]])


def _position_kernel(T, q, seed, params, out):
    """The compiled cost (numba; its helpers are bound by ``compile_term``)."""
    out[0] = distance(T, int(params[0]), params[2], params[3], params[4])
    return (out[0] / params[1]) ** 2


@functools.lru_cache(maxsize=None)
def _kernel():
    from .compiled import compile_term

    return compile_term(_position_kernel, "distance")
