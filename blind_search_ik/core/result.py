"""The result of a solve, and the reasons a solve can fail."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

CONVERGED = "converged"
NOT_CONVERGED = "not converged"
OUT_OF_REACH = "out of reach"
AT_LIMITS = "held at the joint limits"
INVALID_TARGET = "invalid target"


@dataclass(frozen=True)
class SearchResult:
    """The outcome of one solve; never None, ``q`` always finite and within limits.

    Attributes:
        q: ``(n,)`` best joint values found [rad] or [m].
        success: True when both tolerances were met (the error flag is clear).
        position_error: distance [m] from the tip to the target at ``q``.
        orientation_error: angle [rad] between tip and target axes at ``q``.
        iterations: search iterations spent (all increments and restarts).
        reason: ``"converged"``, or why not: ``"not converged"``,
            ``"out of reach"``, ``"held at the joint limits"`` or
            ``"invalid target"``, followed by details.
        solve_time: wall time of the solve [s].
        restarts: restarts from other seeds that were used.
        seed_clamped: True if the seed was outside the limits and was clamped.
        term_errors: a goal solve's error of each term at ``q`` (see
            ``BoundGoal.report``); None for a bare pose.
    """

    q: np.ndarray
    success: bool
    position_error: float
    orientation_error: float
    iterations: int
    reason: str
    solve_time: float = 0.0
    restarts: int = 0
    seed_clamped: bool = False
    term_errors: dict | None = None

    @classmethod
    def of(cls, q, success, position_error, orientation_error, iterations, reason,
           solve_time=0.0, restarts=0, seed_clamped=False) -> "SearchResult":
        """``SearchResult(...)`` with the same fields, built without the frozen dataclass's
        per-field ``object.__setattr__`` (3.0 -> 1.4 us a result: the solve's hot path)."""
        result = object.__new__(cls)
        result.__dict__.update(q=q, success=success, position_error=position_error,
                               orientation_error=orientation_error, iterations=iterations,
                               reason=reason, solve_time=solve_time, restarts=restarts,
                               seed_clamped=seed_clamped, term_errors=None)
        return result

    @property
    def error_flag(self) -> bool:
        """The paper's error flag ``ef``: True when no solution was found."""
        return not self.success
