"""The exact check, with coal (the pinocchio team's maintained FCL successor).

Primitives are coal primitives (exact signed distances); meshes are coal BVH models
of their triangles. No distance code of our own is involved. Where only distances below
a bound matter, coal's collision test with that security margin skips the pairs farther
apart, on a mesh's convex hull first (which contains the mesh).
"""

from __future__ import annotations

import numpy as np

from .bodies import Bodies

# [m] added to the security margin of the collision test that skips far pairs: a pair
# within this of the bound is measured, so coal's test tolerance never decides a verdict
PAD = 1e-4
KEPT = 16  # distances kept per pair of shapes, the latest first


def coal_geometry(shape):
    """The coal collision geometry of a :class:`Shape` (in the shape frame)."""
    import coal

    if shape.kind == "box":
        return coal.Box(*map(float, shape.size))
    if shape.kind == "sphere":
        return coal.Sphere(float(shape.size[0]))
    if shape.kind == "cylinder":
        return coal.Cylinder(float(shape.size[0]), float(shape.size[1]))
    if shape.kind == "plane":
        return coal.Halfspace(np.array([0.0, 0.0, 1.0]), 0.0)
    model = coal.BVHModelOBBRSS()
    model.beginModel(len(shape.faces), len(shape.vertices))
    vertices, triangles = coal.StdVec_Vec3s(), coal.StdVec_Triangle()
    vertices.extend(np.asarray(v, dtype=float) for v in shape.vertices)
    triangles.extend(coal.Triangle(int(a), int(b), int(c)) for a, b, c in shape.faces)
    model.addSubModel(vertices, triangles)
    model.endModel()
    return model


def _entry(shape) -> list:
    """``[coal geometry, T_frame_shape, convex hull, centre (3,), radius, (centre, 1)]`` of
    a shape: a primitive is its own hull, a mesh's is built on first use (:func:`_hull`);
    the centre and radius [m] (its frame) of a sphere around it."""
    geometry = coal_geometry(shape)
    points = shape.local_points()
    if len(points):
        centre = 0.5 * (points.min(0) + points.max(0))
        radius = float(np.max(np.linalg.norm(points - centre, axis=1)))
    else:  # a half-space: no bounding sphere
        centre, radius = np.zeros(3), np.inf
    return [geometry, shape.T_frame_shape, None if shape.kind == "mesh" else geometry,
            centre, radius, np.append(centre, 1.0)]


def _rigid_inverse(T: np.ndarray) -> np.ndarray:
    out = np.eye(4)
    out[:3, :3] = T[:3, :3].T
    out[:3, 3] = -T[:3, :3].T @ T[:3, 3]
    return out


def _hull(entry: list):
    """The convex hull of an :func:`_entry` (it contains the shape), or None when qhull
    cannot build one (a flat mesh)."""
    if entry[2] is None:
        try:
            entry[0].buildConvexHull(False, "Qt")
            entry[2] = entry[0].convex or False
        except (RuntimeError, ValueError):  # qhull's refusal (too few or flat points)
            entry[2] = False
    return entry[2] or None


def _transform(T: np.ndarray):
    import coal

    return coal.Transform3s(np.ascontiguousarray(T[:3, :3]), np.ascontiguousarray(T[:3, 3]))


class ExactChecker:
    """Exact distances of the same pairs and obstacles as the proxies.

    Args:
        bodies: where the links are.
        shapes: link -> tuple of :class:`Shape`.
        link_pairs: ``(a, b)`` link pairs to check.
        obstacles: :class:`Obstacle` list, checked against every moving link.
    """

    def __init__(self, bodies: Bodies, shapes: dict, link_pairs, obstacles=()):
        self.bodies = bodies
        self._index = {name: i for i, name in enumerate(bodies.links)}
        self._geoms = {name: [_entry(s) for s in shapes.get(name, ())] for name in bodies.links}
        self.link_pairs = [tuple(p) for p in link_pairs]
        # coal calls made: collision tests, distances, hull (or primitive) distances; and
        # pairs found apart by a kept distance
        self.tests = self.distances = self.bounds = self.kept_hits = 0
        self._requests = {}  # security margin -> coal's collision request
        self._memo = {}  # (id(entry a), id(entry b)) -> poses X0^-1 (K, 4, 4), distances (K,)
        self.set_obstacles(obstacles)

    def set_obstacles(self, obstacles) -> None:
        """Replace the obstacles."""
        self.obstacles = list(obstacles)
        self._obst = [_entry(o.shape) for o in self.obstacles]
        self._memo = {}  # the kept distances name the entries by id

    def _request(self, below: float):
        """coal's collision request at the security margin ``below`` + :data:`PAD`."""
        request = self._requests.get(below)
        if request is None:
            import coal

            request = coal.CollisionRequest()
            request.security_margin = float(below) + PAD
            request.enable_contact = False
            self._requests[below] = request
        return request

    def _distance(self, ea, Ta, eb, Tb, below: float = np.inf) -> float:
        """Exact signed distance [m] of two shapes (:func:`_entry`); ``inf`` when ``below``
        is finite and they are found at least ``below`` apart: by a distance kept from an
        earlier pose (:meth:`_kept`), else by their convex hulls' distance, else by coal's
        collision test of the shapes."""
        import coal

        ga, gb = ea[0], eb[0]
        if below < np.inf:
            if ea[4] > eb[4]:  # the smaller one moves in the other's frame
                ea, Ta, eb, Tb, ga, gb = eb, Tb, ea, Ta, gb, ga
            key, X = (id(ea), id(eb)), _rigid_inverse(Tb) @ Ta
            if self._kept(key, X, ea, below):
                return np.inf
        ta, tb = _transform(Ta), _transform(Tb)
        if below < np.inf:
            ha, hb = _hull(ea), _hull(eb)
            if ha is not None and hb is not None:
                self.bounds += 1
                d = coal.distance(ha, ta, hb, tb, coal.DistanceRequest(),
                                  coal.DistanceResult())
                if d >= below + PAD:  # the hulls contain the shapes: at least as far apart
                    self._keep(key, X, float(d))
                    return np.inf
                if ha is ga and hb is gb:  # primitives: that is their exact distance
                    return float(d)
            self.tests += 1
            if coal.collide(ga, ta, gb, tb, self._request(below), coal.CollisionResult()) == 0:
                return np.inf
        self.distances += 1
        result = coal.DistanceResult()
        d = coal.distance(ga, ta, gb, tb, coal.DistanceRequest(), result)
        if d > 0.0:  # BVH models report 0 or a lower bound when they touch: ask collide
            hit = coal.CollisionResult()
            if coal.collide(ga, ta, gb, tb, coal.CollisionRequest(), hit) > 0:
                return min(0.0, float(d))
        return float(d)

    def _kept(self, key, X: np.ndarray, ea, below: float) -> bool:
        """Whether a distance kept for this pair of shapes at an earlier pose ``X0`` of
        shape a in b's frame still proves them ``below`` (+ PAD) apart at ``X``: from X0
        to X no point of a's bounding sphere (centre c, radius r) moves farther than
        ``|D c - c| + |R_D - I| r``, ``D = X0^-1 X`` (``|R - I| = sqrt(3 - trace R)``)."""
        kept = self._memo.get(key)
        if kept is None:
            return False
        X0_inv, d0 = kept
        c1 = ea[5]  # (c, 1)
        moved = np.linalg.norm(X0_inv @ (X @ c1) - c1, axis=1)  # |D c - c|
        trace = np.einsum("kij,ji->k", X0_inv[:, :3, :3], X[:3, :3])  # trace of R_D
        moved += ea[4] * np.sqrt(np.maximum(3.0 - trace, 0.0))
        if (d0 - moved >= below + PAD).any():
            self.kept_hits += 1
            return True
        return False

    def _keep(self, key, X: np.ndarray, d: float) -> None:
        """Keep the distance ``d`` of a pair of shapes at pose ``X`` (the last
        :data:`KEPT` per pair; replaced whole, so a reader on another thread sees a
        consistent set)."""
        kept = self._memo.get(key)
        X_inv = _rigid_inverse(X)[None]
        if kept is None:
            self._memo[key] = (X_inv, np.array([d]))
        else:
            self._memo[key] = (np.concatenate([X_inv, kept[0][:KEPT - 1]]),
                               np.concatenate([[d], kept[1][:KEPT - 1]]))

    def _body_distance(self, geoms_a, T_a, geoms_b, T_b, below: float = np.inf) -> float:
        return min((self._distance(ea, T_a @ ea[1], eb, T_b @ eb[1], below)
                    for ea in geoms_a for eb in geoms_b), default=np.inf)

    def closest(self, q, link_pairs=None, link_obstacles=None, below: float = np.inf,
                T_links=None) -> tuple:
        """``(n,)`` -> ``(distance [m], body a, body b)`` of the closest checked pair or
        obstacle (``(inf, "", "")`` when nothing is checked); only the given link pairs
        and ``(link, obstacle index)`` pairs when given.

        With a finite ``below`` [m], only distances below it are measured: coal's
        collision test with a security margin of ``below`` (plus :data:`PAD`) skips
        every pair of shapes farther apart (``(inf, "", "")`` when none is nearer).
        ``T_links (L, 4, 4)``: the chain's link frames at ``q``, when known."""
        T = self.bodies.poses(np.asarray(q, dtype=float)[None])[0] if T_links is None else \
            self.bodies.poses_from_links(T_links)
        best = (np.inf, "", "")
        for a, b in self.link_pairs if link_pairs is None else link_pairs:
            d = self._body_distance(self._geoms[a], T[self._index[a]], self._geoms[b],
                                    T[self._index[b]], below)
            if d < best[0]:
                best = (d, a, b)
        if link_obstacles is None:
            link_obstacles = [(str(name), o) for name in
                              np.array(self.bodies.links)[self.bodies.moving]
                              for o in range(len(self.obstacles))]
        for name, o in link_obstacles:
            d = self._body_distance(self._geoms[name], T[self._index[name]], [self._obst[o]],
                                    np.eye(4), below)
            if d < best[0]:
                best = (d, name, self.obstacles[o].name)
        return best

    def colliding_pairs(self, q, links_a, links_b) -> list:
        """Pairs ``(a, b)`` of the given link lists whose exact shapes touch at ``q``."""
        T = self.bodies.poses(np.asarray(q, dtype=float)[None])[0]
        out = []
        for a, b in zip(links_a, links_b):
            d = self._body_distance(self._geoms[a], T[self._index[a]], self._geoms[b],
                                    T[self._index[b]])
            if d <= 0.0:
                out.append((a, b))
        return out
