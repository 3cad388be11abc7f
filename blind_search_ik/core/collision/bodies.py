"""Where each link is, in the chain's base frame, as a function of the chain's joints.

A link below a chain element moves with that element's frame; every other link (a
mobile base, a torso, the other arm, a link above the base) is an obstacle fixed at
the configured or measured joint positions.
"""

from __future__ import annotations

import numpy as np


from ..chain import Chain
from ..urdf import RobotModel


class Bodies:
    """The pose of every named link of a model for a batch of chain configurations.

    Args:
        model: the parsed URDF.
        chain: the chain cut out of ``model``.
        links: the links to place (for example those with collision geometry).
        positions: joint name -> value for joints outside the chain (missing: 0).

    Attributes:
        links: the link names, in the order of :meth:`poses`.
        frame: ``(L,)`` per link the chain element it moves with (``-1``: fixed).
        moving: ``(L,)`` True for links that move with the chain.
    """

    def __init__(self, model: RobotModel, chain: Chain, links, positions: dict | None = None):
        self.chain = chain
        self.links = list(links)
        self.positions = dict(positions or {})
        elements = {name: i for i, name in enumerate(chain.element_names)}
        frame, T_frame_link = [], []
        for link in self.links:
            k, T = self._attach(model, link, elements)
            frame.append(k)
            T_frame_link.append(T)
        self.frame = np.array(frame, dtype=int)
        self.moving = self.frame >= 0
        self.T_frame_link = np.array(T_frame_link).reshape(-1, 4, 4)
        self._kernel = chain.kernel(np.arange(len(chain.element_names)))
        # per moving link: the chain link frame that follows its element, and the fixed
        # transform from that frame to the link (for poses_from_links)
        follows = [int(np.flatnonzero(chain.link_element == e)[0])
                   for e in self.frame[self.moving]]
        self._follows = np.array(follows, dtype=np.int64)
        self._T_follow_link = np.linalg.inv(chain.link_offset[self._follows]) @ \
            self.T_frame_link[self.moving] if follows else np.zeros((0, 4, 4))

    def _attach(self, model: RobotModel, link: str, elements: dict):
        T = np.eye(4)
        for joint in model.path_to_root(link):
            if joint.name in elements:
                return elements[joint.name], T
            if joint.child == self.chain.base_link:
                break
            T = model.joint_transform(joint, model._value(joint, self.positions)) @ T
        return -1, model.T_link_link(self.chain.base_link, link, self.positions)

    def element_frames(self, q: np.ndarray) -> np.ndarray:
        """``(B, n) -> (B, m, 4, 4)``: ``T_base_element`` of every chain element."""
        M = self._kernel(self.chain.element_values(q))
        out = np.empty_like(M)
        out[:, 0] = M[:, 0]
        for e in range(1, M.shape[1]):
            out[:, e] = out[:, e - 1] @ M[:, e]
        return out

    def poses(self, q) -> np.ndarray:
        """``T_base_link`` of every link.

        Args:
            q: ``(B, n)`` chain joint values [rad] or [m].

        Returns:
            ``(B, L, 4, 4)`` link poses in the base frame.
        """
        q = np.asarray(q, dtype=float)
        if q.ndim != 2 or q.shape[1] != self.chain.n:
            raise ValueError(f"poses: expected q of shape (B, {self.chain.n}), got {q.shape}")
        B = q.shape[0]
        out = np.broadcast_to(self.T_frame_link, (B,) + self.T_frame_link.shape).copy()
        if np.any(self.moving):
            frames = self.element_frames(q)
            out[:, self.moving] = frames[:, self.frame[self.moving]] @ \
                self.T_frame_link[self.moving]
        return out


    def poses_from_links(self, T_links: np.ndarray) -> np.ndarray:
        """:meth:`poses` of one configuration from the chain's link frames at it.

        Args:
            T_links: ``(L, 4, 4)`` ``chain.fk_links`` of the configuration (the frames
                the moving links follow must be computed).

        Returns:
            ``(links, 4, 4)`` link poses in the base frame.
        """
        out = self.T_frame_link.copy()
        if len(self._follows):
            out[self.moving] = T_links[self._follows] @ self._T_follow_link
        return out


def adjacent_pairs(model: RobotModel, with_geometry) -> set:
    """Pairs of links joined by a joint, skipping links without geometry in between.

    As MoveIt Setup Assistant: a link's adjacent partner is its nearest ancestor that
    has collision geometry.

    Returns:
        ``frozenset({a, b})`` pairs.
    """
    have = set(with_geometry)
    out = set()
    for link in have:
        for joint in model.path_to_root(link):
            if joint.parent in have:
                out.add(frozenset((link, joint.parent)))
                break
    return out


__all__ = ["Bodies", "adjacent_pairs"]
