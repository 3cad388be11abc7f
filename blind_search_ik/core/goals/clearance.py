"""``clearance``: the robot at least ``collision_margin`` from itself and its surroundings.

A hard term on the sphere proxies of :mod:`blind_search_ik.core.collision`. Error: the
margin violation ``max(0, -(distance - margin))`` [m] of the closest checked pair; met
when it is 0 (tolerance 0). The error of a single configuration (the result's report,
and each descent's start) is the larger of the proxy violation and the exact one
(coal), so no answer counts as met before the exact check passes.
"""

from __future__ import annotations

import functools

import numpy as np

from .term import METRE, Term


class ClearanceTerm(Term):
    """Clearance of one chain's :class:`~blind_search_ik.core.collision.checker.CollisionChecker`.

    Args:
        checker: the checker (its chain must be the solver's chain).
        name: the term's name (default ``clearance``).
    """

    kind = "clearance"
    parts = (("clearance", METRE),)

    def __init__(self, checker, name=None):
        super().__init__(name=name, link=None, checker=checker)
        self.checker = checker

    def default_tolerances(self, ctx) -> list:
        return [0.0]

    def prepare(self, ctx) -> None:
        chain = self.checker.chain
        if ctx.chain.joint_names != chain.joint_names or ctx.chain.base_link != chain.base_link:
            raise ValueError(f"{self.name}: the collision checker is for the chain "
                             f"{chain.base_link} -> {chain.tip_link} {list(chain.joint_names)}, "
                             f"not {ctx.chain.base_link} -> {ctx.chain.tip_link}")
        self._frame, self._centers = self.checker.proxy.link_frame_centers(ctx.chain)

    def _proxy_centers(self, T_links: np.ndarray) -> np.ndarray:
        c = np.broadcast_to(self._centers, (len(T_links),) + self._centers.shape).copy()
        moving = self._frame >= 0
        if np.any(moving):
            T = T_links[:, self._frame[moving]]
            c[:, moving] = (T[..., :3, :3] @ self._centers[moving][..., None])[..., 0] \
                + T[..., :3, 3]
        return c

    def errors(self, T_links, q):
        proxy = self.checker.proxy.clearance_of_centers(self._proxy_centers(T_links))
        out = np.maximum(0.0, -proxy)
        if len(q) == 1:
            exact = self.checker.verify(np.asarray(q[0], dtype=float))
            out = np.maximum(out, max(0.0, self.checker.margin - exact.distance))
        return out[:, None]

    def compiled(self):
        """Not offered to the goal search yet: the compiled goal search computes only the
        frame of ``index`` for a term, and clearance needs every link frame. Goals with
        this term run on the numpy goal search; :meth:`compiled_form` is the kernel."""
        raise NotImplementedError(f"term {self.name!r} (clearance) needs every link frame; "
                                  "the compiled goal search computes one per term")

    def compiled_form(self):
        """``(njit function, params)`` in the goal terms' compiled signature (all link
        frames of ``T`` must be computed)."""
        from ..collision.kernels import pack

        params = np.concatenate([self.scales, pack(self.checker.proxy, self.ctx.chain)])
        return _kernel(), params


@functools.lru_cache(maxsize=None)
def _kernel():
    from ..collision.compiled import clearance_of_links
    from .compiled import term_kernel

    @term_kernel
    def clearance_kernel(T, q, seed, params, out):
        out[0] = max(0.0, -clearance_of_links(T, params[1:]))
        return (out[0] / params[0]) ** 2
    return clearance_kernel
