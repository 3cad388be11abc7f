"""Sphere covers of triangle meshes: every triangle lies inside the union of the spheres.

Slabs across a principal axis (the axis whose slabs' spheres have the least total
volume). A slab's sphere is centred in the box of its *witness points* (the vertices in
the slab and the edges' crossings of its two planes) and reaches the farthest one; the
farthest point of a triangle clipped to the slab is always a witness, so the cover is
conservative. The exact check (coal) measures the triangles too.

Why not a grid of cells (witnesses also where the cell edges cross the triangles): at
2 cm cells a UR5 or a Panda needs 250-430 spheres (the cost grows with the product of two
links' counts) and the spheres still reach about 2 cm beyond the surface.
"""

from __future__ import annotations

import numpy as np

MAX_MESH_SLABS = 12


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


def edges_of(faces: np.ndarray) -> np.ndarray:
    """``(E, 2)`` unique vertex pairs of the triangles' sides."""
    return np.unique(np.sort(np.concatenate([faces[:, [0, 1]], faces[:, [1, 2]],
                                             faces[:, [2, 0]]]), axis=1), axis=0)


def _sphere(points: np.ndarray):
    c = 0.5 * (points.min(0) + points.max(0))
    return c, float(np.linalg.norm(points - c, axis=1).max())


def _plane_crossings(local, edges, axis, plane):
    z = local[:, axis]
    za, zb = z[edges[:, 0]], z[edges[:, 1]]
    cut = (za - plane) * (zb - plane) < 0.0
    t = (plane - za[cut]) / (zb[cut] - za[cut])
    a, b = local[edges[cut, 0]], local[edges[cut, 1]]
    return a + t[:, None] * (b - a)


def slab_cover(local, edges, half, axis: int, count: int) -> tuple:
    """Slabs across ``axis``: witnesses are the vertices in the slab and the edges'
    crossings of its two planes."""
    centers, radii = [], []
    bounds = np.linspace(-half[axis], half[axis], count + 1)
    z = local[:, axis]
    for z0, z1 in zip(bounds[:-1], bounds[1:]):
        p = np.concatenate([local[(z >= z0) & (z <= z1)],
                            _plane_crossings(local, edges, axis, z0),
                            _plane_crossings(local, edges, axis, z1)])
        if len(p):
            c, r = _sphere(p)
            centers.append(c)
            radii.append(r)
    return np.array(centers).reshape(-1, 3), np.array(radii)


def mesh_spheres(vertices: np.ndarray, faces: np.ndarray,
                 max_slabs: int = MAX_MESH_SLABS) -> tuple:
    """Spheres covering every triangle of a mesh: the slab cover across each principal
    axis (slabs about as thick as the mesh's half-width across it); the one of the least
    total sphere volume.

    Returns:
        ``(centers (k, 3), radii (k,))`` [m] in the mesh's frame.
    """
    vertices = np.asarray(vertices, dtype=float)
    faces = np.asarray(faces, dtype=np.int64)
    T, half = points_box(vertices)
    R = T[:3, :3]
    local = (vertices - T[:3, 3]) @ R
    edges = edges_of(faces)
    covers = []
    for axis in range(3):
        across = max(np.delete(half, axis).max(), 1e-4)
        count = int(np.clip(np.ceil(2.0 * half[axis] / across - 1e-9), 1, max_slabs))
        covers.append(slab_cover(local, edges, half, axis, count))
    centers, radii = min(covers, key=lambda cr: float(np.sum(cr[1] ** 3)))
    return centers @ R.T + T[:3, 3], radii
