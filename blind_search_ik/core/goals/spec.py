"""``KINDS`` and ``build_term``: the one place that validates a term's user-supplied fields.

Used by the Python API, the CLI and the ROS node. Link names are checked against a
chain when one is given here, else when the goal is bound to the solver's chain.
"""

from __future__ import annotations

import math

import numpy as np

from ..checks import target_problem
from .axis_bounds import AxisBoundsTerm
from .displacement import DisplacementTerm
from .free_axis import FreeAxisTerm
from .line import LineTerm
from .limit_margin import LimitMarginTerm
from .look_at import LookAtTerm
from .manipulability import ManipulabilityTerm
from .plane import PlaneTerm
from .pose import PoseTerm
from .position import PositionTerm
from .posture import PostureTerm
from .term import Context
from .user import UserTerm

_CLASSES = (PoseTerm, PositionTerm, FreeAxisTerm, AxisBoundsTerm, LookAtTerm, PlaneTerm,
            LineTerm, PostureTerm, DisplacementTerm, LimitMarginTerm, ManipulabilityTerm,
            UserTerm)
KINDS = tuple(c.kind for c in _CLASSES)
HARD_KINDS = tuple(c.kind for c in _CLASSES if c.hard)
_BY_KIND = {c.kind: c for c in _CLASSES}

# kind -> (required fields, optional fields); every kind also takes name=.
# Hard kinds take link=; soft kinds take weight=.
FIELDS = {
    "pose": (("target",), ("position_tolerance", "orientation_tolerance")),
    "position": ((), ("target", "point", "position_tolerance")),
    "free_axis": (("target", "axis"), ("position_tolerance", "orientation_tolerance")),
    "axis_bounds": (("target",), ("position_bounds", "rotation_bounds", "position_tolerance",
                                  "orientation_tolerance")),
    "look_at": (("point", "axis"), ("orientation_tolerance",)),
    "plane": (("point", "normal"), ("position_tolerance",)),
    "line": (("point", "direction"), ("position_tolerance",)),
    "posture": ((), ("q_ref",)),
    "displacement": ((), ()),
    "limit_margin": ((), ()),
    "manipulability": ((), ("link",)),
    "user": ((), ("function", "compiled", "links")),
}


def build_term(kind: str, chain=None, **fields):
    """Build one goal term, validating every field.

    Args:
        kind: one of :data:`KINDS`.
        chain: optional chain to check ``link`` against now.
        **fields: the kind's fields (see ``docs/goals.md``), plus ``name`` (default:
            the kind), ``link`` (hard terms; None: the tip) and ``weight`` (soft terms,
            ``>= 0``, default 1).

    Returns:
        The :class:`~.term.Term`.

    Raises:
        ValueError: naming the field: unknown kind (listing ``KINDS``), unknown or
            missing field, unknown link (listing the chain's links), zero axis,
            negative or NaN tolerance, NaN target.
    """
    if kind not in _BY_KIND:
        raise ValueError(f"kind: unknown goal kind {kind!r}; kinds: {', '.join(KINDS)}")
    cls = _BY_KIND[kind]
    required, optional = FIELDS[kind]
    common = ("name", "link") if cls.hard else ("name", "weight")
    unknown = sorted(set(fields) - set(required) - set(optional) - set(common))
    if unknown:
        raise ValueError(f"{kind}.{unknown[0]}: unknown field; {kind} takes: "
                         f"{', '.join(required + optional + common)}")
    missing = [f for f in required if fields.get(f) is None]
    if missing:
        raise ValueError(f"{kind}.{missing[0]}: required field missing")
    out = {}
    for key, value in fields.items():
        if value is not None:
            out[key] = _CHECKS[key](f"{kind}.{key}", value)
    _check_kind(kind, out)
    name, link = out.pop("name", None), out.pop("link", None)
    term = cls(name=name, link=link, weight=out.pop("weight", 1.0), **out)
    if chain is not None and link is not None:
        Context(chain, 0, 0, 1, None, None).link_index(link, f"{kind}.link")
    return term


def _check_kind(kind: str, out: dict) -> None:
    if kind == "position":
        if ("target" in out) == ("point" in out):
            raise ValueError("position.point: give exactly one of target (4, 4) or point (3,)")
        if "target" in out:
            out["point"] = out["target"][:3, 3].copy()
    if kind == "axis_bounds":
        out.setdefault("position_bounds", np.zeros(3))
        out.setdefault("rotation_bounds", np.zeros(3))
    if kind == "user" and ("function" in out) == ("compiled" in out):
        raise ValueError("user.function: give exactly one of function (a Python callable) or "
                         "compiled (a numba.njit callable)")


def _array(field, value, shape) -> np.ndarray:
    try:
        a = np.array(value, dtype=float)
    except (TypeError, ValueError):
        raise ValueError(f"{field}: expected numbers of shape {shape}, got {value!r}") from None
    if a.shape != shape:
        raise ValueError(f"{field}: expected shape {shape}, got {a.shape}")
    if not np.all(np.isfinite(a)):
        raise ValueError(f"{field}: contains NaN or inf: {a.tolist()}")
    a.setflags(write=False)
    return a


def _pose(field, value):
    T = _array(field, value, (4, 4))
    problem = target_problem(T)
    if problem:
        raise ValueError(f"{field}: not a rigid transform: {problem}")
    return T


def _unit(field, value):
    a = np.array(_array(field, value, (3,)))
    norm = float(np.linalg.norm(a))
    if norm < 1e-9:
        raise ValueError(f"{field}: zero vector; give a direction such as [0, 0, 1]")
    a = a / norm
    a.setflags(write=False)
    return a


def _nonneg(field, value, allow_inf=True):
    if isinstance(value, bool) or not isinstance(value, (int, float, np.floating, np.integer)):
        raise ValueError(f"{field}: expected a number >= 0, got {value!r}")
    v = float(value)
    if math.isnan(v) or v < 0 or (not allow_inf and math.isinf(v)):
        raise ValueError(f"{field}: must be >= 0{'' if allow_inf else ' and finite'}, "
                         f"got {value!r}")
    return v


def _bounds(field, value):
    try:
        a = np.array(value, dtype=float)
    except (TypeError, ValueError):
        raise ValueError(f"{field}: expected 3 numbers >= 0 (inf: free), got {value!r}") from None
    if a.shape != (3,) or np.any(np.isnan(a)) or np.any(a < 0):
        raise ValueError(f"{field}: expected 3 numbers >= 0 (inf: free), got {a.tolist()}")
    a.setflags(write=False)
    return a


def _text(field, value):
    if not isinstance(value, str) or not value:
        raise ValueError(f"{field}: expected a non-empty name, got {value!r}")
    return value


def _callable(field, value):
    if not callable(value):
        raise ValueError(f"{field}: expected a callable, got {type(value).__name__}")
    return value


def _names(field, value):
    if isinstance(value, str) or not all(isinstance(v, str) and v for v in value):
        raise ValueError(f"{field}: expected a list of link names, got {value!r}")
    return tuple(value)


def _q(field, value):
    a = np.array(value, dtype=float)
    if a.ndim != 1 or not np.all(np.isfinite(a)):
        raise ValueError(f"{field}: expected (n,) finite joint values, got {a.tolist()}")
    return a


_CHECKS = {
    "target": _pose, "point": lambda f, v: _array(f, v, (3,)), "axis": _unit,
    "normal": _unit, "direction": _unit, "position_tolerance": _nonneg,
    "orientation_tolerance": _nonneg, "position_bounds": _bounds, "rotation_bounds": _bounds,
    "weight": lambda f, v: _nonneg(f, v, allow_inf=False), "name": _text, "link": _text,
    "function": _callable, "compiled": _callable, "q_ref": _q, "links": _names,
}
