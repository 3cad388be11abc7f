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


def goal_terms(args, T: np.ndarray, chain):
    """The goal terms of the options for the target ``T (4, 4)``, or None when the options
    ask for a plain pose (or ``--position-only``) solve.

    Raises:
        ValueError: from ``build_term``, naming the field.
    """
    from ..core.goals import build_term
    bounds = args.rotation_bounds is not None or args.position_bounds is not None
    if args.free_axis is None and not bounds and args.look_at is None and args.plane is None:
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
