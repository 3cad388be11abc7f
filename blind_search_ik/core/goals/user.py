"""``user``: a soft term of the user's own, from the link poses and the joints.

``links`` (optional): the names of the links the function reads; the compiled search
then computes only those frames (default: every link of the chain).

``function(T_base_links (B, L, 4, 4), q (B, n)) -> (B,)`` runs on the numpy path;
``compiled``, a ``numba.njit`` function ``(T_base_links (L, 4, 4), q (n,)) -> float``,
is taken into the compiled path. Links are in the order of ``chain.link_names``.
"""

from __future__ import annotations

import functools

import numpy as np

from .term import SoftTerm


class UserTerm(SoftTerm):
    """Cost ``weight * f(T_base_links, q)`` of a user's function (finite, ``>= 0`` advised)."""

    kind = "user"

    def prepare(self, ctx):
        links = self.fields.get("links")
        n = len(ctx.chain.link_names)
        self.read = list(range(n)) if links is None else \
            [ctx.link_index(link, f"{self.name}.links") for link in links]

    def links_read(self) -> list:
        return self.read

    def cost(self, T_links, q, seed):
        return self.weight * self.value(T_links, q, seed)

    def value(self, T_links, q, seed):
        fn = self.fields.get("function")
        if fn is None:
            compiled = self.fields["compiled"]
            return np.array([compiled(np.ascontiguousarray(T), np.ascontiguousarray(qi))
                             for T, qi in zip(T_links, q)], dtype=float)
        out = np.asarray(fn(T_links, q), dtype=float)
        if out.shape != (len(q),):
            raise ValueError(f"user term {self.name!r}: the function returned shape "
                             f"{out.shape}, expected ({len(q)},)")
        return out

    def compiled(self):
        fn = self.fields.get("compiled")
        if fn is None:
            raise NotImplementedError(f"user term {self.name!r} has no compiled= function")
        return _wrap(fn), np.array([self.weight])


@functools.lru_cache(maxsize=64)
def _wrap(fn):
    from .compiled import term_kernel

    def user_kernel(T, q, seed, params, out):
        return params[0] * fn(T, q)
    return term_kernel(user_kernel, cache=False)  # a closure: compiled per function
