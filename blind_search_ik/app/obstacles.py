"""Live obstacles: the model a ``visualization_msgs/MarkerArray`` maps onto (no ROS here).

Markers are keyed by ``(ns, id)`` as RViz keys them. ``CUBE``, ``SPHERE`` and
``CYLINDER`` are obstacles; ``ADD`` (also ``MODIFY``) adds or moves one, ``DELETE``
removes one, ``DELETEALL`` removes all (of every namespace, as RViz does). A sphere
or cylinder marker with unequal x and y scales (an ellipsoid) is taken as the
sphere or cylinder of its larger diameter, which contains it.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..core.collision.scene import Obstacle
from ..core.collision.shapes import Shape

CUBE, SPHERE, CYLINDER = 1, 2, 3
ADD, DELETE, DELETEALL = 0, 2, 3
MARKER_TYPES = {CUBE: "CUBE", SPHERE: "SPHERE", CYLINDER: "CYLINDER"}
ACTIONS = {ADD: "ADD", DELETE: "DELETE", DELETEALL: "DELETEALL"}


@dataclass(frozen=True)
class MarkerSpec:
    """The fields of one marker that matter here.

    Attributes:
        ns: the marker's namespace.
        id: its id within the namespace.
        type: ``CUBE`` (1), ``SPHERE`` (2) or ``CYLINDER`` (3).
        action: ``ADD`` (0), ``DELETE`` (2) or ``DELETEALL`` (3).
        scale: ``(3,)`` sizes [m]: the cube's edges; the diameters in x, y and the
            height along z (sphere: three diameters).
        T_frame_marker: ``(4, 4)`` the marker pose in ``frame_id`` (None for DELETE
            and DELETEALL).
        frame_id: the frame of the pose.
    """

    ns: str
    id: int
    type: int
    action: int
    scale: tuple
    T_frame_marker: np.ndarray
    frame_id: str


class LiveObstacles:
    """The obstacles markers have added and not deleted.

    Args:
        T_base_frame: callable ``frame_id -> (4, 4)`` ``T_base_frame``; raises
            ValueError (naming the known frames) for an unknown one.
    """

    def __init__(self, T_base_frame):
        self._T_base_frame = T_base_frame
        self._by_key: dict = {}

    def apply(self, markers) -> list:
        """Apply markers in order. Returns the reasons of the markers refused (one
        string each, naming the marker); the others take effect."""
        refused = []
        for m in markers:
            key = f"{m.ns}/{m.id}"
            if m.action == DELETEALL:
                self._by_key.clear()
            elif m.action == DELETE:
                self._by_key.pop(key, None)
            elif m.action == ADD:
                try:
                    self._by_key[key] = self._obstacle(key, m)
                except ValueError as exc:
                    refused.append(f"marker {key}: {exc}")
            else:
                refused.append(f"marker {key}: action {m.action!r}; accepted: " + ", ".join(
                    f"{name} ({code})" for code, name in ACTIONS.items()))
        return refused

    def obstacles(self) -> list:
        """The current obstacles, sorted by ``ns/id``."""
        return [self._by_key[k] for k in sorted(self._by_key)]

    def _obstacle(self, key: str, m: MarkerSpec) -> Obstacle:
        if m.type not in MARKER_TYPES:
            raise ValueError(f"type {m.type!r} is not an obstacle; accepted: " + ", ".join(
                f"{name} ({code})" for code, name in MARKER_TYPES.items()))
        scale = np.asarray(m.scale, dtype=float)
        if scale.shape != (3,) or not np.all(np.isfinite(scale)) or np.any(scale <= 0):
            raise ValueError(f"scale {np.ravel(scale).tolist()}: expected 3 finite sizes > 0 [m]")
        T = np.asarray(self._T_base_frame(m.frame_id), dtype=float) @ \
            np.asarray(m.T_frame_marker, dtype=float)
        if not np.all(np.isfinite(T)):
            raise ValueError("pose is not finite")
        if m.type == CUBE:
            shape = Shape("box", scale, T, source=key)
        elif m.type == SPHERE:
            shape = Shape("sphere", [0.5 * scale.max()], T, source=key)
        else:
            shape = Shape("cylinder", [0.5 * scale[:2].max(), scale[2]], T, source=key)
        return Obstacle(key, shape)
