"""The proxy clearance: signed distance [m] of the closest checked pair, minus the margin.

Robot links are covered by spheres (:mod:`.spheres`); obstacles keep their exact
primitive form, so a sphere-obstacle distance is closed-form. Link-link pairs use
sphere-sphere distances. The proxies are conservative: the proxy clearance is never
above the exact one for separated bodies.
"""

from __future__ import annotations

import numpy as np

from . import distances as sd
from .bodies import Bodies
from .spheres import shape_spheres

KIND_CODES = {"box": 0, "sphere": 1, "cylinder": 2, "plane": 3}


class ProxyClearance:
    """Sphere proxies of the robot's links and the obstacles, packed in arrays.

    Args:
        bodies: where the links with geometry are.
        shapes: link -> tuple of :class:`Shape` (the robot's geometry).
        link_pairs: ``(a, b)`` link-name pairs to check (at least one moving).
        obstacles: :class:`Obstacle` list; checked against every moving link.
        margin: ``collision_margin`` [m], the smallest allowed distance.
    """

    def __init__(self, bodies: Bodies, shapes: dict, link_pairs, obstacles=(),
                 margin: float = 0.0):
        if not np.isfinite(margin) or margin < 0.0:
            raise ValueError(f"collision_margin {margin!r}: expected a finite value >= 0 [m]")
        self.bodies, self.margin = bodies, float(margin)
        index = {name: i for i, name in enumerate(bodies.links)}
        body, centers, radii = [], [], []
        for name in bodies.links:
            for shape in shapes.get(name, ()):
                c, r = shape_spheres(shape)
                body += [index[name]] * len(r)
                centers.append(c)
                radii.append(r)
        self.s_body = np.array(body, dtype=np.int64)
        self.s_center = np.concatenate(centers) if centers else np.zeros((0, 3))
        self.s_radius = np.concatenate(radii) if radii else np.zeros(0)
        self.link_pairs = [tuple(p) for p in link_pairs]
        self._pack_pairs(index)
        self.set_obstacles(obstacles)

    def _pack_pairs(self, index: dict) -> None:
        of = {b: np.flatnonzero(self.s_body == b) for b in range(len(self.bodies.links))}
        ia, ib, start = [], [], []
        for a, b in self.link_pairs:
            sa, sb = of[index[a]], of[index[b]]
            start.append(len(ia))
            ia += np.repeat(sa, len(sb)).tolist()
            ib += np.tile(sb, len(sa)).tolist()
        self.ia, self.ib = np.array(ia, dtype=np.int64), np.array(ib, dtype=np.int64)
        self.pair_start = np.array(start, dtype=np.int64)
        self.moving_spheres = np.flatnonzero(self.bodies.moving[self.s_body]) \
            if len(self.s_body) else np.zeros(0, dtype=np.int64)

    def set_obstacles(self, obstacles) -> None:
        """Replace the obstacles (static and live together)."""
        self.obstacles = list(obstacles)
        O = len(self.obstacles)
        self.o_kind = np.array([KIND_CODES[o.shape.kind] for o in self.obstacles], np.int64)
        self.o_inv = np.array([np.linalg.inv(o.shape.T_frame_shape) for o in self.obstacles]
                              ).reshape(O, 4, 4)
        par = np.zeros((O, 3))
        for k, o in enumerate(self.obstacles):
            size = o.shape.size
            par[k, :len(size)] = size * (0.5 if o.shape.kind in ("box",) else 1.0)
            if o.shape.kind == "cylinder":
                par[k, 1] = 0.5 * size[1]
        self.o_par = par

    # ------------------------------------------------------------------ numpy
    def centers(self, q) -> np.ndarray:
        """``(B, n) -> (B, S, 3)`` sphere centres in the base frame."""
        T = self.bodies.poses(q)[:, self.s_body]
        return (T[..., :3, :3] @ self.s_center[..., None])[..., 0] + T[..., :3, 3]

    def pair_distances(self, c: np.ndarray) -> np.ndarray:
        """``(B, S, 3)`` centres -> ``(B, P)`` proxy distance of each link pair [m]."""
        if len(self.ia) == 0:
            return np.full((c.shape[0], len(self.link_pairs)), np.inf)
        d = np.linalg.norm(c[:, self.ia] - c[:, self.ib], axis=-1) \
            - self.s_radius[self.ia] - self.s_radius[self.ib]
        return np.minimum.reduceat(d, self.pair_start, axis=1)

    def obstacle_distances(self, c: np.ndarray) -> np.ndarray:
        """``(B, S, 3)`` centres -> ``(B, M, O)`` of the moving spheres to each obstacle."""
        cm, r = c[:, self.moving_spheres], self.s_radius[self.moving_spheres]
        out = np.empty(cm.shape[:2] + (len(self.obstacles),))
        for k in range(len(self.obstacles)):
            p = sd.to_frame(self.o_inv[k], cm)
            kind, par = self.o_kind[k], self.o_par[k]
            if kind == 0:
                out[..., k] = sd.box(p, par)
            elif kind == 1:
                out[..., k] = sd.sphere(p, par[0])
            elif kind == 2:
                out[..., k] = sd.cylinder(p, par[0], par[1])
            else:
                out[..., k] = sd.halfspace(p)
            out[..., k] -= r
        return out

    def clearance(self, q) -> np.ndarray:
        """``q: (B, n) -> (B,)``: the smallest proxy distance of any checked pair or
        obstacle, minus the margin [m] (``inf`` when nothing is checked)."""
        return self.clearance_of_centers(self.centers(q))

    def clearance_of_centers(self, c: np.ndarray) -> np.ndarray:
        """``(B, S, 3)`` sphere centres -> ``(B,)`` clearance [m] (see :meth:`clearance`)."""
        best = np.full(c.shape[0], np.inf)
        if self.link_pairs:
            best = np.minimum(best, self.pair_distances(c).min(1))
        if self.obstacles and len(self.moving_spheres):
            best = np.minimum(best, self.obstacle_distances(c).min((1, 2)))
        return best - self.margin

    def link_frame_centers(self, chain) -> tuple:
        """The sphere centres in the chain's link frames (``chain.link_names``).

        Returns:
            ``(frame (S,), centers (S, 3))``: per sphere the index of the link frame it
            moves with (``-1``: the base frame), and its centre in that frame.
        """
        frames = self.bodies.frame[self.s_body]
        out_frame = np.full(len(frames), -1, dtype=np.int64)
        out = np.empty((len(frames), 3))
        for s, e in enumerate(frames):
            T = self.bodies.T_frame_link[self.s_body[s]]
            if e >= 0:
                j = int(np.flatnonzero(chain.link_element == e)[0])
                T = np.linalg.inv(chain.link_offset[j]) @ T
                out_frame[s] = j
            out[s] = T[:3, :3] @ self.s_center[s] + T[:3, 3]
        return out_frame, out

    def closest(self, q) -> tuple:
        """``(n,)`` -> ``(distance [m], body a, body b)`` of the closest proxy pair."""
        c = self.centers(np.asarray(q, dtype=float)[None])
        best = (np.inf, "", "")
        if self.link_pairs:
            d = self.pair_distances(c)[0]
            k = int(np.argmin(d))
            best = (float(d[k]),) + tuple(self.link_pairs[k])
        if self.obstacles and len(self.moving_spheres):
            d = self.obstacle_distances(c)[0]
            m, k = np.unravel_index(int(np.argmin(d)), d.shape)
            if d[m, k] < best[0]:
                link = self.bodies.links[self.s_body[self.moving_spheres[m]]]
                best = (float(d[m, k]), link, self.obstacles[k].name)
        return best
