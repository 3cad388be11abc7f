"""The ``clearance`` evaluator's spec: the robot's collision geometry, the obstacles and
the margin, picklable so that it travels with each chunk, and each thread's checker of it
(the evaluator itself is in :mod:`.evaluators`)."""

from __future__ import annotations

import hashlib
import os
import pickle
import threading
from dataclasses import dataclass, replace
from functools import lru_cache

import numpy as np

CLEARANCE_SPAN = 0.05  # clearance above the margin [m] that scores 1


@dataclass(frozen=True)
class ClearanceSpec:
    """What ``clearance`` checks (picklable; made by :func:`clearance_spec`).

    Attributes:
        urdf: the URDF XML text; mesh_path: its mesh roots (they must exist where the
            chunks run); srdf: SRDF text or None (its disabled pairs).
        obstacles: tuple of ``core.collision.scene.Obstacle`` in the base frame.
        margin: ``collision_margin`` [m]; span: [m] (see :class:`Clearance`).
        key: a name of all of the above (the checkers' cache, the checkpoint stamp).
    """

    urdf: str
    mesh_path: tuple
    srdf: str | None
    obstacles: tuple
    margin: float
    span: float
    key: str

    def moved(self, T_new_base: np.ndarray) -> "ClearanceSpec":
        """The same check with the obstacles in another base frame (base placement)."""
        obstacles = tuple(replace(o, shape=replace(o.shape, T_frame_shape=T_new_base @
                                                   o.shape.T_frame_shape))
                          for o in self.obstacles)
        return _spec(self.urdf, self.mesh_path, self.srdf, obstacles, self.margin, self.span)


def _spec(urdf, mesh_path, srdf, obstacles, margin, span) -> ClearanceSpec:
    key = hashlib.sha1(pickle.dumps((urdf, mesh_path, srdf, [(o.name, o.shape.kind,
        o.shape.size, o.shape.T_frame_shape) for o in obstacles], margin, span))).hexdigest()
    return ClearanceSpec(urdf, tuple(mesh_path), srdf, tuple(obstacles), float(margin),
                         float(span), key[:16])


def clearance_spec(chain, urdf: str, obstacles=(), margin: float = 0.0,
                   span: float = CLEARANCE_SPAN, srdf=None, mesh_path=()) -> ClearanceSpec:
    """The ``clearance`` evaluator's spec for ``chain``.

    Args:
        chain: the study's chain (cut out of ``urdf``).
        urdf: URDF file path or XML text, with ``<collision>`` geometry.
        obstacles: an ``Obstacle`` list, or a scene spec ``core.collision.load_obstacles``
            takes (a dict, YAML text or a YAML file path; ``frame``: a link the chain
            does not move).
        margin: ``collision_margin`` [m] (>= 0); span: [m] (> 0).
        srdf: SRDF text or path; mesh_path: extra mesh roots.

    Raises:
        ValueError: for a bad margin or span, a bad obstacle, or a URDF whose links that
            the chain moves have no collision geometry.
    """
    from ..collision.checker import CollisionChecker
    from ..collision.scene import Obstacle, load_obstacles

    for name, value, low in (("margin", margin, 0.0), ("span", span, None)):
        if not (np.isfinite(value) and (value >= 0 if low is not None else value > 0)):
            raise ValueError(f"clearance {name}: expected a finite number "
                             f"{'>= 0' if low is not None else '> 0'} [m], got {value!r}")
    mesh_path = list(mesh_path)
    if "<" not in urdf:
        mesh_path.append(os.path.dirname(os.path.abspath(urdf)))
        with open(urdf, "r", encoding="utf-8") as f:
            urdf = f.read()
    if srdf is not None and "<" not in srdf:
        with open(srdf, "r", encoding="utf-8") as f:
            srdf = f.read()
    checker = CollisionChecker(_geometry(urdf, tuple(mesh_path)), chain, margin, srdf=srdf)
    if not checker.has_geometry:
        raise ValueError(f"clearance: no link that the chain {chain.base_link} -> "
                         f"{chain.tip_link} moves has collision geometry in the URDF")
    if not all(isinstance(o, Obstacle) for o in obstacles) or isinstance(obstacles, dict):
        obstacles = load_obstacles(obstacles, checker.T_base_frame)
    return _spec(urdf, mesh_path, srdf, obstacles, margin, span)


@lru_cache(maxsize=8)
def _geometry(urdf: str, mesh_path: tuple):
    from ..collision.geometry import load_geometry

    return load_geometry(urdf, mesh_path)


_CHECKERS = threading.local()  # each thread's checkers (coal objects are not shared)


def checker_of(spec: ClearanceSpec, chain):
    """This thread's ``CollisionChecker`` of ``spec`` and ``chain`` (built once)."""
    from ..collision.checker import CollisionChecker

    cache = _CHECKERS.__dict__.setdefault("checkers", {})
    key = (spec.key, hashlib.sha1(pickle.dumps(chain)).hexdigest())
    if key not in cache:
        cache[key] = CollisionChecker(_geometry(spec.urdf, spec.mesh_path), chain,
                                      spec.margin, list(spec.obstacles), srdf=spec.srdf)
    return cache[key]
