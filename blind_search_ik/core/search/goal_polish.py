"""A damped Newton polish of a goal's hard cost, from FK only (finite differences).

The goal search's grid steps reach the neighbourhood of a goal that several hard terms
share (a tip pose and a link on a plane: 7 equations on a 7-joint arm) and then crawl:
the set that meets them is thin and curved, and a grid step that helps one term spoils
another. The hard cost ``f(q) = sum((error / scale)^2)`` is smooth there (squared
distances and squared angles), with its minimum 0 at the goal, so Newton's method
converges fast from where the grid stopped. Per iteration: ``f`` at ``q``, at ``q +-
h_j`` and at ``q + h_i + h_j`` (``1 + n (n + 3) / 2`` evaluations), the gradient and the
Hessian by finite differences, and the Levenberg step ``(H + mu diag(H)) d = -g``,
``mu`` raised tenfold until ``f`` falls (at most ``TRIES`` times) and lowered after a
success. It stops when the goal is met, after ``MAX_ITERATIONS``, or when ``f`` falls by
less than ``PROGRESS`` (a fraction) in an iteration.

``polish_numpy`` runs on :class:`~.goal_search.GoalSearch`'s batch evaluation, ``polish``
compiled (numba) in one call; both use ``lm_step``.
"""

from __future__ import annotations

import math

import numpy as np

H_STEP = 1e-4  # finite-difference step [rad], times the length scale for sliding joints [m]
MU0, TRIES, MAX_ITERATIONS, PROGRESS = 1e-3, 6, 25, 1e-3


def lm_step(f0, fp, fm, fpp, h, mu, d):
    """The Levenberg step into ``d (n,)`` from ``f0``, ``fp (n,) = f(q + h_j)``, ``fm (n,)
    = f(q - h_j)``, ``fpp (n, n) = f(q + h_i + h_j)`` (upper triangle), steps ``h (n,)``
    and damping ``mu``; returns False when the system is singular."""
    n = d.shape[0]
    A = np.empty((n, n + 1))
    big = 0.0
    for i in range(n):
        big = max(big, (fp[i] - 2.0 * f0 + fm[i]) / (h[i] * h[i]))
    for i in range(n):
        for j in range(n):
            if i == j:
                hii = (fp[i] - 2.0 * f0 + fm[i]) / (h[i] * h[i])
                A[i, i] = hii + mu * max(hii, 1e-9 * big, 1e-300)
            else:
                a, b = min(i, j), max(i, j)
                A[i, j] = (fpp[a, b] - fp[a] - fp[b] + f0) / (h[a] * h[b])
        A[i, n] = -(fp[i] - fm[i]) / (2.0 * h[i])
    for c in range(n):  # Gaussian elimination, partial pivoting
        p = c
        for r in range(c + 1, n):
            if abs(A[r, c]) > abs(A[p, c]):
                p = r
        if A[p, c] == 0.0 or not math.isfinite(A[p, c]):
            return False
        for k in range(n + 1):
            A[c, k], A[p, k] = A[p, k], A[c, k]
        for r in range(c + 1, n):
            m = A[r, c] / A[c, c]
            for k in range(c, n + 1):
                A[r, k] -= m * A[c, k]
    for r in range(n - 1, -1, -1):
        s = A[r, n]
        for k in range(r + 1, n):
            s -= A[r, k] * d[k]
        d[r] = s / A[r, r]
    return True


def points(q, h):
    """``(1 + 2n + n (n - 1) / 2, n)`` the finite-difference points around ``q``: ``q``,
    ``q + h_j``, ``q - h_j`` (j in order), ``q + h_i + h_j`` (i < j, row-major)."""
    n = len(q)
    pairs = [(i, j) for i in range(n) for j in range(i + 1, n)]
    P = np.repeat(q[None], 1 + 2 * n + len(pairs), 0)
    P[1 + np.arange(n), np.arange(n)] += h
    P[1 + n + np.arange(n), np.arange(n)] -= h
    for k, (i, j) in enumerate(pairs):
        P[1 + 2 * n + k, i] += h[i]
        P[1 + 2 * n + k, j] += h[j]
    return P


def polish_numpy(search, q, seed, budget):
    """The polish on ``search`` (a :class:`~.goal_search.GoalSearch`) from ``q``;
    returns ``(q, hard cost, hard errors (P,))``."""
    goal, clamp = search.goal, search.solver.chain.clamp
    n = len(q)
    h = H_STEP * search.solver.joint_scale
    cost, E, _ = goal.evaluate_hard(q[None], seed)
    cost, E, mu = cost[0], E[0], MU0
    for _ in range(MAX_ITERATIONS):
        if search.met(E) or not budget.spend():
            break
        f = goal.evaluate_hard(points(q, h), seed)[0]
        fpp = np.zeros((n, n))
        fpp[np.triu_indices(n, 1)] = f[1 + 2 * n:]
        before, d = cost, np.empty(n)
        for _ in range(TRIES):
            if lm_step(f[0], f[1:1 + n], f[1 + n:1 + 2 * n], fpp, h, mu, d):
                c_try, E_try, _ = goal.evaluate_hard(clamp(q + d)[None], seed)
                if c_try[0] < cost:
                    q, cost, E, mu = clamp(q + d), c_try[0], E_try[0], max(mu / 10.0, 1e-9)
                    break
            mu *= 10.0
        if not cost < (1.0 - PROGRESS) * before:
            break
    return q, cost, E
