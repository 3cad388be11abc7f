"""``clearance``: the robot at least ``collision_margin`` from itself and its surroundings.

A hard term on the sphere proxies of :mod:`blind_search_ik.core.collision`. Error: the
margin violation ``max(0, -(distance - margin))`` [m] of the closest checked pair; met
when it is 0 (tolerance 0). The proxies are conservative (never closer to clear than the
exact shapes, ``core/collision/spheres.py``): a configuration they find clear is clear by
coal too, and needs no coal call (milliseconds per configuration on mesh arms). The error
of a single configuration (the result's report, a descent's start) that the proxies find
too close is the exact violation (coal), so an answer is met exactly when coal agrees.
The node checks every answer exactly again before it is commanded.
"""

from __future__ import annotations

import functools
import sys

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
    check_only = True  # the pose kernels first, the goal search if the answer is too close

    def __init__(self, checker, name=None, link=None, weight=1.0, margin=None):
        if link is not None:
            raise ValueError(f"clearance.link: clearance covers every link with geometry; "
                             f"give no link (got {link!r})")
        super().__init__(name=name, link=None, weight=weight, checker=checker, margin=margin)
        self.checker = checker
        self.margin = checker.margin if margin is None else float(margin)
        self._cache = {}  # the link frames read, compiled_form's parameters: kept for the
        # bound copies, which share this dict

    def default_tolerances(self, ctx) -> list:
        return [0.0]

    def prepare(self, ctx) -> None:
        chain = self.checker.chain
        if ctx.chain.joint_names != chain.joint_names or ctx.chain.base_link != chain.base_link:
            raise ValueError(f"{self.name}: the collision checker is for the chain "
                             f"{chain.base_link} -> {chain.tip_link} {list(chain.joint_names)}, "
                             f"not {ctx.chain.base_link} -> {ctx.chain.tip_link}")
        self._frame, self._centers = self.checker.proxy.link_frame_centers(ctx.chain)
        found = self._cache.get("links")
        if found is None or found[0] is not self._frame:  # once per chain and scene
            found = self._cache["links"] = (self._frame,
                                             np.unique(self._frame[self._frame >= 0]).tolist())
        self._links = found[1]
        # proxy clearance is (distance - checker margin); this term's is (distance - margin)
        self._shift = self.checker.margin - self.margin

    def links_read(self) -> list:
        """Every link frame that carries a proxy sphere."""
        return list(self._links)

    def _proxy_centers(self, T_links: np.ndarray) -> np.ndarray:
        c = np.broadcast_to(self._centers, (len(T_links),) + self._centers.shape).copy()
        moving = self._frame >= 0
        if np.any(moving):
            T = T_links[:, self._frame[moving]]
            c[:, moving] = (T[..., :3, :3] @ self._centers[moving][..., None])[..., 0] \
                + T[..., :3, 3]
        return c

    def errors(self, T_links, q):
        if len(q) == 1 and "numba" in sys.modules:  # one configuration: the compiled form
            from ..collision.compiled import clearance_of_links
            from ..collision.kernels import pack

            proxy = np.array([clearance_of_links(np.ascontiguousarray(T_links[0]),
                                                 pack(self.checker.proxy, self.ctx.chain))])
        else:
            proxy = self.checker.proxy.clearance_of_centers(self._proxy_centers(T_links))
        out = np.maximum(0.0, -(proxy + self._shift))
        if len(q) == 1 and out[0] > 0.0:  # the proxies may be too cautious: coal decides
            out[0] = self.checker.exact_violation(np.asarray(q[0], dtype=float), self.margin,
                                                  T_links[0])
        return out[:, None]

    def compiled(self):
        """``(njit function, params)``: :meth:`compiled_form` (the compiled goal search
        computes the frames of :meth:`links_read`, every link with proxy spheres)."""
        return self.compiled_form()

    def compiled_form(self):
        """``(njit function, params)`` in the goal terms' compiled signature (all link
        frames of ``T`` must be computed)."""
        from ..collision.kernels import pack

        packed = pack(self.checker.proxy, self.ctx.chain)  # one array until the scene changes
        key = (self.margin, float(self.scales[0]))
        found = self._cache.get(key)
        if found is None or found[0] is not packed:
            params = np.concatenate([self.scales, packed])
            params[1] = self.margin  # the header's margin: this term's
            found = self._cache[key] = (packed, params)
        return _kernel(), found[1]


@functools.lru_cache(maxsize=None)
def _kernel():
    from ..collision.compiled import clearance_of_links
    from .compiled import term_kernel

    @term_kernel
    def clearance_kernel(T, q, seed, params, out):
        out[0] = max(0.0, -clearance_of_links(T, params[1:], params[1]))
        return (out[0] / params[0]) ** 2
    return clearance_kernel
