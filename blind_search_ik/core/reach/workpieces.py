"""The example workpiece: a curved panel, made here (``python -m
blind_search_ik.core.reach.workpieces`` rewrites the shipped ``panel.stl``)."""

from __future__ import annotations

import os

import numpy as np

PANEL = os.path.join(os.path.dirname(os.path.abspath(__file__)), "panel.stl")


def curved_panel(width: float = 0.4, height: float = 0.3, radius: float = 0.5,
                 cells: int = 12):
    """One face of a panel bent about its y axis: a cylinder sector of ``radius`` [m],
    ``width`` [m] of arc along x, ``height`` [m] along y, highest (``z = 0``) in the
    middle, its normals outward (+z there). Returns a ``trimesh.Trimesh``."""
    import trimesh

    half = 0.5 * width / radius  # half the sector's angle [rad]
    a = np.linspace(-half, half, cells + 1)
    y = np.linspace(-0.5 * height, 0.5 * height, max(2, int(cells * height / width) + 1))
    A, Y = np.meshgrid(a, y, indexing="ij")
    vertices = np.stack([radius * np.sin(A), Y, radius * np.cos(A) - radius], -1)
    idx = np.arange(A.size).reshape(A.shape)
    faces = [f for i in range(len(a) - 1) for j in range(len(y) - 1)
             for f in ((idx[i, j], idx[i + 1, j], idx[i + 1, j + 1]),
                       (idx[i, j], idx[i + 1, j + 1], idx[i, j + 1]))]
    mesh = trimesh.Trimesh(vertices.reshape(-1, 3), np.array(faces), process=True)
    if mesh.face_normals[:, 2].mean() < 0:  # outward: up at the top
        mesh.invert()
    return mesh


if __name__ == "__main__":
    curved_panel().export(PANEL)
    print(f"wrote {PANEL}")
