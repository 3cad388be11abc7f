"""Collision checking for the node (no ROS): its parameters' table, the checker they
build, and the refusal of an answer in collision.

:data:`COLLISION_SPEC` has :data:`~.settings.NODE_SPEC`'s format, so its rows can join
that table when the node declares them; :func:`collision_checker` builds the
:class:`~blind_search_ik.core.collision.checker.CollisionChecker` from their values.
"""

from __future__ import annotations

import math
import os

import numpy as np

from ..core.collision.checker import CollisionChecker
from ..core.collision.geometry import load_geometry
from ..core.collision.scene import load_obstacles
from .settings import STRING_ARRAY

CHECK_COLLISIONS = ("auto", "true", "false")
PATH_STEP = 0.02  # [rad or m] largest joint step between exact checks along a motion
# Along a motion the distance may not fall below this share of collision_margin (an answer
# at the margin is approached along a curve that can graze it); the answer keeps all of it.
PATH_SHARE = 0.5

# name -> (default, lower, upper, unit, description), as NODE_SPEC.
COLLISION_SPEC = {
    "check_collisions": ("auto", None, None, "-", "'auto': answers are kept at least "
                         "collision_margin from the robot itself and the obstacles whenever "
                         "the model has collision geometry on the chain; 'true': the same, "
                         "and a model without such geometry is refused; 'false': never"),
    "collision_margin": (0.01, 0.0, 1.0, "m", "the smallest allowed distance between two "
                         "checked bodies; an answer closer than this is refused and nothing "
                         "moves"),
    "collision_slowdown_distance": (0.1, 0.0, 10.0, "m", "streamed motions (servo, and "
                                    "direct steps) slow down closer than this: their velocity "
                                    "caps scale from 1 here to 0 at half of collision_margin "
                                    "(the distance a motion keeps on its way), never below a "
                                    "tenth of them nor faster than the acceleration cap; a step "
                                    "that would come closer is not sent and the arm brakes "
                                    "from the last one; 0: no slow-down (the stop stays), "
                                    "else above collision_margin"),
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
            the chain, a bad obstacle, an SRDF that cannot be read or names unknown links, a
            ``collision_slowdown_distance`` neither 0 nor above the margin.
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
    slowdown = float(get["collision_slowdown_distance"])
    low, high = COLLISION_SPEC["collision_slowdown_distance"][1:3]
    if not (low <= slowdown <= high and (slowdown == 0.0 or slowdown > margin)):
        raise ValueError(f"collision_slowdown_distance must be 0 (off) or in (collision_margin "
                         f"{margin:g}, {high}] m, got {slowdown!r}")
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
    checker.slowdown_distance = slowdown  # [m] read by app.motion_guard
    return checker, geometry.warnings


def answer_refusal(checker, q) -> str:
    """Why an answer ``q (n,)`` must not be commanded (the exact check), or ``""``."""
    if checker is None:
        return ""
    verdict = checker.verify_within(q)  # the closest pair named where it is too close
    return "" if verdict.ok else f"answer refused: {verdict.reason}; nothing moves"


def with_clearance(goal, T_base_target, checker, position_only: bool = False):
    """``goal`` with the clearance term added (None: a tip pose, or position, goal at
    ``T_base_target (4, 4)``); ``goal`` itself when ``checker`` is None."""
    if checker is None:
        return goal
    from ..core.goals import Goal, build_term

    if goal is None:
        T = np.asarray(T_base_target, dtype=float)
        goal = Goal([build_term("position", point=T[:3, 3]) if position_only
                     else build_term("pose", target=T)])
    term = checker.__dict__.get("_clearance_term")
    if term is None:  # one term per checker: built and validated once, bound per solve
        term = checker._clearance_term = build_term("clearance", checker=checker)
    return Goal(list(goal.terms) + [term])


def failure_refusal(checker, result) -> str:
    """Why a failed solve is in collision (GOAL_IN_COLLISION), or ``""``: its best answer
    fails the exact check, or its clearance term is unmet."""
    if checker is None:
        return ""
    verdict = checker.verify(result.q)
    unmet = (getattr(result, "term_errors", None) or {}).get("clearance", 0.0) > 0.0
    if verdict.ok and not unmet:
        return ""
    return (f"answer refused: collision: no answer clear of collisions was found; the "
            f"closest pair {verdict.body_a} and {verdict.body_b} at {verdict.distance:.4f} m "
            f"(collision_margin {verdict.margin:.4f} m); nothing moves (the search: "
            f"{result.reason})")


def path_refusal(checker, q_from, q_to, step: float = PATH_STEP,
                 ending: str = "nothing moves", end_clear: bool = True) -> str:
    """Why the straight joint-space motion ``q_from (n,) -> q_to (n,)`` must not run (the
    exact check at every ``step`` [rad or m] of the largest joint move, and at its end),
    or ``""``; the reason ends with ``ending``. On the way the distance must stay at least
    ``PATH_SHARE`` x the margin; from a start already closer than that (an obstacle came),
    only moves that come no closer pass. ``end_clear``: the end keeps the whole margin."""
    if checker is None:
        return ""
    q_from, q_to = np.asarray(q_from, float), np.asarray(q_to, float)
    # exact only below the margin (the floor is under it): the verdicts, and the distances
    # the floor is compared with, are those of the full check
    start = checker.verify_within(q_from)  # already too close (an obstacle came): may only
    floor = PATH_SHARE * checker.margin if start.ok else min(start.distance,  # move away
                                                              PATH_SHARE * checker.margin)
    k = max(1, int(math.ceil(float(np.max(np.abs(q_to - q_from), initial=0.0)) / step)))
    for s in np.linspace(0.0, 1.0, k + 1)[1:]:
        verdict = checker.verify_within(q_from + s * (q_to - q_from))
        if verdict.distance < floor or (end_clear and s == 1.0 and not verdict.ok):
            return (f"answer refused: {verdict.reason} on the way there "
                    f"({100 * s:.0f} % of the motion); {ending}")
    return ""
