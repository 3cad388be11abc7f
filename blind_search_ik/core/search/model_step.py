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

MAX_MODEL_STEPS = 8.0  # largest model move, in steps per joint
# Levenberg damping of the model's Hessian, relative to its largest diagonal entry:
# along a flat direction (a self-motion of a redundant arm, collinear axes) the
# undamped minimiser is arbitrary, and the clip to MAX_MODEL_STEPS turns it into
# an 8-step move along the self-motion that FK then often rejects.
MODEL_DAMPING = 2e-3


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
        H = H + (MODEL_DAMPING * H.diagonal().max()) * np.eye(len(g))
        try:
            u = np.linalg.solve(H, -g)
        except np.linalg.LinAlgError:
            return None
        if not np.isfinite(u).all():
            return None
        np.clip(u, -MAX_MODEL_STEPS, MAX_MODEL_STEPS, out=u)
        if all_free:
            return u
        out = np.zeros(k)
        out[free] = u
        return out
