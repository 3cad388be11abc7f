"""Closed-form signed distances of points to primitives (batched numpy).

Each takes points ``p: (..., 3)`` in the primitive's own frame and returns ``(...)``
signed distances [m] (negative inside). A sphere of radius r at p is at the point's
distance minus r.
"""

from __future__ import annotations

import numpy as np


def to_frame(T_frame_base: np.ndarray, p: np.ndarray) -> np.ndarray:
    """Points ``p (..., 3)`` in the base frame -> the frame of ``T_frame_base`` (4, 4)."""
    return p @ T_frame_base[:3, :3].T + T_frame_base[:3, 3]


def box(p: np.ndarray, half: np.ndarray) -> np.ndarray:
    """Signed distance to the box ``|x_i| <= half_i``."""
    d = np.abs(p) - half
    outside = np.linalg.norm(np.maximum(d, 0.0), axis=-1)
    return outside + np.minimum(d.max(-1), 0.0)


def sphere(p: np.ndarray, radius: float) -> np.ndarray:
    """Signed distance to the ball of ``radius`` at the origin."""
    return np.linalg.norm(p, axis=-1) - radius


def cylinder(p: np.ndarray, radius: float, half_length: float) -> np.ndarray:
    """Signed distance to the solid cylinder of ``radius``, ``|z| <= half_length``."""
    d = np.stack([np.hypot(p[..., 0], p[..., 1]) - radius, np.abs(p[..., 2]) - half_length],
                 -1)
    return np.linalg.norm(np.maximum(d, 0.0), axis=-1) + np.minimum(d.max(-1), 0.0)


def halfspace(p: np.ndarray) -> np.ndarray:
    """Signed distance to the half-space ``z <= 0``."""
    return p[..., 2]


def shape_distance(shape, p_base: np.ndarray) -> np.ndarray:
    """Signed distance of base-frame points ``(..., 3)`` to an obstacle :class:`Shape`
    (box, sphere, cylinder or plane) placed at ``shape.T_frame_shape``."""
    p = to_frame(np.linalg.inv(shape.T_frame_shape), p_base)
    if shape.kind == "box":
        return box(p, 0.5 * shape.size)
    if shape.kind == "sphere":
        return sphere(p, shape.size[0])
    if shape.kind == "cylinder":
        return cylinder(p, shape.size[0], 0.5 * shape.size[1])
    if shape.kind == "plane":
        return halfspace(p)
    raise ValueError(f"obstacle kind {shape.kind!r}: expected box, sphere, cylinder or plane")
