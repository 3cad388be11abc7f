"""Conservative sphere proxies: every shape lies inside the union of its spheres.

So a proxy distance is never larger than the true distance (for separated bodies),
and a configuration the proxies call clear is clear. The exact check (:mod:`.exact`)
still verifies every answer.
"""

from __future__ import annotations

import numpy as np

from .mesh_cover import mesh_spheres, points_box
from .shapes import Shape

MAX_CELLS_PER_AXIS = 6
__all__ = ["box_spheres", "cylinder_spheres", "mesh_spheres", "points_box", "shape_spheres"]


def box_spheres(half: np.ndarray, max_cells: int = MAX_CELLS_PER_AXIS) -> tuple:
    """Spheres covering the box ``|x_i| <= half_i`` (its frame).

    The box is cut into near-cubic cells (edge about its shortest side, at most
    ``max_cells`` per axis); each cell's circumscribed sphere covers the cell.

    Returns:
        ``(centers (k, 3), radii (k,))`` [m].
    """
    half = np.asarray(half, dtype=float)
    cells = np.clip(np.ceil(half / half.min() - 1e-9), 1, max_cells).astype(int)
    step = 2.0 * half / cells
    axes = [-half[i] + step[i] * (np.arange(cells[i]) + 0.5) for i in range(3)]
    centers = np.stack(np.meshgrid(*axes, indexing="ij"), -1).reshape(-1, 3)
    return centers, np.full(len(centers), 0.5 * float(np.linalg.norm(step)))


def cylinder_spheres(radius: float, length: float, max_cells: int = 2 * MAX_CELLS_PER_AXIS):
    """Spheres covering a cylinder of ``radius`` and ``length`` along z (centred).

    Returns:
        ``(centers (k, 3), radii (k,))`` [m]: slices of length ``length / k``, each
        covered by a sphere of radius ``sqrt(radius^2 + (length / 2k)^2)``.
    """
    k = int(np.clip(np.ceil(length / (2.0 * radius) - 1e-9), 1, max_cells))
    h = length / k
    z = -0.5 * length + h * (np.arange(k) + 0.5)
    centers = np.stack([np.zeros(k), np.zeros(k), z], -1)
    return centers, np.full(k, float(np.hypot(radius, 0.5 * h)))


def shape_spheres(shape: Shape) -> tuple:
    """``(centers (k, 3), radii (k,))`` in the frame the shape is attached to.

    Raises:
        ValueError: for a plane (unbounded: an obstacle, never a robot proxy).
    """
    if shape.kind == "plane":
        raise ValueError("a plane has no sphere proxy; planes are obstacles only")
    T = shape.T_frame_shape
    if shape.kind == "sphere":
        centers, radii = np.zeros((1, 3)), shape.size[:1].copy()
    elif shape.kind == "box":
        centers, radii = box_spheres(0.5 * shape.size)
    elif shape.kind == "cylinder":
        centers, radii = cylinder_spheres(*shape.size)
    else:
        centers, radii = mesh_spheres(shape.vertices, shape.faces)
    return centers @ T[:3, :3].T + T[:3, 3], radii
