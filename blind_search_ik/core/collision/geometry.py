"""The URDF's ``<collision>`` elements as shapes, per link."""

from __future__ import annotations

import io
import os
import warnings
from dataclasses import dataclass, field

import numpy as np

from ..urdf import RobotModel
from .shapes import Shape
from .uris import MAX_MESH_BYTES, MAX_MESH_TRIANGLES, MeshRefused, allowed_roots, \
    load_mesh, resolve_mesh_uri


class CollisionGeometryWarning(UserWarning):
    """A link whose collision geometry could not be loaded (it then has none)."""


@dataclass
class RobotGeometry:
    """Collision shapes of a robot model.

    Attributes:
        model: the parsed URDF.
        shapes: link name -> tuple of :class:`Shape` in the link frame (links
            without collision geometry are absent).
        warnings: one message per ``<collision>`` element that was dropped, naming
            its link and the reason.
    """

    model: RobotModel
    shapes: dict = field(default_factory=dict)
    warnings: list = field(default_factory=list)


def load_geometry(urdf, mesh_path=(), ament_prefix_path: str | None = None,
                  max_mesh_bytes: int = MAX_MESH_BYTES,
                  max_mesh_triangles: int = MAX_MESH_TRIANGLES) -> RobotGeometry:
    """Read every link's ``<collision>`` boxes, cylinders, spheres and meshes.

    Args:
        urdf: a :class:`RobotModel`, a URDF file path, or the URDF XML text
            (``robot_description``).
        mesh_path: extra mesh roots (directories); when ``urdf`` is a file path,
            its directory is one too.
        ament_prefix_path: prefixes whose ``share`` directories are mesh roots
            (default: ``AMENT_PREFIX_PATH``).
        max_mesh_bytes: largest mesh file accepted [bytes].
        max_mesh_triangles: most triangles accepted in one mesh.

    Returns:
        The shapes per link. A mesh that is refused or not found drops that
        ``<collision>`` element with a :class:`CollisionGeometryWarning` naming the
        link; a link whose elements are all dropped has no geometry.

    Raises:
        URDFError: for a URDF that :meth:`RobotModel.load` refuses.
    """
    import yourdfpy

    roots_extra = list(mesh_path)
    if isinstance(urdf, str) and "<" not in urdf and os.path.isfile(urdf):
        roots_extra.append(os.path.dirname(os.path.abspath(urdf)))
    model = urdf if isinstance(urdf, RobotModel) else RobotModel.load(urdf)
    roots = allowed_roots(roots_extra, ament_prefix_path)
    robot = yourdfpy.URDF.load(io.BytesIO(model.urdf_xml.encode("utf-8")),
                               build_scene_graph=False, load_meshes=False).robot
    out = RobotGeometry(model)
    for link in robot.links:
        shapes = []
        for k, col in enumerate(link.collisions):
            label = f"link {link.name!r} collision {col.name or k}"
            try:
                shapes.append(_shape(col, label, roots, max_mesh_bytes, max_mesh_triangles))
            except (MeshRefused, ValueError) as exc:
                message = f"{label} dropped: {exc}"
                out.warnings.append(message)
                warnings.warn(message, CollisionGeometryWarning, stacklevel=2)
        if shapes:
            out.shapes[link.name] = tuple(shapes)
    return out


def _shape(col, label: str, roots: list, max_bytes: int, max_triangles: int) -> Shape:
    T = np.eye(4) if col.origin is None else np.asarray(col.origin, dtype=float)
    g = col.geometry
    if g is None:
        raise ValueError("no <geometry>")
    if g.box is not None:
        return Shape("box", g.box.size, T, source=label)
    if g.sphere is not None:
        return Shape("sphere", [g.sphere.radius], T, source=label)
    if g.cylinder is not None:
        return Shape("cylinder", [g.cylinder.radius, g.cylinder.length], T, source=label)
    if g.mesh is not None:
        path = resolve_mesh_uri(g.mesh.filename, roots)
        vertices, faces = load_mesh(path, max_bytes, max_triangles)
        scale = np.ones(3) if g.mesh.scale is None else \
            np.broadcast_to(np.asarray(g.mesh.scale, dtype=float), (3,))
        return Shape("mesh", scale, T, vertices * scale, faces, source=f"{label} ({path})")
    raise ValueError("<geometry> has no box, sphere, cylinder or mesh")
