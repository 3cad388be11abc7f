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
    """``[coal geometry, T_frame_shape, convex hull]`` of a shape: a primitive is its own
    hull; a mesh's is built on first use (:func:`_hull`)."""
    geometry = coal_geometry(shape)
    return [geometry, shape.T_frame_shape, None if shape.kind == "mesh" else geometry]


def _hull(entry: list):
    """The convex hull of an :func:`_entry` (it contains the shape)."""
    if entry[2] is None:
        entry[0].buildConvexHull(False, "Qt")
        entry[2] = entry[0].convex
    return entry[2]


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
        self.tests = self.distances = 0  # coal calls made: collision tests, distances
        self._requests = {}  # security margin -> coal's collision request
        self.set_obstacles(obstacles)

    def set_obstacles(self, obstacles) -> None:
        """Replace the obstacles."""
        self.obstacles = list(obstacles)
        self._obst = [_entry(o.shape) for o in self.obstacles]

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
        is finite and coal's collision test finds them at least ``below`` apart."""
        import coal

        ga, gb = ea[0], eb[0]
        ta, tb = _transform(Ta), _transform(Tb)
        if below < np.inf:
            request = self._request(below)
            ha, hb = _hull(ea), _hull(eb)
            if ha is not ga or hb is not gb:  # a mesh: its convex hull first (it holds it)
                self.tests += 1
                if coal.collide(ha, ta, hb, tb, request, coal.CollisionResult()) == 0:
                    return np.inf
            self.tests += 1
            if coal.collide(ga, ta, gb, tb, request, coal.CollisionResult()) == 0:
                return np.inf
        self.distances += 1
        result = coal.DistanceResult()
        d = coal.distance(ga, ta, gb, tb, coal.DistanceRequest(), result)
        if d > 0.0:  # BVH models report 0 or a lower bound when they touch: ask collide
            hit = coal.CollisionResult()
            if coal.collide(ga, ta, gb, tb, coal.CollisionRequest(), hit) > 0:
                return min(0.0, float(d))
        return float(d)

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
