"""Tracking: solve a stream of nearby targets, each seeded from the last answer."""

from __future__ import annotations

import numpy as np

from .solver import BlindSearchSolver, SearchResult


class Tracker:
    """Seeds each solve from the previous solution plus its last joint change.

    Along a smooth path the next solution is close to ``q_last + (q_last -
    q_before)``; that extrapolation is offered to the solver as an extra seed,
    and the solver starts from whichever of the two has the lower error.
    """

    def __init__(self, solver: BlindSearchSolver):
        self.solver = solver
        self._last: np.ndarray | None = None
        self._move: np.ndarray | None = None

    def reset(self) -> None:
        """Forget the history (for example after a jump of the robot)."""
        self._last = self._move = None

    def solve(self, T_base_target, q_seed=None) -> SearchResult:
        """Solve like ``BlindSearchSolver.solve``; ``q_seed`` defaults to the last solution.

        Args:
            T_base_target: ``(4, 4)`` target pose in the base frame.
            q_seed: ``(n,)`` measured or commanded joints; the last solution
                if None.
        """
        last, move = self._last, self._move
        if q_seed is None:
            q_seed = last
        extra = None
        # ``last`` is the previous answer's read-only q: the caller passing it back
        # (the usual loop) is the same seed without a comparison
        if move is not None and q_seed is not None and (q_seed is last or np.abs(
                np.asarray(q_seed, float) - last).max() <= 1e-9):
            extra = (np.asarray(q_seed, float) + move)[None]
        result = self.solver.solve(T_base_target, q_seed, extra_seeds=extra)
        if result.success:
            self._move = None if last is None else result.q - last
            self._last = result.q  # read-only (SearchResult.q), so no copy is needed
        else:
            self.reset()
        return result
