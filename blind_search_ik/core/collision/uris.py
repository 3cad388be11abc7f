"""Mesh URIs resolved the ROS way, but only inside allowed roots; bounded mesh loading.

A robot description that arrives on a topic names files on this machine. Its mesh
URIs are resolved only inside the share directories of ``AMENT_PREFIX_PATH`` and the
``mesh_path`` roots; anything else is refused with the reason, and no file outside
them is opened.
"""

from __future__ import annotations

import os
import struct
from urllib.parse import unquote, urlparse

import numpy as np

MAX_MESH_BYTES = 20_000_000      # one mesh file, before it is read
MAX_MESH_TRIANGLES = 200_000     # one mesh, after it is read (and the STL header before)
MESH_SUFFIXES = (".stl", ".obj", ".ply", ".off", ".glb")


class MeshRefused(ValueError):
    """A mesh URI or file that is not loaded; the message is the reason."""


def allowed_roots(mesh_path=(), ament_prefix_path: str | None = None) -> list:
    """Real paths of the directories meshes may come from.

    Args:
        mesh_path: extra roots (directories) for models outside a workspace.
        ament_prefix_path: ``os.pathsep``-separated prefixes (default: the
            ``AMENT_PREFIX_PATH`` environment variable); each one's ``share``
            directory is a root.
    """
    if ament_prefix_path is None:
        ament_prefix_path = os.environ.get("AMENT_PREFIX_PATH", "")
    roots = [os.path.join(p, "share") for p in ament_prefix_path.split(os.pathsep) if p]
    roots += [str(p) for p in mesh_path]
    out = []
    for root in roots:
        real = os.path.realpath(root)
        if os.path.isdir(real) and real not in out:
            out.append(real)
    return out


def _inside(path: str, roots: list) -> bool:
    return any(os.path.commonpath([path, root]) == root for root in roots)


def resolve_mesh_uri(uri: str, roots: list) -> str:
    """The real path of a mesh URI, inside one of ``roots``.

    ``package://pkg/rel`` is looked up as ``<root>/pkg/rel`` (a share directory holds
    one directory per package); ``file:///abs`` and plain paths must lie inside a root
    (relative ones are taken relative to each root).

    Raises:
        MeshRefused: for another scheme, a ``..`` component, a path outside every root
            (symbolic links followed), or a file that is not found.
    """
    parsed = urlparse(uri)
    scheme = parsed.scheme.lower()
    if scheme not in ("package", "file", ""):
        raise MeshRefused(f"mesh URI {uri!r}: scheme {scheme!r} is not accepted; use "
                          "package://, file:// or a path")
    if scheme == "package":
        rel = unquote(parsed.netloc + parsed.path)
    else:
        rel = unquote(parsed.path if scheme else uri)
    parts = rel.replace("\\", "/").split("/")
    if ".." in parts:
        raise MeshRefused(f"mesh URI {uri!r}: '..' path components are not accepted")
    if not roots:
        raise MeshRefused(f"mesh URI {uri!r}: no mesh roots (AMENT_PREFIX_PATH share "
                          "directories or mesh_path) to resolve it in")
    if scheme == "package" or not os.path.isabs(rel):
        candidates = [os.path.join(root, rel.lstrip("/")) for root in roots]
    else:
        candidates = [rel]
    for candidate in candidates:
        real = os.path.realpath(candidate)
        if not _inside(real, roots):
            raise MeshRefused(f"mesh URI {uri!r} resolves to {real!r}, outside the allowed "
                              f"roots ({', '.join(roots)}): not opened")
        if os.path.isfile(real):
            return real
    raise MeshRefused(f"mesh URI {uri!r}: not found in {', '.join(roots)}")


def load_mesh(path: str, max_bytes: int = MAX_MESH_BYTES,
              max_triangles: int = MAX_MESH_TRIANGLES) -> tuple:
    """``(vertices (V, 3), faces (F, 3))`` of a mesh file, within the bounds.

    The size is checked before the file is read, a binary STL's triangle count before
    it is parsed, and every mesh's triangle count after.

    Raises:
        MeshRefused: for an unknown format, a file over ``max_bytes``, more than
            ``max_triangles`` triangles, or a file trimesh cannot read.
    """
    suffix = os.path.splitext(path)[1].lower()
    if suffix not in MESH_SUFFIXES:
        raise MeshRefused(f"mesh {path!r}: format {suffix or '(none)'} is not accepted; "
                          f"accepted: {', '.join(MESH_SUFFIXES)}")
    size = os.stat(path).st_size
    if size > max_bytes:
        raise MeshRefused(f"mesh {path!r} is {size} bytes; at most {max_bytes} are accepted")
    if suffix == ".stl":
        _check_stl_header(path, size, max_triangles)
    import trimesh

    try:
        mesh = trimesh.load(path, force="mesh", process=False)
    except Exception as exc:  # trimesh raises many kinds for bad files
        raise MeshRefused(f"mesh {path!r} could not be read ({type(exc).__name__}: {exc})") \
            from exc
    faces = np.asarray(getattr(mesh, "faces", np.zeros((0, 3))), dtype=np.int64)
    if len(faces) > max_triangles:
        raise MeshRefused(f"mesh {path!r} has {len(faces)} triangles; at most "
                          f"{max_triangles} are accepted")
    vertices = np.asarray(mesh.vertices, dtype=float)
    if len(faces) == 0 or not np.all(np.isfinite(vertices)):
        raise MeshRefused(f"mesh {path!r} has no triangles or non-finite vertices")
    return vertices, faces


def _check_stl_header(path: str, size: int, max_triangles: int) -> None:
    with open(path, "rb") as f:
        head = f.read(84)
    count = struct.unpack("<I", head[80:84])[0] if len(head) == 84 else None
    if head[:5].lower() == b"solid" and (count is None or size != 84 + 50 * count):
        return  # ASCII STL: bounded by bytes here, by triangles after reading
    if count is None:
        raise MeshRefused(f"mesh {path!r}: binary STL shorter than its 84-byte header")
    if count > max_triangles:
        raise MeshRefused(f"mesh {path!r}: binary STL header declares {count} triangles; at "
                          f"most {max_triangles} are accepted")
