"""The goals of the node's inputs, with no ROS import.

* :func:`target_goal`: the default goal of a ``target_pose`` message (the ``goal``
  parameters; None for a plain pose goal on the tip, which is solved as before);
* :func:`point_goal`: the goal of a ``target_point`` message (``target_point_goal``);
* :func:`request_goal`: the goal of a ``compute_ik`` request's terms (:class:`TermRequest`,
  the plain values of a GoalTerm message).

Every field is checked by ``core.goals.spec.build_term`` with the chain (unknown kind or
link, zero axis, negative or NaN tolerance, NaN target); its ValueError names the field and
is raised here with the term it belongs to. Frames are resolved here: a term's target,
point, normal and direction are given in its ``frame_id`` and handed to the core in the
chain's base frame.
"""

from __future__ import annotations

from dataclasses import dataclass, replace

import numpy as np

from ..core.goals import FIELDS, HARD_KINDS, KINDS, Goal, build_term
from .settings import POINT_GOALS, TARGET_GOALS
from .targets import frame_transform, pose_matrix, pose_problem

DEFAULT_AXIS = (0.0, 0.0, 1.0)  # goal_axis unset: the link's z axis (the tool axis)

# GoalTerm fields (besides kind, name, link, frame_id) and the kinds that take them
# (core.goals.FIELDS); a position term takes the point (a GoalTerm's target is never unset).
MESSAGE_FIELDS = ("target", "point", "axis", "normal", "direction", "position_bounds",
                  "rotation_bounds", "position_tolerance", "orientation_tolerance", "q_ref")
NOT_IN_MESSAGES = {"position": ("target",)}
TOLERANCES = ("position_tolerance", "orientation_tolerance")  # 0: the solver's own


@dataclass(frozen=True)
class TermRequest:
    """One goal term in plain values (a GoalTerm message's fields).

    Attributes:
        kind: one of core.goals.KINDS (not user: Python callables).
        name: unique in its goal; ``""``: the kind.
        link: a chain link; ``""``: the tip.
        frame_id: frame of ``target``, ``point``, ``normal`` and ``direction``; ``""``: base.
        target: ``(position (3,) [m], quaternion (4,) x y z w)``.
        point: ``(3,)`` [m].
        axis: ``(3,)`` in the link frame.
        normal, direction: ``(3,)`` in ``frame_id``.
        position_bounds: ``(3,)`` [m]; rotation_bounds: ``(3,)`` [rad] (inf: free).
        position_tolerance: [m]; orientation_tolerance: [rad]; 0: the solver's own.
        weight: soft terms' weight [-]; 0: the default (1).
        q_ref: ``(n,)`` posture joints [rad or m]; empty: the solver's preferred posture.
    """

    kind: str
    name: str = ""
    link: str = ""
    frame_id: str = ""
    target: tuple = ((0.0, 0.0, 0.0), (0.0, 0.0, 0.0, 1.0))
    point: tuple = (0.0, 0.0, 0.0)
    axis: tuple = (0.0, 0.0, 0.0)
    normal: tuple = (0.0, 0.0, 0.0)
    direction: tuple = (0.0, 0.0, 0.0)
    position_bounds: tuple = (0.0, 0.0, 0.0)
    rotation_bounds: tuple = (0.0, 0.0, 0.0)
    position_tolerance: float = 0.0
    orientation_tolerance: float = 0.0
    weight: float = 0.0
    q_ref: tuple = ()


def _term(chain, kind: str, link: str = "", **fields):
    """``build_term`` with the chain; ``link`` ``""`` means the tip (not passed)."""
    if link:
        fields["link"] = link
    return build_term(kind, chain=chain, **fields)


def _axis(settings) -> np.ndarray:
    return np.array(settings.goal_axis or DEFAULT_AXIS, dtype=float)


def target_goal(settings, chain, T_base_target):
    """The goal of a target_pose message, or None for a pose goal on the tip (the plain
    pose solve, unchanged).

    Args:
        settings: the node's :class:`~.settings.NodeSettings` (``goal``, ``goal_link``,
            ``goal_axis``, ``goal_position_bounds``, ``goal_rotation_bounds``).
        chain: the chain.
        T_base_target: ``(4, 4)`` the target in the chain's base frame.

    Raises:
        ValueError: naming the parameter whose value the term refuses.
    """
    kind, link = settings.goal, settings.goal_link
    if kind == "pose" and not link:
        return None
    T = np.asarray(T_base_target, dtype=float)
    if kind == "look_at":
        fields = {"point": T[:3, 3], "axis": _axis(settings)}
    else:
        fields = {"target": T}
    if kind == "free_axis":
        fields["axis"] = _axis(settings)
    elif kind == "axis_bounds":
        fields["position_bounds"] = _bounds(settings, "goal_position_bounds")
        fields["rotation_bounds"] = _bounds(settings, "goal_rotation_bounds")
    return Goal([_parameter_term(chain, kind, link, fields)])


def _bounds(settings, name: str) -> np.ndarray:
    """An axis_bounds parameter; unset is refused (a box needs its sizes)."""
    values = getattr(settings, name)
    if not values:
        raise ValueError(f"goal axis_bounds: {name} is unset; give [x, y, z] (.inf: free)")
    return np.array(values, dtype=float)


def point_goal(settings, chain, p_base):
    """The goal of a target_point message: ``target_point_goal`` (position or look_at) of
    ``goal_link`` at ``p_base`` ``(3,)`` [m], in the chain's base frame.

    Raises:
        ValueError: naming the parameter whose value the term refuses.
    """
    kind = settings.target_point_goal
    fields = {"point": np.asarray(p_base, dtype=float)}
    if kind == "look_at":
        fields["axis"] = _axis(settings)
    return Goal([_parameter_term(chain, kind, settings.goal_link, fields)])


_PARAMETER_OF = {"link": "goal_link", "axis": "goal_axis",
                 "position_bounds": "goal_position_bounds",
                 "rotation_bounds": "goal_rotation_bounds"}


def _parameter_term(chain, kind: str, link: str, fields: dict):
    """A term from the goal parameters; a refusal names the parameters it came from."""
    try:
        return _term(chain, kind, link, **fields)
    except ValueError as exc:
        used = ", ".join(f"{p} {_shown(fields.get(f, link))}" for f, p in _PARAMETER_OF.items()
                         if f in fields or (f == "link" and link))
        raise ValueError(f"goal {kind}" + (f" ({used})" if used else "") + f": {exc}") from None


def _shown(value) -> str:
    if isinstance(value, str):
        return repr(value)
    return "[" + ", ".join(f"{float(v):g}" for v in np.ravel(value)) + "]"


def check_parameters(settings, chain) -> None:
    """Build both default goals (target_pose's and target_point's) once on a sample
    target, so that a bad parameter is refused when it is set; goal_axis and the bounds are
    checked whenever they are set; mode servo takes the plain pose goal only.

    Raises:
        ValueError: naming the parameter.
    """
    T = np.eye(4)
    T[:3, 3] = chain.fk(chain.mid)[:3, 3]
    if target_goal(settings, chain, T) is not None and settings.mode != "direct":
        raise ValueError(f"goal {settings.goal}" + (f" on goal_link {settings.goal_link!r}"
                         if settings.goal_link else "") + " needs mode direct (mode servo "
                         "streams a straight line to a pose of the tip: goal pose, "
                         "goal_link empty)")
    point_goal(settings, chain, T[:3, 3] + 0.1)
    if settings.goal_axis:  # checked when set, whichever goal is in force
        target_goal(replace(settings, goal="free_axis"), chain, T)
    bounds = {f"{k}_bounds": np.array(getattr(settings, f"goal_{k}_bounds"), dtype=float)
              for k in ("position", "rotation") if getattr(settings, f"goal_{k}_bounds")}
    if bounds:
        _parameter_term(chain, "axis_bounds", settings.goal_link, dict(target=T, **bounds))


def request_goal(terms, chain, model, frame_joints: dict):
    """The goal of a compute_ik request.

    Args:
        terms: :class:`TermRequest` s, at least one.
        chain: the chain; model: the robot's link tree (for frames).
        frame_joints: joint name -> value for the frame transforms.

    Raises:
        ValueError: ``"terms[i] (kind): ..."`` naming the field the term refuses.
        UnknownFrame: for a frame_id that is not a link of the URDF.
    """
    out = []
    for i, term in enumerate(terms):
        where = f"terms[{i}] ({term.kind or 'empty kind'})"
        try:
            out.append(_request_term(term, chain, model, frame_joints))
        except ValueError as exc:
            raise type(exc)(f"{where}: {exc}") from None
    try:
        return Goal(out)
    except ValueError as exc:
        raise ValueError(f"terms: {exc}") from None


def term_fields(kind: str) -> tuple:
    """The GoalTerm fields a kind takes (from core.goals.FIELDS)."""
    required, optional = FIELDS.get(kind, ((), ()))
    return tuple(f for f in required + optional
                 if f in MESSAGE_FIELDS and f not in NOT_IN_MESSAGES.get(kind, ()))


def _request_term(term: TermRequest, chain, model, frame_joints: dict):
    kinds = [k for k in KINDS if k != "user"]
    if term.kind not in kinds:
        note = " (user terms take Python callables: Python API only)" if term.kind == \
            "user" else ""
        raise ValueError(f"kind: unknown goal kind {term.kind!r}{note}; kinds: "
                         f"{', '.join(kinds)}")
    raw = _fields(term)
    if term.frame_id.lstrip("/") in ("", chain.base_link):
        return _term(chain, term.kind, term.link, **raw)
    _term(chain, term.kind, term.link, **raw)  # the values as given: exact messages
    T_base_frame = frame_transform(model, chain.base_link, term.frame_id, frame_joints)
    R, t = T_base_frame[:3, :3], T_base_frame[:3, 3]
    moved = {"target": lambda T: T_base_frame @ T, "point": lambda p: R @ p + t,
             "normal": lambda v: R @ v, "direction": lambda v: R @ v}
    fields = {k: moved[k](v) if k in moved else v for k, v in raw.items()}
    return _term(chain, term.kind, term.link, **fields)


def _fields(term: TermRequest) -> dict:
    """The build_term fields of a term, in its own frame; 0 tolerances and weight, an empty
    q_ref: not passed (the solver's own)."""
    fields = {}
    for name in term_fields(term.kind):
        value = getattr(term, name)
        if name == "target":
            problem = pose_problem(*value)
            if problem:
                raise ValueError(f"{term.kind}.target: {problem}")
            fields[name] = pose_matrix(*value)
        elif name in TOLERANCES:
            if float(value) != 0.0:
                fields[name] = float(value)
        elif name == "q_ref":
            if len(value):
                fields[name] = np.array(value, dtype=float)
        else:
            fields[name] = np.array(value, dtype=float)
    if term.kind not in HARD_KINDS and float(term.weight) != 0.0:
        fields["weight"] = float(term.weight)
    if term.name:
        fields["name"] = term.name
    return fields


__all__ = ["TARGET_GOALS", "POINT_GOALS", "DEFAULT_AXIS", "MESSAGE_FIELDS", "TermRequest",
           "term_fields",
           "target_goal", "point_goal", "check_parameters", "request_goal"]
