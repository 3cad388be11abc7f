"""Collision checking for the node (no ROS): its parameters' table, the checker they
build, and the refusal of an answer in collision.

:data:`COLLISION_SPEC` has :data:`~.settings.NODE_SPEC`'s format, so its rows can join
that table when the node declares them; :func:`collision_checker` builds the
:class:`~blind_search_ik.core.collision.checker.CollisionChecker` from their values.
"""

from __future__ import annotations

import os

from ..core.collision.checker import CollisionChecker
from ..core.collision.geometry import load_geometry
from ..core.collision.scene import load_obstacles
from .settings import STRING_ARRAY

CHECK_COLLISIONS = ("auto", "true", "false")

# name -> (default, lower, upper, unit, description), as NODE_SPEC.
COLLISION_SPEC = {
    "check_collisions": ("auto", None, None, "-", "'auto': answers are kept at least "
                         "collision_margin from the robot itself and the obstacles whenever "
                         "the model has collision geometry on the chain; 'true': the same, "
                         "and a model without such geometry is refused; 'false': never"),
    "collision_margin": (0.01, 0.0, 1.0, "m", "the smallest allowed distance between two "
                         "checked bodies; an answer closer than this is refused and nothing "
                         "moves"),
    "mesh_path": (STRING_ARRAY, None, None, "-", "directories collision meshes may come "
                  "from, besides the AMENT_PREFIX_PATH share directories; no mesh outside "
                  "them is opened"),
    "srdf_path": ("", None, None, "-", "SRDF file whose <disable_collisions> pairs are not "
                  "checked (the robot_description_semantic topic wins); empty: pairs sampled"),
    "collision_obstacles": ("", None, None, "-", "static obstacles, YAML text "
                            "(docs/collisions.md): name -> {type, size|radius|length|normal, "
                            "xyz, rpy, frame}"),
}


def collision_checker(setup, values: dict, srdf_text: str = "", positions=None):
    """The collision checker of a robot set-up, or None when checking is off.

    Args:
        setup: the :class:`~.robot_setup.RobotSetup`.
        values: parameter values by name (:data:`COLLISION_SPEC`'s names; missing ones
            take their defaults), plus ``urdf_path`` when the URDF came from a file (its
            directory is a mesh root).
        srdf_text: the last ``robot_description_semantic`` message; wins over
            ``srdf_path``.
        positions: measured joint values of the joints outside the chain.

    Returns:
        ``(checker or None, warnings)``: the meshes dropped, each naming its link.

    Raises:
        ValueError: naming the parameter: an unknown ``check_collisions``, a margin out
            of range, ``check_collisions`` true on a model without collision geometry on
            the chain, a bad obstacle, an SRDF that cannot be read or names unknown links.
    """
    get = {k: values.get(k, spec[0]) for k, spec in COLLISION_SPEC.items()}
    mode = str(get["check_collisions"]).strip().lower()
    if mode not in CHECK_COLLISIONS:
        raise ValueError(f"check_collisions: {get['check_collisions']!r}; expected one of "
                         f"{', '.join(CHECK_COLLISIONS)}")
    margin = float(get["collision_margin"])
    low, high = COLLISION_SPEC["collision_margin"][1:3]
    if not low <= margin <= high:
        raise ValueError(f"collision_margin must be in [{low}, {high}] m, got {margin!r}")
    if mode == "false":
        return None, []
    roots = [] if get["mesh_path"] == STRING_ARRAY else list(get["mesh_path"] or [])
    if values.get("urdf_path") and setup.source == "urdf_path":
        roots.append(os.path.dirname(os.path.abspath(values["urdf_path"])))
    geometry = load_geometry(setup.model, mesh_path=roots)
    srdf = srdf_text or (get["srdf_path"] or None)
    try:
        checker = CollisionChecker(geometry, setup.chain, margin, positions=positions,
                                   srdf=srdf)
    except (OSError, ValueError) as exc:
        raise ValueError(f"{'robot_description_semantic' if srdf_text else 'srdf_path'}: "
                         f"{exc}") from exc
    if not checker.has_geometry:
        if mode == "true":
            raise ValueError(f"check_collisions is true, but no link of the chain "
                             f"{setup.label} has collision geometry")
        return None, geometry.warnings
    if get["collision_obstacles"]:
        try:
            checker.static = load_obstacles(get["collision_obstacles"], checker.T_base_frame)
        except ValueError as exc:
            raise ValueError(f"collision_obstacles: {exc}") from exc
        checker.set_positions(checker.positions)
    return checker, geometry.warnings


def answer_refusal(checker, q) -> str:
    """Why an answer ``q (n,)`` must not be commanded (the exact check), or ``""``."""
    if checker is None:
        return ""
    verdict = checker.verify(q)
    return "" if verdict.ok else f"answer refused: {verdict.reason}; nothing moves"
