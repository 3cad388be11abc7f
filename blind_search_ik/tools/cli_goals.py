"""The goal options of ``blind-search-ik solve`` and ``batch``, turned into goal terms
by ``spec.build_term`` (which validates them)."""

from __future__ import annotations

import numpy as np


def add_goal_options(p) -> None:
    """Add the goal options to a ``solve`` or ``batch`` parser."""
    g = p.add_argument_group("goal (default: the pose; see docs/goals.md)")
    g.add_argument("--free-axis", nargs=3, type=float, metavar=("AX", "AY", "AZ"),
                   help="tool axis (in the tip frame) aligned with the target's same axis, "
                        "rotation about it free")
    g.add_argument("--rotation-bounds", nargs=3, type=float, metavar=("RX", "RY", "RZ"),
                   help="per-axis rotation bounds [rad] in the target frame (inf: free)")
    g.add_argument("--position-bounds", nargs=3, type=float, metavar=("X", "Y", "Z"),
                   help="per-axis position half-widths [m] in the target frame")
    g.add_argument("--look-at", nargs=3, type=float, metavar=("PX", "PY", "PZ"),
                   help="the tip at the target position, its --axis pointing at this point")
    g.add_argument("--axis", nargs=3, type=float, default=(0.0, 0.0, 1.0),
                   metavar=("AX", "AY", "AZ"), help="the look-at axis in the tip frame "
                                                    "(default 0 0 1)")
    g.add_argument("--plane", nargs=6, type=float, metavar=("PX", "PY", "PZ", "NX", "NY", "NZ"),
                   help="also keep --plane-link's origin on this plane (point, normal; base "
                        "frame)")
    g.add_argument("--plane-link", help="the link --plane holds (default: the tip)")


def asks_for_goal(args) -> bool:
    """Whether the options ask for more than a pose (or ``--position-only``) solve."""
    return any(getattr(args, k) is not None for k in (
        "free_axis", "rotation_bounds", "position_bounds", "look_at", "plane"))


def goal_terms(args, T: np.ndarray, chain):
    """The goal terms of the options for the target ``T (4, 4)``, or None when the options
    ask for a plain pose (or ``--position-only``) solve.

    Raises:
        ValueError: from ``build_term``, naming the field.
    """
    from ..core.goals import build_term
    bounds = args.rotation_bounds is not None or args.position_bounds is not None
    if not asks_for_goal(args):
        return None
    if args.look_at is not None:
        terms = [build_term("position", point=T[:3, 3]),
                 build_term("look_at", point=args.look_at, axis=args.axis)]
    elif args.free_axis is not None:
        terms = [build_term("free_axis", target=T, axis=args.free_axis)]
    elif bounds:
        terms = [build_term("axis_bounds", target=T, position_bounds=args.position_bounds,
                            rotation_bounds=args.rotation_bounds)]
    elif args.position_only:
        terms = [build_term("position", point=T[:3, 3])]
    else:
        terms = [build_term("pose", target=T)]
    if args.plane is not None:
        terms.append(build_term("plane", point=args.plane[:3], normal=args.plane[3:],
                                link=args.plane_link, chain=chain))
    return terms


def term_messages(terms, goal_term_type, frame_id: str = "") -> list:
    """``GoalTerm`` messages of ``terms`` (from :func:`goal_terms`) for ComputeIK's
    ``terms``: the points, vectors and target in ``frame_id`` (empty: the chain's base),
    the tolerances 0 where the term takes the node's."""
    from ..core import kinematics as kin
    out = []
    for t in terms:
        f = t.fields
        msg = goal_term_type(kind=t.kind, name="" if t.name == t.kind else t.name,
                             link=t.link or "", frame_id=frame_id)
        if "target" in f:
            p, o = msg.target.position, msg.target.orientation
            p.x, p.y, p.z = (float(v) for v in f["target"][:3, 3])
            o.x, o.y, o.z, o.w = (float(v) for v in kin.matrix_to_quat_xyzw(f["target"][:3, :3]))
        if "point" in f:
            msg.point.x, msg.point.y, msg.point.z = (float(v) for v in f["point"])
        for key in ("axis", "normal", "direction", "position_bounds", "rotation_bounds"):
            if key in f:
                v = getattr(msg, key)
                v.x, v.y, v.z = (float(x) for x in f[key])
        msg.position_tolerance = float(f.get("position_tolerance") or 0.0)
        msg.orientation_tolerance = float(f.get("orientation_tolerance") or 0.0)
        msg.weight = 0.0 if t.hard else t.weight
        out.append(msg)
    return out
