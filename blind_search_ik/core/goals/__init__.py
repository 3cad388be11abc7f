"""Goals beyond a pose: a goal is a set of terms the blind search sums (ROS-free).

``build_term(kind, **fields)`` makes a term (``KINDS`` lists them), ``Goal(terms)`` a
goal; ``BlindSearchSolver.solve(goal, q_seed)`` solves it (a bare ``(4, 4)`` pose is a
pose goal). See ``docs/goals.md``.
"""

from .goal import BoundGoal, Goal
from .spec import FIELDS, HARD_KINDS, KINDS, build_term
from .term import Term

__all__ = ["Goal", "BoundGoal", "Term", "KINDS", "HARD_KINDS", "FIELDS", "build_term"]
