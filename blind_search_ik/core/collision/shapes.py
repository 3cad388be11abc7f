"""Shape records shared by the robot's geometry and the surroundings."""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

KINDS = ("box", "sphere", "cylinder", "mesh", "plane")


@dataclass(frozen=True, eq=False)
class Shape:
    """One solid, in the frame it is attached to.

    Attributes:
        kind: one of :data:`KINDS`.
        size: ``box``: ``(3,)`` full edge lengths [m]; ``sphere``: ``(1,)`` radius;
            ``cylinder``: ``(2,)`` radius and length (along z) [m]; ``plane``: ``(0,)``
            (the half-space ``z <= 0`` of its frame is solid); ``mesh``: ``(3,)`` scale.
        T_frame_shape: ``(4, 4)`` pose of the shape in its frame.
        vertices: ``(V, 3)`` mesh vertices [m] (scaled), in the shape frame; meshes only.
        faces: ``(F, 3)`` vertex indices of the triangles; meshes only.
        source: where the shape came from (a link's collision name, a mesh path).
    """

    kind: str
    size: np.ndarray
    T_frame_shape: np.ndarray = field(default_factory=lambda: np.eye(4))
    vertices: np.ndarray | None = None
    faces: np.ndarray | None = None
    source: str = ""

    def __post_init__(self):
        if self.kind not in KINDS:
            raise ValueError(f"shape kind {self.kind!r}: expected one of {', '.join(KINDS)}")
        expected = {"box": 3, "sphere": 1, "cylinder": 2, "mesh": 3, "plane": 0}[self.kind]
        size = np.asarray(self.size, dtype=float).reshape(-1)
        if size.shape != (expected,):
            raise ValueError(f"{self.kind} size: expected {expected} values, got {size.shape[0]}")
        if not np.all(np.isfinite(size)) or np.any(size <= 0.0):
            raise ValueError(f"{self.kind} size {size.tolist()}: every value must be finite "
                             "and > 0")
        T = np.asarray(self.T_frame_shape, dtype=float)
        if T.shape != (4, 4) or not np.all(np.isfinite(T)):
            raise ValueError(f"{self.kind} pose: expected a finite (4, 4) transform")
        if self.kind == "mesh" and (self.vertices is None or self.faces is None):
            raise ValueError("mesh shape needs vertices and faces")
        object.__setattr__(self, "size", size)
        object.__setattr__(self, "T_frame_shape", T)

    def local_points(self) -> np.ndarray:
        """``(P, 3)`` points whose convex hull contains the shape, in the shape frame.

        Box corners; the cylinder's bounding-box corners; the sphere's cube corners;
        the mesh vertices. Planes are unbounded and have none.
        """
        if self.kind == "mesh":
            return np.asarray(self.vertices, dtype=float)
        if self.kind == "plane":
            return np.zeros((0, 3))
        if self.kind == "box":
            h = 0.5 * self.size
        elif self.kind == "sphere":
            h = np.full(3, self.size[0])
        else:
            h = np.array([self.size[0], self.size[0], 0.5 * self.size[1]])
        signs = np.array([[sx, sy, sz] for sx in (-1, 1) for sy in (-1, 1) for sz in (-1, 1)])
        return signs * h
