"""The proxy clearance: signed distance [m] of the closest checked pair, minus the margin.

Links that move with the chain are covered by spheres (:mod:`.spheres`). Obstacles
and links the chain does not move keep an exact primitive form (a mesh: its
principal-axes box, which contains it), so a sphere's distance to them is closed-form;
pairs of moving links use sphere-sphere distances. The proxies are conservative: the
proxy clearance is never above the exact one for separated bodies.
"""

from __future__ import annotations

import sys

import numpy as np

from . import distances as sd
from .bodies import Bodies
from .spheres import points_box, shape_spheres

KIND_CODES = {"box": 0, "sphere": 1, "cylinder": 2, "plane": 3}


def _primitive(name: str, shape, T_base_frame: np.ndarray) -> tuple:
    """``(name, kind code, T_shape_base (4, 4), par (3,))`` of a shape placed in the base
    frame by ``T_base_frame``; a mesh becomes its principal-axes box."""
    T, kind, size = T_base_frame @ shape.T_frame_shape, shape.kind, shape.size
    if kind == "mesh":
        T_shape_box, half = points_box(shape.local_points())
        T, kind, size = T @ T_shape_box, "box", 2.0 * half
    par = np.zeros(3)
    if kind == "box":
        par[:] = 0.5 * size
    elif kind == "sphere":
        par[0] = size[0]
    elif kind == "cylinder":
        par[:2] = size[0], 0.5 * size[1]
    return name, KIND_CODES[kind], np.linalg.inv(T), par


class ProxyClearance:
    """Sphere proxies of the moving links, primitives of the rest, packed in arrays.

    Args:
        bodies: where the links with geometry are.
        shapes: link -> tuple of :class:`Shape` (the robot's geometry).
        link_pairs: ``(a, b)`` link-name pairs to check.
        obstacles: :class:`Obstacle` list; checked against every moving link.
        margin: ``collision_margin`` [m], the smallest allowed distance.

    Attributes:
        ia, ib: ``(SP,)`` sphere pairs (pairs of moving links, or of two fixed links).
        so_s, so_o: ``(SO,)`` sphere-primitive pairs (a moving link's sphere against a
            fixed link's shape or an obstacle).
    """

    def __init__(self, bodies: Bodies, shapes: dict, link_pairs, obstacles=(),
                 margin: float = 0.0):
        if not np.isfinite(margin) or margin < 0.0:
            raise ValueError(f"collision_margin {margin!r}: expected a finite value >= 0 [m]")
        self.bodies, self.margin = bodies, float(margin)
        self._index = {name: i for i, name in enumerate(bodies.links)}
        body, centers, radii = [], [], []
        for name in bodies.links:
            for shape in shapes.get(name, ()):
                c, r = shape_spheres(shape)
                body += [self._index[name]] * len(r)
                centers.append(c)
                radii.append(r)
        self.s_body = np.array(body, dtype=np.int64)
        self.s_center = np.concatenate(centers) if centers else np.zeros((0, 3))
        self.s_radius = np.concatenate(radii) if radii else np.zeros(0)
        self.moving_spheres = np.flatnonzero(bodies.moving[self.s_body]) \
            if len(self.s_body) else np.zeros(0, dtype=np.int64)
        self.link_pairs = [tuple(p) for p in link_pairs]
        self._pack_pairs(shapes)
        self.set_obstacles(obstacles)

    def _spheres_of(self, link: str) -> np.ndarray:
        return np.flatnonzero(self.s_body == self._index[link])

    def _pack_pairs(self, shapes: dict) -> None:
        ia, ib, ss_group, self._link_prims, link_so = [], [], [], [], ([], [], [])
        for k, (a, b) in enumerate(self.link_pairs):
            ma, mb = (bool(self.bodies.moving[self._index[x]]) for x in (a, b))
            if ma != mb:  # one fixed: its shapes as primitives against the moving spheres
                moving, fixed = (a, b) if ma else (b, a)
                T = self.bodies.T_frame_link[self._index[fixed]]
                for shape in shapes[fixed]:
                    o = len(self._link_prims)
                    self._link_prims.append(_primitive(fixed, shape, T))
                    s = self._spheres_of(moving)
                    link_so[0].extend(s)
                    link_so[1].extend([o] * len(s))
                    link_so[2].extend([k] * len(s))
                continue
            sa, sb = self._spheres_of(a), self._spheres_of(b)
            ia += np.repeat(sa, len(sb)).tolist()
            ib += np.tile(sb, len(sa)).tolist()
            ss_group += [k] * (len(sa) * len(sb))
        self.ia, self.ib = np.array(ia, dtype=np.int64), np.array(ib, dtype=np.int64)
        self.ss_group = np.array(ss_group, dtype=np.int64)
        self._link_so = tuple(np.array(x, dtype=np.int64) for x in link_so)

    def set_obstacles(self, obstacles) -> None:
        """Replace the obstacles (static and live together)."""
        self.obstacles = list(obstacles)
        prims = self._link_prims + [_primitive(o.name, o.shape, np.eye(4))
                                    for o in self.obstacles]
        self.o_name = [p[0] for p in prims]
        self.o_kind = np.array([p[1] for p in prims], dtype=np.int64)
        self.o_inv = np.array([p[2] for p in prims]).reshape(-1, 4, 4)
        self.o_par = np.array([p[3] for p in prims]).reshape(-1, 3)
        first, M = len(self._link_prims), len(self.moving_spheres)
        obst = np.arange(first, len(prims), dtype=np.int64)
        self.so_s = np.concatenate([self._link_so[0], np.repeat(self.moving_spheres, len(obst))])
        self.so_o = np.concatenate([self._link_so[1], np.tile(obst, M)])
        self.so_group = np.concatenate([self._link_so[2], np.full(M * len(obst), -1)])
        self._by_primitive = [(o, sel, self.so_s[sel]) for o in np.unique(self.so_o)
                              for sel in [np.flatnonzero(self.so_o == o)]]
        self._packed = None  # kernels.pack's copy, for these obstacles

    # ------------------------------------------------------------------ numpy
    def centers(self, q) -> np.ndarray:
        """``(B, n) -> (B, S, 3)`` sphere centres in the base frame."""
        T = self.bodies.poses(q)[:, self.s_body]
        return (T[..., :3, :3] @ self.s_center[..., None])[..., 0] + T[..., :3, 3]

    def sphere_pair_distances(self, c: np.ndarray) -> np.ndarray:
        """``(B, S, 3)`` centres -> ``(B, SP)`` distances of the sphere pairs [m]."""
        return np.linalg.norm(c[:, self.ia] - c[:, self.ib], axis=-1) \
            - self.s_radius[self.ia] - self.s_radius[self.ib]

    def primitive_distances(self, c: np.ndarray) -> np.ndarray:
        """``(B, S, 3)`` centres -> ``(B, SO)`` distances of the sphere-primitive pairs."""
        out = np.empty((c.shape[0], len(self.so_s)))
        for o, sel, spheres in self._by_primitive:
            p = sd.to_frame(self.o_inv[o], c[:, spheres])
            kind, par = self.o_kind[o], self.o_par[o]
            if kind == 0:
                d = sd.box(p, par)
            elif kind == 1:
                d = sd.sphere(p, par[0])
            elif kind == 2:
                d = sd.cylinder(p, par[0], par[1])
            else:
                d = sd.halfspace(p)
            out[:, sel] = d - self.s_radius[spheres]
        return out

    def pair_distances(self, c: np.ndarray) -> np.ndarray:
        """``(B, S, 3)`` centres -> ``(B, P)`` proxy distance of each link pair [m]."""
        out = np.full((c.shape[0], len(self.link_pairs)), np.inf)
        for d, group in ((self.sphere_pair_distances(c), self.ss_group),
                         (self.primitive_distances(c), self.so_group)):
            keep = group >= 0
            if np.any(keep):
                g = group[keep]
                starts = np.flatnonzero(np.r_[True, g[1:] != g[:-1]])
                out[:, g[starts]] = np.minimum(out[:, g[starts]],
                                               np.minimum.reduceat(d[:, keep], starts, axis=1))
        return out

    def clearance(self, q) -> np.ndarray:
        """``q: (B, n) -> (B,)``: the smallest proxy distance of any checked pair or
        obstacle, minus the margin [m] (``inf`` when nothing is checked)."""
        return self.clearance_of_centers(self.centers(q))

    def clearance_of_centers(self, c: np.ndarray) -> np.ndarray:
        """``(B, S, 3)`` sphere centres -> ``(B,)`` clearance [m] (see :meth:`clearance`)."""
        best = np.full(c.shape[0], np.inf)
        if len(self.ia):
            best = np.minimum(best, self.sphere_pair_distances(c).min(1))
        if len(self.so_s):
            best = np.minimum(best, self.primitive_distances(c).min(1))
        return best - self.margin

    def near_pairs(self, q, below: float, T_links=None) -> tuple:
        """``(n,)`` -> ``(link pairs, (link, obstacle index) pairs)`` whose proxy distance
        is below ``below`` [m]: the only ones that can be closer than that exactly.

        With numba loaded, by the compiled broad phase (``T_links (L, 4, 4)``: the chain's
        link frames at ``q``, when known), else :meth:`near_pairs_all`."""
        if "numba" in sys.modules:
            return self._near_pairs_compiled(q, below, T_links)
        return self.near_pairs_all(q, below)

    def near_pairs_all(self, q, below: float) -> tuple:
        """:meth:`near_pairs` on every sphere pair (numpy)."""
        c = self.centers(np.asarray(q, dtype=float)[None])
        pairs, obstacles = set(), set()
        if len(self.ia):
            hit = self.sphere_pair_distances(c)[0] < below
            pairs |= {self.link_pairs[g] for g in np.unique(self.ss_group[hit])}
        if len(self.so_s):
            for k in np.flatnonzero(self.primitive_distances(c)[0] < below):
                if self.so_group[k] >= 0:
                    pairs.add(self.link_pairs[self.so_group[k]])
                else:
                    obstacles.add((self.bodies.links[self.s_body[self.so_s[k]]],
                                   int(self.so_o[k]) - len(self._link_prims)))
        return sorted(pairs), sorted(obstacles)

    def _near_pairs_compiled(self, q, below: float, T_links=None) -> tuple:
        from .compiled import near_groups
        from .kernels import group_keys, pack

        chain = self.bodies.chain
        params, keys = pack(self, chain), group_keys(self, chain)
        if T_links is None:
            T_links = chain.fk_links(np.asarray(q, dtype=float)[None])[0]
        flags = np.zeros(len(keys), dtype=np.bool_)
        near_groups(np.ascontiguousarray(T_links, dtype=float), params, float(below), flags)
        pairs, obstacles = set(), set()
        for k in np.flatnonzero(flags).tolist():
            kind, key = keys[k]
            (pairs if kind == "pair" else obstacles).add(key)
        return sorted(pairs), sorted(obstacles)

    def closest(self, q) -> tuple:
        """``(n,)`` -> ``(distance [m], body a, body b)`` of the closest proxy pair."""
        c = self.centers(np.asarray(q, dtype=float)[None])
        best = (np.inf, "", "")
        if len(self.ia):
            d = self.sphere_pair_distances(c)[0]
            k = int(np.argmin(d))
            best = (float(d[k]),) + tuple(self.link_pairs[self.ss_group[k]])
        if len(self.so_s):
            d = self.primitive_distances(c)[0]
            k = int(np.argmin(d))
            if d[k] < best[0]:
                link = self.bodies.links[self.s_body[self.so_s[k]]]
                best = (float(d[k]), link, self.o_name[self.so_o[k]])
        return best

    def link_frame_centers(self, chain) -> tuple:
        """The sphere centres in the chain's link frames (``chain.link_names``).

        Returns:
            ``(frame (S,), centers (S, 3))``: per sphere the index of the link frame it
            moves with (``-1``: the base frame), and its centre in that frame.
        """
        cached = getattr(self, "_frame_centers", None)
        if cached is not None and cached[0] is chain:  # once per chain (every solve binds)
            return cached[1], cached[2]
        out_frame = np.full(len(self.s_body), -1, dtype=np.int64)
        out = np.empty((len(self.s_body), 3))
        for body in np.unique(self.s_body):
            s, e = self.s_body == body, self.bodies.frame[body]
            T = self.bodies.T_frame_link[body]
            if e >= 0:
                j = int(np.flatnonzero(chain.link_element == e)[0])
                T = np.linalg.inv(chain.link_offset[j]) @ T
                out_frame[s] = j
            out[s] = self.s_center[s] @ T[:3, :3].T + T[:3, 3]
        self._frame_centers = (chain, out_frame, out)
        return out_frame, out
