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

from ..chain import Chain
from .model_step import QuadraticModel

DIGITS = np.array([-1.0, 0.0, 1.0])

# The kinds of a variant tree's plan step (numpy and compiled kernels alike):
# multiply a constant element, branch on a block variable's three test values,
# or follow the digit of a variable branched on earlier (a mimic element).
PLAN_CONST, PLAN_BRANCH, PLAN_FOLLOW = 0, 1, 2


def combination_table(n: int) -> np.ndarray:
    """The paper's Table 1: ``(3^n - 1, n)`` steps in {-1, 0, +1}, "no change" left out."""
    if n < 1:
        raise ValueError(f"combination_table: expected n >= 1, got {n}")
    grid = np.stack(np.meshgrid(*([DIGITS] * n), indexing="ij"), -1).reshape(-1, n)
    return grid[np.any(grid != 0, axis=1)]


class BlockGrid:
    """Evaluates every step combination of the joints ``block`` of a chain.

    Everything that depends only on the chain's structure (which elements
    move with the block, the split, and the digit of each variable in every
    prefix and suffix variant) is computed once here.

    The search itself runs in the solver's kernel backend
    (:mod:`.backend`): :meth:`search_numpy` here, or one compiled call.

    Args:
        chain: the serial chain.
        block: indices of the joints searched jointly.
    """

    def __init__(self, chain: Chain, block):
        self.chain = chain
        self.block = np.array(sorted(int(v) for v in block))
        src = chain.src
        active = [e for e in range(len(src)) if src[e] in self.block]
        self.first, self.last = active[0], active[-1]
        self.split = self._choose_split(active)
        self.active = np.array(active)
        self._slot = {v: i for i, v in enumerate(self.block)}
        # Elements of the block's range: index into the batch of transforms
        # built per call (active ones have 3 variants, inactive ones 1).
        self.pre_plan, self.pre_vars = self._plan(range(self.first, self.split), forward=True)
        self.suf_plan, self.suf_vars = self._plan(range(self.last, self.split - 1, -1),
                                                  forward=False)
        m = len(src)
        self._kernel = chain.kernel(np.concatenate([np.arange(m), np.repeat(self.active, 3)]))
        self._slots = np.array([self._slot[src[e]] for e in self.active])
        self._pos = {e: m + 3 * i for i, e in enumerate(self.active)}
        self.model = QuadraticModel(self.pre_vars, self.suf_vars, self.block)
        self._vars = np.array(self.pre_vars + self.suf_vars, dtype=int)
        self.pre_digits = _digits(len(self.pre_vars), forward=True)
        self.suf_digits = _digits(len(self.suf_vars), forward=False)
        self.var_slots = np.array([self._slot[v] for v in self._vars], dtype=int)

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

    def _plan(self, elements, forward: bool):
        """Steps ``(kind, element, column)`` of a variant tree, and its variables in order.

        ``column`` is the tree variable a branch creates or a follow copies
        (-1 for constants).
        """
        plan, order = [], []
        for e in elements:
            v = self.chain.src[e]
            if v not in self._slot:
                plan.append((PLAN_CONST, e, -1))
            elif v in order:
                plan.append((PLAN_FOLLOW, e, order.index(v)))
            else:
                order.append(v)
                plan.append((PLAN_BRANCH, e, len(order) - 1))
        return plan, order

    def slot_of(self, v: int) -> int:
        """Position of joint ``v`` in the block, -1 if it is not in it."""
        return self._slot.get(int(v), -1)

    def test_values(self, q, step) -> np.ndarray:
        """``(k, 3)`` the block's clamped test values ``q - step, q, q + step``."""
        ch, b = self.chain, self.block
        return np.clip(q[b][:, None] + DIGITS * step[b][:, None], ch.lower[b][:, None],
                       ch.upper[b][:, None])

    def search_numpy(self, q, step, T_target, w_pos, w_ang, paper_metric, reg, model=False):
        """Return the best combination of ``+step / -step / 0`` for the block.

        Args:
            q: ``(n,)`` current joint values.
            step: ``(n,)`` step per joint [rad] or [m].
            T_target: ``(4, 4)`` target in the base frame.
            w_pos: weight of ``|e|^2`` (squared metric) or ``|e|`` (paper).
            w_ang: weight of ``e_ax + e_ay``.
            paper_metric: use ``w_pos |e|`` instead of ``w_pos |e|^2``.
            reg: callable ``(var, values (3,)) -> (3,)`` regulariser per joint,
                or None.

            model: also return the model step (see ``model_step``).

        Returns:
            ``(q_best (n,), e_best)``: the clamped test values of the best
            combination and its (grid-computed) total error; with ``model``,
            ``(q_best, e_best, q_model)`` where ``q_model`` is ``(n,)`` (clamped)
            or None.
        """
        ch, b = self.chain, self.block
        tv = self.test_values(q, step)
        M, A = self._transforms(q, tv)
        left = np.eye(4)
        for e in range(self.first):
            left = left @ M[e]
        right = ch.T_tail
        for e in range(len(M) - 1, self.last, -1):
            right = M[e] @ right
        P = self._tree(left, M, A, self.pre_plan, self.pre_digits, True)
        S = self._tree(right, M, A, self.suf_plan, self.suf_digits, False)
        E = _pair_errors(P, S, T_target, w_pos, w_ang, paper_metric)
        if reg is not None:
            E = E + self._reg(self.pre_vars, self.pre_digits, tv, reg)[:, None] \
                + self._reg(self.suf_vars, self.suf_digits, tv, reg)[None, :]
        i, j = divmod(int(np.argmin(E)), E.shape[1])
        q_new = np.array(q, dtype=float)
        digits = np.concatenate([self.pre_digits[i], self.suf_digits[j]])
        q_new[self._vars] = tv[self.var_slots, digits]
        if not model:
            return q_new, float(E[i, j])
        u = self.model.step(E.ravel(), (tv[:, 0] < tv[:, 1]) & (tv[:, 1] < tv[:, 2]))
        if u is None:
            return q_new, float(E[i, j]), None
        q_model = np.array(q, dtype=float)
        q_model[b] = np.clip(q[b] + u * step[b], ch.lower[b], ch.upper[b])
        return q_new, float(E[i, j]), q_model

    def _transforms(self, q, tv):
        """``F_e J_e`` of every element at ``q`` ``(m, 4, 4)``, and of the active ones
        at their three test values ``(k, 3, 4, 4)``, in one batched call."""
        ch = self.chain
        act, m = self.active, len(ch.src)
        test = tv[self._slots] * ch.mult[act][:, None] + ch.offset[act][:, None]
        T = self._kernel(np.concatenate([ch.element_values(q), test.reshape(-1)]))
        return T[:m], {e: T[i:i + 3] for e, i in self._pos.items()}

    @staticmethod
    def _tree(end, M, A, plan, digits, forward: bool) -> np.ndarray:
        """Build all variants: prefix ``end @ ...`` (forward) or suffix ``... @ end``."""
        T = end[None]
        for kind, e, col in plan:
            if kind == PLAN_CONST:
                T = T @ M[e] if forward else M[e] @ T
            elif kind == PLAN_FOLLOW:
                n_before = T.shape[0]
                d = digits[:: digits.shape[0] // n_before, col] if forward else \
                    digits[:n_before, col]
                T = T @ A[e][d] if forward else A[e][d] @ T
            elif forward:
                T = (T[:, None] @ A[e][None]).reshape(-1, 4, 4)
            else:
                T = (A[e][:, None] @ T[None]).reshape(-1, 4, 4)
        return T

    def _reg(self, names, digits, tv, reg) -> np.ndarray:
        total = np.zeros(digits.shape[0])
        for col, v in enumerate(names):
            total += reg(v, tv[self._slot[v]])[digits[:, col]]
        return total


def _digits(k: int, forward: bool) -> np.ndarray:
    """``(3^k, k)`` digit (0, 1, 2 for -, 0, +) of each variable in each variant.

    Forward (prefix) trees append the newest variable as the fastest-varying
    digit; backward (suffix) trees prepend it as the slowest-varying one.
    """
    if k == 0:
        return np.zeros((1, 0), dtype=int)
    grid = np.stack(np.meshgrid(*([np.arange(3)] * k), indexing="ij"), -1).reshape(-1, k)
    return grid if forward else grid[:, ::-1]


def _pair_errors(P, S, T_target, w_pos, w_ang, paper_metric) -> np.ndarray:
    """``(Np, Ns)`` total errors of every (prefix variant, suffix variant) pair."""
    p_T = T_target[:3, 3]
    R, d = P[:, :3, :3], P[:, :3, 3] - p_T
    s, rx, ry = S[:, :3, 3], S[:, :3, 0], S[:, :3, 1]
    W = np.empty((P.shape[0], 3, 3))
    W[:, 0], W[:, 1], W[:, 2] = d, T_target[:3, 0], T_target[:3, 1]
    UAB = W @ R  # rows: R^T d, R^T x_T, R^T y_T
    base_pre = (d * d).sum(1)
    base_suf = (s * s).sum(1)
    if paper_metric:
        D2 = base_pre[:, None] + base_suf[None, :] + 2.0 * (UAB[:, 0] @ s.T)
        E = w_pos * np.sqrt(np.maximum(D2, 0.0))
        if w_ang:
            E += w_ang * (2.0 - UAB[:, 1] @ rx.T - UAB[:, 2] @ ry.T)
        return E
    feats_pre = np.concatenate([2.0 * w_pos * UAB[:, 0], -w_ang * UAB[:, 1],
                                -w_ang * UAB[:, 2]], 1)
    feats_suf = np.concatenate([s, rx, ry], 1)
    return (w_pos * base_pre + 2.0 * w_ang)[:, None] + (w_pos * base_suf)[None, :] \
        + feats_pre @ feats_suf.T
