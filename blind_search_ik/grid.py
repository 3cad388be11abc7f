"""Exact evaluation of all 3^k step combinations of a block of joints.

The paper tries every combination of ``+step / -step / 0`` per joint. Done
naively that is ``3^k`` full FK products. Here the chain is split at an
element into a *prefix* and a *suffix*; the ``3^a`` prefix variants and the
``3^b`` suffix variants (``a + b = k``) are each built with a tree that
shares common products, and the error of every (prefix, suffix) pair comes
from norms plus one matrix product:

``|R_i s_j + t_i - p|^2 = |s_j|^2 + |t_i - p|^2 + 2 (R_i^T (t_i - p)) . s_j``
``x_T . (R_i r_j) = (R_i^T x_T) . r_j``

This is the same search over every combination (tests compare it with brute
force), just without building ``3^k`` poses.
"""

from __future__ import annotations

import numpy as np

from .chain import Chain

DIGITS = np.array([-1.0, 0.0, 1.0])


def combination_table(n: int) -> np.ndarray:
    """The paper's Table 1: ``(3^n - 1, n)`` steps in {-1, 0, +1}, "no change" left out."""
    if n < 1:
        raise ValueError(f"combination_table: expected n >= 1, got {n}")
    grid = np.stack(np.meshgrid(*([DIGITS] * n), indexing="ij"), -1).reshape(-1, n)
    return grid[np.any(grid != 0, axis=1)]


class BlockGrid:
    """Evaluates every step combination of the joints ``block`` of a chain."""

    def __init__(self, chain: Chain, block):
        self.chain = chain
        self.block = tuple(int(v) for v in block)
        active = [e for e in range(len(chain.src)) if chain.src[e] in self.block]
        self.first, self.last = active[0], active[-1]
        self.split = self._choose_split(active)

    def _choose_split(self, active) -> int:
        """Pick the element where the suffix starts: variables disjoint, sizes balanced."""
        src = self.chain.src
        best, best_cost = self.last + 1, None
        for s in range(self.first, self.last + 2):
            pre = {src[e] for e in active if e < s}
            suf = {src[e] for e in active if e >= s}
            if pre & suf:
                continue
            cost = 3 ** len(pre) + 3 ** len(suf)
            if best_cost is None or cost < best_cost:
                best, best_cost = s, cost
        return best

    def search(self, q, step, T_target, w_pos, w_ang, paper_metric, reg):
        """Return the best combination for the block.

        Args:
            q: ``(n,)`` current joint values.
            step: ``(n,)`` step per joint [rad] or [m].
            T_target: ``(4, 4)`` target in the base frame.
            w_pos: weight of ``|e|^2`` (squared metric) or ``|e|`` (paper).
            w_ang: weight of ``e_ax + e_ay``.
            paper_metric: use ``w_pos |e|`` instead of ``w_pos |e|^2``.
            reg: callable ``(var, values (3,)) -> (3,)`` regulariser per joint,
                or None.

        Returns:
            ``(q_best (n,), e_best)``: the clamped test values of the best
            combination and its (grid-computed) total error.
        """
        ch = self.chain
        tv = {v: np.clip(q[v] + DIGITS * step[v], ch.lower[v], ch.upper[v]) for v in self.block}
        vals = ch.element_values(q)
        M = ch.element_transforms(vals, np.arange(len(vals)))
        left = np.eye(4)
        for e in range(self.first):
            left = left @ M[e]
        right = ch.T_tail
        for e in range(len(vals) - 1, self.last, -1):
            right = M[e] @ right
        P, dig_pre = self._prefix(left, M, tv)
        S, dig_suf = self._suffix(right, M, tv)
        E = self._errors(P, S, T_target, w_pos, w_ang, paper_metric)
        if reg is not None:
            E = E + self._reg(dig_pre, tv, reg)[:, None] + self._reg(dig_suf, tv, reg)[None, :]
        i, j = np.unravel_index(np.argmin(E), E.shape)
        q_new = np.array(q, dtype=float)
        for dig in (dig_pre, dig_suf):
            for v, d in dig.items():
                q_new[v] = tv[v][d[i if dig is dig_pre else j]]
        return q_new, float(E[i, j])

    def _variants(self, elements, tv):
        """Element transforms at the three test values of their variable: ``(k, 3, 4, 4)``."""
        ch = self.chain
        values = np.stack([tv[ch.src[e]] * ch.mult[e] + ch.offset[e] for e in elements])
        return ch.element_transforms(values, np.repeat(np.array(elements)[:, None], 3, 1))

    def _prefix(self, left, M, tv):
        src, block = self.chain.src, self.block
        elements = [e for e in range(self.first, self.split) if src[e] in block]
        A = self._variants(elements, tv) if elements else None
        T, dig = left[None], {}
        for e in range(self.first, self.split):
            if src[e] not in block:
                T = T @ M[e]
                continue
            Ae = A[elements.index(e)]
            v = src[e]
            if v in dig:
                T = T @ Ae[dig[v]]
            else:
                N = T.shape[0]
                dig = {u: np.repeat(d, 3) for u, d in dig.items()}
                dig[v] = np.tile(np.arange(3), N)
                T = (T[:, None] @ Ae[None]).reshape(-1, 4, 4)
        return T, dig

    def _suffix(self, right, M, tv):
        src, block = self.chain.src, self.block
        elements = [e for e in range(self.split, self.last + 1) if src[e] in block]
        A = self._variants(elements, tv) if elements else None
        S, dig = right[None], {}
        for e in range(self.last, self.split - 1, -1):
            if src[e] not in block:
                S = M[e] @ S
                continue
            Ae = A[elements.index(e)]
            v = src[e]
            if v in dig:
                S = Ae[dig[v]] @ S
            else:
                N = S.shape[0]
                dig = {u: np.tile(d, 3) for u, d in dig.items()}
                dig[v] = np.repeat(np.arange(3), N)
                S = (Ae[:, None] @ S[None]).reshape(-1, 4, 4)
        return S, dig

    @staticmethod
    def _errors(P, S, T_target, w_pos, w_ang, paper_metric):
        """``(Np, Ns)`` total errors of every (prefix, suffix) pair."""
        p_T, x_T, y_T = T_target[:3, 3], T_target[:3, 0], T_target[:3, 1]
        R, d = P[:, :3, :3], P[:, :3, 3] - p_T
        u = np.einsum("nji,nj->ni", R, d)
        s = S[:, :3, 3]
        D2 = (d * d).sum(1)[:, None] + (s * s).sum(1)[None, :] + 2.0 * (u @ s.T)
        E = w_pos * np.sqrt(np.maximum(D2, 0.0)) if paper_metric else w_pos * D2
        if w_ang:
            a = np.einsum("j,nji->ni", x_T, R)
            b = np.einsum("j,nji->ni", y_T, R)
            E = E + w_ang * (2.0 - a @ S[:, :3, 0].T - b @ S[:, :3, 1].T)
        return E

    @staticmethod
    def _reg(dig, tv, reg):
        total = 0.0
        for v, d in dig.items():
            total = total + reg(v, tv[v])[d]
        if isinstance(total, float):
            return np.zeros(1)
        return total
