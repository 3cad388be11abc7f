"""A model step from the grid's own evaluations (an optional extra candidate).

The grid evaluates every ``+step / -step / 0`` combination of a block. Those
``3^k`` values determine the quadratic through the centre, the ``2k`` single
steps and the ``4 k (k - 1) / 2`` paired steps: a gradient and a full
Hessian by central differences. The minimiser of that quadratic is one more
candidate; the search keeps it only if FK says it is better than the best
combination. No Jacobian is formed and no FK is done here: it reuses the
errors the blind search computed anyway.
"""

from __future__ import annotations

import numpy as np

# Largest model move, in steps (the largest joint's): at most MAX_MODEL_STEPS, the
# pattern moves' bound (solver.PATTERN_CAP, what 8 lags x gain 8 reach), and
# FAR_MODEL_STEPS at the full damping (see move_cap; fast_kernels.FAR_MODEL_STEPS
# must equal it: numba's cache would not see a change made here). A move that is
# longer is shortened along its own direction, not clipped per joint: a clip bends
# the minimiser off its direction, and on an ill-conditioned arm (a near-singular
# wrist, a redundant arm) that bent move is worse than the grid's best.
MAX_MODEL_STEPS = 64.0
FAR_MODEL_STEPS = 8.0
# Levenberg damping of the model's Hessian, relative to its largest diagonal entry,
# at most MODEL_DAMPING: along a flat direction (a self-motion of a redundant arm,
# collinear axes) the undamped minimiser is arbitrary and moves the arm along the
# self-motion, off its branch.
MODEL_DAMPING = 2e-3


def damping(e0: float) -> float:
    """Relative Levenberg damping at a grid centre of error ``e0``: ``min(MODEL_DAMPING,
    sqrt(e0))``.

    ``sqrt(e0)`` is the residual's norm (the squared metric is a sum of squares), so
    near the target the damping shrinks with the residual, as in Levenberg-Marquardt
    with ``mu ~ |r|`` (Fan and Yuan): it still holds a self-motion, whose curvature
    also vanishes with the residual, but no longer holds a direction that is
    merely weak (``1e-3`` to ``1e-5`` of the largest curvature: a near-singular
    arm). With a fixed ``2e-3`` such a direction kept most of its error at every
    iteration, and the step, which follows the error, shrank faster than that
    error (1 mm paths: medians of 6-8 iterations per pose on some paths).
    """
    return min(MODEL_DAMPING, float(np.sqrt(max(e0, 0.0))))


def move_cap(lam: float) -> float:
    """Largest model move [steps] at relative damping ``lam``: ``FAR_MODEL_STEPS *
    sqrt(MODEL_DAMPING / lam)``, at most ``MAX_MODEL_STEPS``.

    A Levenberg step ``(J^T J + mu I) d = -J^T r`` is never longer than ``|r| / (2
    sqrt(mu))``; the cap follows that bound: 8 steps at the full damping (far from the
    target, where a longer move was a drift along a near self-motion: 0.05 rad in one
    iteration on the TIAGo Pro arm), growing as the damping shrinks near the target,
    where a weak direction needs tens of steps (64 at ``lam = 3e-5``).
    """
    if lam <= 0.0:
        return MAX_MODEL_STEPS
    return min(MAX_MODEL_STEPS, FAR_MODEL_STEPS * float(np.sqrt(MODEL_DAMPING / lam)))


class QuadraticModel:
    """Index arrays into a block's error grid, fixed by the block's structure.

    Args:
        pre_vars: joint indices of the prefix tree, in branching order.
        suf_vars: joint indices of the suffix tree, in branching order.
        block: joint indices of the block (the order of the model's unknowns).
    """

    def __init__(self, pre_vars, suf_vars, block):
        k_pre, k_suf = len(pre_vars), len(suf_vars)
        n_suf = 3 ** k_suf
        weight = {}
        for c, v in enumerate(pre_vars):
            weight[v] = 3 ** (k_pre - 1 - c) * n_suf
        for c, v in enumerate(suf_vars):
            weight[v] = 3 ** c
        w = np.array([weight[v] for v in block])
        k = self.k = len(block)
        centre = int(w.sum())  # every digit 1 ("no change")
        iu, ju = np.triu_indices(k, 1)
        # One gather: centre, +e_i, -e_i, then the four corners of every pair.
        self.index = np.concatenate([[centre], centre + w, centre - w,
                                     centre + w[iu] + w[ju], centre + w[iu] - w[ju],
                                     centre - w[iu] + w[ju], centre - w[iu] - w[ju]])
        self.n_pairs = len(iu)
        self.diag = np.arange(k) * (k + 1)
        self.upper, self.lower = iu * k + ju, ju * k + iu

    def step(self, E_flat: np.ndarray, free: np.ndarray):
        """Minimiser of the interpolating quadratic, in units of the step.

        Args:
            E_flat: ``(3^k,)`` the grid's errors, flattened.
            free: ``(k,)`` True for joints whose three test values are distinct
                (not clamped at a limit); the others are held.

        Returns:
            ``(k,)`` move per joint in steps, or None when the model has no
            usable minimum.
        """
        k, p = self.k, self.n_pairs
        e = E_flat[self.index]
        e0, ep, em = e[0], e[1:k + 1], e[k + 1:2 * k + 1]
        pp, pm, mp, mm = (e[2 * k + 1 + i * p: 2 * k + 1 + (i + 1) * p] for i in range(4))
        g = 0.5 * (ep - em)
        H = np.empty(k * k)
        H[self.diag] = ep - 2.0 * e0 + em
        off = 0.25 * (pp - pm - mp + mm)
        H[self.upper] = off
        H[self.lower] = off
        H = H.reshape(k, k)
        all_free = bool(free.all())
        if not all_free:
            H, g = H[np.ix_(free, free)], g[free]
        if not len(g) or not (H.diagonal() > 0).all():
            return None
        lam = damping(e0)
        H = H + (lam * H.diagonal().max()) * np.eye(len(g))
        try:
            u = np.linalg.solve(H, -g)
        except np.linalg.LinAlgError:
            return None
        if not np.isfinite(u).all():
            return None
        top, cap = np.abs(u).max(), move_cap(lam)
        if top > cap:  # shortened along its direction (see move_cap)
            u *= cap / top
        if all_free:
            return u
        out = np.zeros(k)
        out[free] = u
        return out
