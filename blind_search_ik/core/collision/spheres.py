"""Conservative sphere proxies: every shape lies inside the union of its spheres.

So a proxy distance is never larger than the true distance (for separated bodies),
and a configuration the proxies call clear is clear. The exact check (:mod:`.exact`)
still verifies every answer.
"""

from __future__ import annotations

import numpy as np

from .shapes import Shape

MAX_CELLS_PER_AXIS = 6
MAX_MESH_SLABS = 12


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


def points_box(points: np.ndarray) -> tuple:
    """The principal-axes box around points: ``(T_frame_box (4, 4), half (3,))``."""
    centre = points.mean(0)
    _, _, Vt = np.linalg.svd(points - centre, full_matrices=False)
    R = Vt.T if Vt.shape == (3, 3) else np.eye(3)
    if np.linalg.det(R) < 0:
        R[:, 2] = -R[:, 2]
    local = (points - centre) @ R
    lo, hi = local.min(0), local.max(0)
    T = np.eye(4)
    T[:3, :3] = R
    T[:3, 3] = centre + R @ (0.5 * (lo + hi))
    return T, np.maximum(0.5 * (hi - lo), 1e-4)


def _slab_points(local: np.ndarray, edges: np.ndarray, axis: int, z0: float, z1: float):
    """The points of a mesh whose farthest one from any centre is the slab's farthest
    surface point: vertices with ``z0 <= z <= z1`` and the edges' crossings of the
    planes ``z = z0`` and ``z = z1`` (``z`` the coordinate ``axis``)."""
    z = local[:, axis]
    out = [local[(z >= z0) & (z <= z1)]]
    za, zb = z[edges[:, 0]], z[edges[:, 1]]
    for plane in (z0, z1):
        cut = (za - plane) * (zb - plane) < 0.0
        t = (plane - za[cut]) / (zb[cut] - za[cut])
        a, b = local[edges[cut, 0]], local[edges[cut, 1]]
        out.append(a + t[:, None] * (b - a))
    return np.concatenate(out)


def _slabs_along(local, edges, axis, lo, hi, count):
    centers, radii = [], []
    bounds = np.linspace(lo[axis], hi[axis], count + 1)
    for z0, z1 in zip(bounds[:-1], bounds[1:]):
        p = _slab_points(local, edges, axis, z0, z1)
        if len(p) == 0:
            continue
        c = 0.5 * (p.min(0) + p.max(0))
        centers.append(c)
        radii.append(float(np.linalg.norm(p - c, axis=1).max()))
    return np.array(centers).reshape(-1, 3), np.array(radii)


def mesh_spheres(vertices: np.ndarray, faces: np.ndarray,
                 max_slabs: int = MAX_MESH_SLABS) -> tuple:
    """Spheres covering a triangle mesh's surface (and its slices' cross-sections).

    The mesh is cut into slabs across one of its principal axes (the one whose spheres
    have the least total volume), each about as thick as the mesh's half-width across
    that axis. A slab's sphere is centred in the box of the slab's points: the vertices
    in the slab and the edges' crossings of its two planes. The farthest point of a
    clipped triangle is one of those, so every triangle lies inside the spheres.

    Returns:
        ``(centers (k, 3), radii (k,))`` [m] in the mesh's frame.
    """
    vertices = np.asarray(vertices, dtype=float)
    faces = np.asarray(faces, dtype=np.int64)
    T, half = points_box(vertices)
    R = T[:3, :3]
    local = (vertices - T[:3, 3]) @ R
    edges = np.unique(np.sort(np.concatenate([faces[:, [0, 1]], faces[:, [1, 2]],
                                              faces[:, [2, 0]]]), axis=1), axis=0)
    best = None
    for axis in range(3):
        across = max(np.delete(half, axis).max(), 1e-4)
        count = int(np.clip(np.ceil(2.0 * half[axis] / across - 1e-9), 1, max_slabs))
        c, r = _slabs_along(local, edges, axis, -half, half, count)
        if best is None or np.sum(r ** 3) < np.sum(best[1] ** 3):
            best = (c, r)
    centers, radii = best
    return centers @ R.T + T[:3, 3], radii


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
