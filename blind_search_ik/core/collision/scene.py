"""Surroundings: static obstacles from a dict/YAML spec, and live obstacles.

A spec maps obstacle names to fields::

    table: {type: box, size: [1.0, 0.8, 0.04], xyz: [0.5, 0.0, -0.02], rpy: [0, 0, 0]}

``type`` is ``box`` (``size``: 3 edge lengths [m]), ``sphere`` (``radius``),
``cylinder`` (``radius``, ``length``, along the obstacle's z) or ``plane`` (``normal``
in the frame, default ``[0, 0, 1]``; the side against the normal is solid). ``xyz``
[m] and ``rpy`` [rad] place it in ``frame`` (the base frame unless a URDF link is
named; that link must not move with the chain).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .. import kinematics as kin
from .shapes import Shape

OBSTACLE_TYPES = ("box", "sphere", "cylinder", "plane")
_FIELDS = {"box": {"size"}, "sphere": {"radius"}, "cylinder": {"radius", "length"},
           "plane": {"normal"}}
_POSE_FIELDS = {"type", "xyz", "rpy", "frame"}


@dataclass(frozen=True)
class Obstacle:
    """A named solid in the base frame (``shape.T_frame_shape`` is ``T_base_obstacle``)."""

    name: str
    shape: Shape


def _vector(name: str, field: str, value, length: int) -> np.ndarray:
    v = np.asarray(value, dtype=float).reshape(-1) if value is not None else None
    if v is None or v.shape != (length,) or not np.all(np.isfinite(v)):
        raise ValueError(f"obstacle {name!r} field {field!r}: expected {length} finite "
                         f"numbers, got {value!r}")
    return v


def _size(name: str, kind: str, fields: dict) -> np.ndarray:
    if kind == "box":
        return _vector(name, "size", fields.get("size"), 3)
    if kind == "sphere":
        return _vector(name, "radius", fields.get("radius"), 1)
    if kind == "cylinder":
        return np.concatenate([_vector(name, "radius", fields.get("radius"), 1),
                               _vector(name, "length", fields.get("length"), 1)])
    return np.zeros(0)


def obstacle_from_fields(name: str, fields: dict, T_base_frame=None) -> Obstacle:
    """One obstacle from its spec fields (see the module docstring).

    Args:
        name: the obstacle's name.
        fields: ``type``, the size fields of the type, ``xyz``, ``rpy``, ``frame``.
        T_base_frame: callable ``frame name -> (4, 4)`` for ``frame`` (raises
            ValueError naming the allowed frames), or None: only the base frame.

    Raises:
        ValueError: naming the obstacle and the field, with the allowed values.
    """
    if not isinstance(fields, dict):
        raise ValueError(f"obstacle {name!r}: expected a mapping of fields, got {fields!r}")
    kind = fields.get("type")
    if kind not in OBSTACLE_TYPES:
        raise ValueError(f"obstacle {name!r} field 'type': {kind!r}; expected one of "
                         f"{', '.join(OBSTACLE_TYPES)}")
    unknown = sorted(set(fields) - _POSE_FIELDS - _FIELDS[kind])
    if unknown:
        raise ValueError(f"obstacle {name!r} ({kind}): unknown fields {unknown}; allowed: "
                         f"{', '.join(sorted(_POSE_FIELDS | _FIELDS[kind]))}")
    xyz = _vector(name, "xyz", fields.get("xyz", [0.0, 0.0, 0.0]), 3)
    rpy = _vector(name, "rpy", fields.get("rpy", [0.0, 0.0, 0.0]), 3)
    T = kin.make_transform(kin.rpy_to_matrix(rpy), xyz)
    if kind == "plane":
        T = T @ _z_to(_vector(name, "normal", fields.get("normal", [0.0, 0.0, 1.0]), 3), name)
    frame = fields.get("frame")
    if frame is not None:
        if T_base_frame is None:
            raise ValueError(f"obstacle {name!r} field 'frame': {frame!r}; only the base "
                             "frame is known here")
        T = np.asarray(T_base_frame(str(frame)), dtype=float) @ T
    size = _size(name, kind, fields)
    try:
        return Obstacle(str(name), Shape(kind, size, T, source=name))
    except ValueError as exc:
        raise ValueError(f"obstacle {name!r}: {exc}") from exc


def _z_to(normal: np.ndarray, name: str) -> np.ndarray:
    """A rotation (4, 4) taking z to ``normal``."""
    norm = np.linalg.norm(normal)
    if norm < 1e-9:
        raise ValueError(f"obstacle {name!r} field 'normal': zero vector")
    n = normal / norm
    axis = np.cross([0.0, 0.0, 1.0], n)
    angle = np.arctan2(np.linalg.norm(axis), n[2])
    if np.linalg.norm(axis) < 1e-12:
        axis = np.array([1.0, 0.0, 0.0])
    return kin.make_transform(kin.rotvec_to_matrix(axis / np.linalg.norm(axis) * angle))


def load_obstacles(spec, T_base_frame=None) -> list:
    """Obstacles from a spec: a dict ``{name: fields}``, a dict with an ``obstacles`` key,
    YAML text, or a YAML file path.

    Raises:
        ValueError: for a spec that is not a mapping, or any bad obstacle.
    """
    if isinstance(spec, str):
        import yaml

        text = spec
        if "\n" not in spec and ":" not in spec:
            with open(spec, "r", encoding="utf-8") as f:
                text = f.read()
        spec = yaml.safe_load(text) or {}
    if not isinstance(spec, dict):
        raise ValueError(f"obstacles spec: expected a mapping name -> fields, got "
                         f"{type(spec).__name__}")
    if "obstacles" in spec and isinstance(spec["obstacles"], dict):
        spec = spec["obstacles"]
    return [obstacle_from_fields(name, fields, T_base_frame) for name, fields in spec.items()]
