"""Where the base should go: a derivative-free search over the base's x, y and yaw.

A placement ``(x, y, yaw)`` is ``T_base0_base``, the robot's base in the frame the
targets were given in (the nominal base). Its fitness is the study's mean combined score
(an unreached target counts 0). The search evaluates a grid over the user's bounds, then
a finer grid of the same size around the best placement (one cell of the previous grid
each side, within the bounds), ``refine`` times; a tie keeps the first in grid order.
"""

from __future__ import annotations

from dataclasses import dataclass, replace

import numpy as np

from .targets import planar_pose


@dataclass(frozen=True)
class Placement:
    """The search's outcome.

    Attributes:
        xyyaw: ``(3,)`` the best ``x [m], y [m], yaw [rad]``.
        fitness: its mean combined score; reached: its share of targets reached.
        result: the study at that placement, on every target (``ReachResult``).
        history: ``(e, 4)`` every placement evaluated, in order: x, y, yaw, fitness.
    """

    xyyaw: np.ndarray
    fitness: float
    reached: float
    result: object
    history: np.ndarray

    @property
    def T_base0_base(self) -> np.ndarray:
        """``(4, 4)`` the best base pose in the nominal base frame."""
        return planar_pose(*self.xyyaw)


def check_bounds(bounds) -> np.ndarray:
    """``bounds`` as ``(3, 2)`` rows ``[lo, hi]`` for x [m], y [m], yaw [rad]."""
    b = np.asarray(bounds, dtype=float)
    if b.shape != (3, 2) or not np.all(np.isfinite(b)) or np.any(b[:, 0] > b[:, 1]):
        raise ValueError(f"bounds: expected finite rows [lo, hi] (lo <= hi) for x, y, yaw, "
                         f"got {b.tolist()}")
    return b


def _grid(box: np.ndarray, counts) -> list:
    axes = [np.linspace(lo, hi, c) if c > 1 and hi > lo else np.array([0.5 * (lo + hi)])
            for (lo, hi), c in zip(box, counts)]
    return [np.array(p) for p in np.stack(np.meshgrid(*axes, indexing="ij"), -1).reshape(-1, 3)]


def optimise_base(study, targets, bounds, counts=(5, 5, 4), refine=2, max_targets=None,
                  **run) -> Placement:
    """Search the base placement that serves ``targets`` best.

    Args:
        study: a ``ReachStudy``.
        targets: ``Targets`` in the nominal base frame.
        bounds: ``(3, 2)`` ``[lo, hi]`` of x [m], y [m], yaw [rad].
        counts: grid points per axis (>= 1 each).
        refine: finer grids after the first (>= 0).
        max_targets: evaluate placements on at most this many targets (every m-th, in
            the given order); the best is then studied on all of them.
        **run: passed to ``study.run`` (``scheduler``, ``workers``).

    Returns:
        A :class:`Placement`.
    """
    box, counts = check_bounds(bounds), tuple(int(c) for c in counts)
    if len(counts) != 3 or min(counts) < 1 or int(refine) != refine or refine < 0:
        raise ValueError(f"counts: expected three integers >= 1 and refine an integer >= 0, "
                         f"got {counts} and {refine!r}")
    step = max(1, -(-len(targets) // max_targets)) if max_targets else 1
    sample = targets.take(np.arange(0, len(targets), step))
    seen, history = {}, []

    def fitness(p):
        key = tuple(np.round(p, 12))
        if key not in seen:
            T = planar_pose(*p)
            result = study.placed(T).run(sample.moved(np.linalg.inv(T)), **run)
            seen[key] = float(result.score.mean())
            history.append([*p, seen[key]])
        return seen[key]

    best = None
    for level in range(int(refine) + 1):
        cells = np.array([(hi - lo) / max(c - 1, 1) for (lo, hi), c in zip(box, counts)])
        for p in _grid(box, counts):
            if best is None or fitness(p) > fitness(best):
                best = p
        box = np.stack([np.maximum(best - cells, check_bounds(bounds)[:, 0]),
                        np.minimum(best + cells, check_bounds(bounds)[:, 1])], axis=1)
    T = planar_pose(*best)
    result = study.placed(T).run(targets.moved(np.linalg.inv(T)), **run)
    result = replace(result, T_world_base=T)
    return Placement(best, float(result.score.mean()), float(result.reached.mean()), result,
                     np.array(history))
