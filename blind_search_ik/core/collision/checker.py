"""``CollisionChecker``: one chain's geometry, pairs, obstacles, proxies and exact check."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .bodies import Bodies
from .clearance import ProxyClearance
from .exact import ExactChecker
from .geometry import RobotGeometry, load_geometry
from .pairs import select_pairs


@dataclass(frozen=True)
class Verdict:
    """The exact check of one configuration.

    Attributes:
        ok: the exact distance is at least the margin.
        distance: exact signed distance [m] of the closest checked pair (``inf``: none).
        body_a, body_b: the closest pair (a link, and a link or an obstacle name).
        margin: the ``collision_margin`` [m] it was checked against.
    """

    ok: bool
    distance: float
    body_a: str
    body_b: str
    margin: float

    @property
    def reason(self) -> str:
        """``""`` when ok, else the pair and its distance against the margin."""
        if self.ok:
            return ""
        return (f"collision: {self.body_a} and {self.body_b} at {self.distance:.4f} m "
                f"(collision_margin {self.margin:.4f} m)")


class CollisionChecker:
    """Collision checking for one chain of a robot model.

    Args:
        geometry: a :class:`RobotGeometry`, or anything :func:`load_geometry` takes.
        chain: the chain cut out of the same model.
        margin: ``collision_margin`` [m], the smallest allowed distance.
        obstacles: static :class:`~.scene.Obstacle` list (base frame).
        positions: joint values for joints outside the chain (default 0).
        srdf: SRDF text or path (its ``<disable_collisions>`` pairs).
        **pair_options: :func:`select_pairs` options (``n_samples``, ``seed``, ...).
    """

    def __init__(self, geometry, chain, margin: float = 0.0, obstacles=(), positions=None,
                 srdf=None, **pair_options):
        self.geometry = geometry if isinstance(geometry, RobotGeometry) else \
            load_geometry(geometry)
        self.chain, self.positions = chain, dict(positions or {})
        self.pairs = select_pairs(self.geometry, chain, self.positions, srdf, **pair_options)
        self.static, self.live = list(obstacles), []
        self._margin = margin
        self._build()

    def _build(self) -> None:
        links = sorted(self.geometry.shapes)
        bodies = Bodies(self.geometry.model, self.chain, links, self.positions)
        checked = [p for p in self.pairs.checked
                   if bodies.moving[links.index(p[0])] or bodies.moving[links.index(p[1])]]
        obstacles = self.static + self.live
        self.bodies = bodies
        self.proxy = ProxyClearance(bodies, self.geometry.shapes, checked, obstacles,
                                    self._margin)
        self.exact = ExactChecker(bodies, self.geometry.shapes, checked, obstacles)

    def set_positions(self, positions: dict) -> None:
        """Move the links outside the chain to measured joint positions (joint name ->
        value; missing joints: 0). The checked pairs stay those selected at construction;
        solves bound after this call see the new poses."""
        self.positions = dict(positions)
        self._build()

    @property
    def margin(self) -> float:
        """``collision_margin`` [m]."""
        return self.proxy.margin

    @property
    def has_geometry(self) -> bool:
        """True when some link that moves with the chain has collision geometry."""
        return bool(np.any(self.bodies.moving))

    def T_base_frame(self, frame: str) -> np.ndarray:
        """``(4, 4)`` pose of a frame the chain does not move (the base frame or a URDF
        link), at the configured joint positions; for obstacle specs and markers.

        Raises:
            ValueError: for an unknown link or one that moves with the chain, naming
                the frames allowed.
        """
        model, chain = self.geometry.model, self.chain
        moved = set(chain.link_names)
        for link in model.links:
            if any(j.child in moved for j in model.path_to_root(link)):
                moved.add(link)
        allowed = [l for l in model.links if l not in moved]
        if frame not in allowed:
            raise ValueError(f"frame {frame!r}: expected the base frame or a link the chain "
                             f"does not move ({', '.join(allowed)})")
        return model.T_link_link(chain.base_link, frame, self.positions)

    def set_live_obstacles(self, obstacles) -> None:
        """Replace the live obstacles (the static ones stay)."""
        self.live = list(obstacles)
        self.proxy.set_obstacles(self.static + self.live)
        self.exact.set_obstacles(self.static + self.live)

    def obstacles_all(self) -> list:
        """The static and the live obstacles."""
        return self.static + self.live

    def clearance(self, q) -> np.ndarray:
        """Proxy clearance ``q: (B, n) -> (B,)`` [m] (distance minus the margin)."""
        return self.proxy.clearance(q)

    def verify(self, q) -> Verdict:
        """The exact check of one configuration ``q: (n,)``."""
        q = np.asarray(q, dtype=float)
        if q.shape != (self.chain.n,):
            raise ValueError(f"verify: expected q of shape ({self.chain.n},), got {q.shape}")
        d, a, b = self.exact.closest(q)
        return Verdict(bool(d >= self.margin), float(d), a, b, self.margin)

    def verify_within(self, q, below: float | None = None, T_links=None) -> Verdict:
        """:meth:`verify` where only distances below ``below`` [m] (at least the margin,
        its default) matter: coal only on the pairs the proxies find nearer, and of those
        only the shapes it cannot prove farther. The same ``ok``, and below ``below`` the
        same distance and bodies; ``distance`` is ``inf`` (``body_a``, ``body_b`` empty) when
        nothing is nearer. ``T_links (L, 4, 4)``: the chain's link frames at ``q``."""
        q = np.asarray(q, dtype=float)
        if q.shape != (self.chain.n,):
            raise ValueError(f"verify_within: expected q of shape ({self.chain.n},), got "
                             f"{q.shape}")
        below = self.margin if below is None else float(below)
        if below < self.margin:
            raise ValueError(f"verify_within: below {below!r} m must be at least "
                             f"collision_margin {self.margin!r} m")
        pairs, obstacles = self.proxy.near_pairs(q, below, T_links)
        d, a, b = (np.inf, "", "") if not pairs and not obstacles else \
            self.exact.closest(q, pairs, obstacles, below, T_links)
        return Verdict(bool(d >= self.margin), float(d), a, b, self.margin)

    def exact_violation(self, q, margin: float | None = None, T_links=None) -> float:
        """``max(0, margin - exact distance)`` [m] of ``q: (n,)``, with coal only on the
        pairs the proxies find closer than ``margin`` (default ``collision_margin``): the
        others are at least that far exactly. Of those, coal measures only the shapes its
        collision test finds within the margin (the verdict and the violation are the same
        as measuring every pair). ``T_links (L, 4, 4)``: the chain's link frames at ``q``,
        when known."""
        margin = self.margin if margin is None else float(margin)
        pairs, obstacles = self.proxy.near_pairs(q, margin, T_links)
        if not pairs and not obstacles:
            return 0.0
        return max(0.0, margin - self.exact.closest(q, pairs, obstacles, margin, T_links)[0])
