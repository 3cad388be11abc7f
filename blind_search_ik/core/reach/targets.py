"""The targets of a reach study: tool poses from a workpiece mesh, a file of poses, or a grid.

Frames: ``T_base_target`` is a target pose of the tip in the robot's base frame;
``T_base_workpiece`` places the workpiece (its mesh's frame) in the base frame. A target
from a surface point puts the tip's ``tool_axis`` (in the tip frame, default ``z``)
against the surface normal, its origin on the point; with ``free_axis`` the rotation
about that axis is free.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .. import kinematics as kin

KINDS = ("pose", "free_axis")  # what a target asks of the tip


@dataclass(frozen=True)
class Targets:
    """``k`` targets of a study.

    Attributes:
        T_base_target: ``(k, 4, 4)`` target poses of the tip in the base frame.
        kind: ``"pose"`` (the whole pose) or ``"free_axis"`` (the tip's origin at the
            target's and its ``tool_axis`` along the target's; rotation about it free).
        tool_axis: ``(3,)`` unit tool axis in the tip frame.
        normal: ``(k, 3)`` outward surface normals in the base frame, or None.
    """

    T_base_target: np.ndarray
    kind: str = "pose"
    tool_axis: tuple = (0.0, 0.0, 1.0)
    normal: np.ndarray | None = None

    def __post_init__(self):
        T = np.asarray(self.T_base_target, dtype=float)
        if T.ndim != 3 or T.shape[1:] != (4, 4) or len(T) == 0:
            raise ValueError(f"T_base_target: expected shape (k, 4, 4) with k >= 1, "
                             f"got {T.shape}")
        bad = np.flatnonzero(~np.all(np.isfinite(T), axis=(1, 2)))
        if len(bad):
            raise ValueError(f"T_base_target: row {int(bad[0])} contains NaN or inf "
                             f"({len(bad)} rows)")
        if self.kind not in KINDS:
            raise ValueError(f"kind: expected one of {KINDS}, got {self.kind!r}")
        object.__setattr__(self, "T_base_target", T)
        object.__setattr__(self, "tool_axis", unit(self.tool_axis, "tool_axis"))
        if self.normal is not None and np.shape(self.normal) != (len(T), 3):
            raise ValueError(f"normal: expected shape ({len(T)}, 3), got {np.shape(self.normal)}")

    def __len__(self) -> int:
        return len(self.T_base_target)

    @property
    def points(self) -> np.ndarray:
        """``(k, 3)`` target origins in the base frame [m]."""
        return self.T_base_target[:, :3, 3]

    def moved(self, T_new_old: np.ndarray) -> "Targets":
        """The same targets in another frame: ``T_new_target = T_new_old @ T_old_target``."""
        normal = None if self.normal is None else self.normal @ T_new_old[:3, :3].T
        return Targets(T_new_old @ self.T_base_target, self.kind, self.tool_axis, normal)

    def take(self, rows) -> "Targets":
        """The targets of ``rows`` (an index array), in that order."""
        normal = None if self.normal is None else self.normal[rows]
        return Targets(self.T_base_target[rows], self.kind, self.tool_axis, normal)


def unit(v, name: str) -> np.ndarray:
    """``v: (3,)`` scaled to length 1; ValueError naming ``name`` for a zero, NaN or wrong shape."""
    v = np.asarray(v, dtype=float)
    if v.shape != (3,) or not np.all(np.isfinite(v)) or np.linalg.norm(v) < 1e-12:
        raise ValueError(f"{name}: expected a finite non-zero (3,) vector, got {v.tolist()}")
    return v / np.linalg.norm(v)


def tool_frames(points, normals, tool_axis=(0.0, 0.0, 1.0), spin: float = 0.0) -> np.ndarray:
    """Tip poses whose ``tool_axis`` opposes each normal, origins on the points.

    The rotation about the tool axis is fixed by one rule: first the tool-down frame (the
    shortest arc taking the tool axis onto the base's ``-z``; a half turn about the tip's
    y for the z tool axis), then the shortest arc taking ``-z`` onto ``-normal``, after
    ``spin`` [rad] about the tool axis in the tip frame.

    Args:
        points: ``(k, 3)`` [m] in the base frame.
        normals: ``(k, 3)`` outward normals (any length > 0) in the base frame.
        tool_axis: ``(3,)`` the tool axis in the tip frame.
        spin: rotation [rad] about the tool axis.

    Returns:
        ``(k, 4, 4)`` ``T_base_target``.
    """
    P, N = np.asarray(points, dtype=float), np.asarray(normals, dtype=float)
    if P.ndim != 2 or P.shape[1] != 3 or N.shape != P.shape:
        raise ValueError(f"points and normals: expected two (k, 3) arrays, got {P.shape} "
                         f"and {N.shape}")
    length = np.linalg.norm(N, axis=1)
    if np.any(~np.isfinite(length) | (length < 1e-12)):
        raise ValueError(f"normals: row {int(np.flatnonzero(~(length >= 1e-12))[0])} is zero or NaN")
    a = unit(tool_axis, "tool_axis")
    R_tip_spin = kin.rotvec_to_matrix(a * spin)
    R_down = _align(a, np.array([0.0, 0.0, -1.0]))  # tool axis -> base -z
    out = np.tile(np.eye(4), (len(P), 1, 1))
    for i, (p, n) in enumerate(zip(P, N / length[:, None])):
        out[i, :3, :3] = _align(np.array([0.0, 0.0, -1.0]), -n) @ R_down @ R_tip_spin
        out[i, :3, 3] = p
    return out


def _align(u: np.ndarray, v: np.ndarray) -> np.ndarray:
    """The rotation of the shortest arc taking unit ``u`` onto unit ``v`` (pi: about an axis
    normal to ``u``, the one nearest the base x or y)."""
    axis, c = np.cross(u, v), float(np.clip(u @ v, -1.0, 1.0))
    s = np.linalg.norm(axis)
    if s < 1e-9:
        if c > 0:
            return np.eye(3)
        ref = np.array([1.0, 0.0, 0.0]) if abs(u[0]) < 0.9 else np.array([0.0, 1.0, 0.0])
        perp = np.cross(u, ref)
        return kin.rotvec_to_matrix(np.pi * perp / np.linalg.norm(perp))
    return kin.rotvec_to_matrix(axis / s * np.arctan2(s, c))


def from_mesh(path_or_mesh, count: int, T_base_workpiece=None, seed: int = 0,
              tool_axis=(0.0, 0.0, 1.0), kind: str = "free_axis") -> Targets:
    """``count`` points sampled on a mesh's surface (area-weighted, seeded), as targets.

    Args:
        path_or_mesh: an STL, OBJ or PLY file, or a ``trimesh.Trimesh``.
        count: points to sample (>= 1).
        T_base_workpiece: ``(4, 4)`` the mesh's frame in the base frame (default identity).
        seed: the sampling seed (the same seed: the same points).
        tool_axis: ``(3,)`` the tool axis in the tip frame.
        kind: ``"free_axis"`` (default) or ``"pose"``.
    """
    import trimesh

    mesh = path_or_mesh
    if not isinstance(mesh, trimesh.Trimesh):
        mesh = trimesh.load(path_or_mesh, force="mesh")
    if len(mesh.faces) == 0:
        raise ValueError(f"mesh {path_or_mesh!r} has no faces")
    if int(count) != count or count < 1:
        raise ValueError(f"count: expected an integer >= 1, got {count!r}")
    points, faces = trimesh.sample.sample_surface(mesh, int(count), seed=seed)
    normals = np.asarray(mesh.face_normals)[faces]
    T = np.eye(4) if T_base_workpiece is None else check_pose(T_base_workpiece,
                                                                "T_base_workpiece")
    points, normals = points @ T[:3, :3].T + T[:3, 3], normals @ T[:3, :3].T
    return Targets(tool_frames(points, normals, tool_axis), kind, np.asarray(tool_axis, float),
                   normals)


def from_grid(lower, upper, counts, rotations, T_base_workpiece=None) -> Targets:
    """A workspace map: every position of a box grid with each of a set of orientations.

    Args:
        lower, upper: ``(3,)`` corners of the box [m] in the workpiece frame.
        counts: ``(3,)`` grid points per axis (>= 1; 1: the axis's midpoint).
        rotations: ``(r, 3, 3)`` tip orientations in the workpiece frame.
        T_base_workpiece: ``(4, 4)`` the box's frame in the base frame (default identity).

    Returns:
        ``Targets`` of kind ``"pose"``, position-major (all rotations of a point together).
    """
    lo, hi = np.asarray(lower, float), np.asarray(upper, float)
    counts = np.asarray(counts)
    R = np.asarray(rotations, dtype=float).reshape(-1, 3, 3)
    if lo.shape != (3,) or hi.shape != (3,) or np.any(~(lo <= hi)):
        raise ValueError(f"lower, upper: expected two (3,) corners with lower <= upper, got "
                         f"{lo.tolist()} and {hi.tolist()}")
    if counts.shape != (3,) or np.any(counts < 1):
        raise ValueError(f"counts: expected three integers >= 1, got {counts.tolist()}")
    axes = [np.linspace(a, b, int(c)) if c > 1 else np.array([0.5 * (a + b)])
            for a, b, c in zip(lo, hi, counts)]
    P = np.stack(np.meshgrid(*axes, indexing="ij"), axis=-1).reshape(-1, 3)
    T = np.tile(np.eye(4), (len(P) * len(R), 1, 1))
    T[:, :3, :3] = np.tile(R, (len(P), 1, 1))
    T[:, :3, 3] = np.repeat(P, len(R), axis=0)
    W = np.eye(4) if T_base_workpiece is None else check_pose(T_base_workpiece,
                                                                "T_base_workpiece")
    return Targets(W @ T, "pose")


def check_pose(T, name: str) -> np.ndarray:
    """``T`` as a finite ``(4, 4)`` rigid transform, else ValueError naming ``name``."""
    T = np.asarray(T, dtype=float)
    if T.shape != (4, 4) or not np.all(np.isfinite(T)) or \
            not np.allclose(T[:3, :3] @ T[:3, :3].T, np.eye(3), atol=1e-6) or \
            not np.allclose(T[3], [0, 0, 0, 1]):
        raise ValueError(f"{name}: expected a finite (4, 4) rigid transform, got {T.tolist()}")
    return T


def planar_pose(x: float, y: float, yaw: float) -> np.ndarray:
    """``(4, 4)`` a translation ``(x, y, 0)`` [m] and a rotation ``yaw`` [rad] about z."""
    return kin.make_transform(kin.rot_z(yaw), [x, y, 0.0])
