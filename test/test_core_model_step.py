"""The model step near the target: damping that shrinks with the residual, and a long move
shortened along its own direction (both kernels)."""

import importlib.util

import numpy as np
import pytest

from blind_search_ik import BlindSearchSolver
from blind_search_ik.core.search.backend import NumbaBackend, NumpyBackend, compiled_kernels
from blind_search_ik.core.search.grid import BlockGrid
from blind_search_ik.core.search.model_step import (FAR_MODEL_STEPS, MAX_MODEL_STEPS,
                                                    MODEL_DAMPING, damping, move_cap)
from core_helpers import ORI_TOL, POS_TOL, robot, sample_q, smooth_path, untimed

needs_numba = pytest.mark.skipif(importlib.util.find_spec("numba") is None,
                                 reason="numba is not installed")


def quadratic_grid(grid, H, g, c):
    """``(3^k,)`` grid values of ``0.5 u^T H u + g^T u + c`` at every combination ``u``."""
    order = list(grid.block)
    n_suf = grid.suf_digits.shape[0]
    E = np.empty(grid.pre_digits.shape[0] * n_suf)
    for f in range(len(E)):
        i, j = divmod(f, n_suf)
        u = np.zeros(len(order))
        for col, v in enumerate(grid.pre_vars):
            u[order.index(v)] = grid.pre_digits[i, col] - 1
        for col, v in enumerate(grid.suf_vars):
            u[order.index(v)] = grid.suf_digits[j, col] - 1
        E[f] = 0.5 * u @ H @ u + g @ u + c
    return E


def ill_conditioned(rng, k, weakest):
    """``(k, k)`` SPD matrix with eigenvalues from 1 down to ``weakest`` (log-spaced)."""
    V, _ = np.linalg.qr(rng.normal(size=(k, k)))
    return V @ np.diag(np.geomspace(1.0, weakest, k)) @ V.T


def weakest_direction(chain, q):
    """``(n,)`` unit joint direction that moves the tip least but does move it (position /
    reach, rotation)."""
    L, h = chain.length_scale(), 1e-6
    cols = []
    for j in range(chain.n):
        d = np.zeros(chain.n)
        d[j] = h
        Ta, Tb = chain.fk(q + d), chain.fk(q - d)
        dR = Ta[:3, :3] @ Tb[:3, :3].T
        w = 0.5 * np.array([dR[2, 1] - dR[1, 2], dR[0, 2] - dR[2, 0], dR[1, 0] - dR[0, 1]])
        cols.append(np.concatenate([(Ta[:3, 3] - Tb[:3, 3]) / L, w]) / (2 * h))
    return np.linalg.svd(np.array(cols).T)[2][min(6, chain.n) - 1]  # not a self-motion


def test_damping_is_the_residual_norm_near_the_target_and_capped_far_from_it():
    """damping(e0) = sqrt(e0) below MODEL_DAMPING, MODEL_DAMPING above, 0 for e0 <= 0."""
    assert damping(1e-10) == pytest.approx(1e-5, rel=1e-12)
    assert damping(1.0) == MODEL_DAMPING
    assert damping(MODEL_DAMPING ** 2) == pytest.approx(MODEL_DAMPING)
    assert damping(0.0) == 0.0 and damping(-1e-20) == 0.0


def test_near_the_target_a_weak_direction_is_solved_in_one_model_step():
    """Grid values of a quadratic with curvatures 1 .. 1e-3 and a small centre error: the
    model step is the minimiser damped by sqrt(e0) (not by MODEL_DAMPING), within 1 % of the
    exact minimiser along every direction, the weakest included."""
    grid = BlockGrid(robot("panda"), range(7))
    rng = np.random.default_rng(5)
    H = 1e-8 * ill_conditioned(rng, 7, 1e-3)
    u_star = rng.uniform(-1.0, 1.0, 7)
    e0 = 1e-12
    E = quadratic_grid(grid, H, -H @ u_star, e0)
    u = grid.model.step(E, np.ones(7, bool))
    top = H.diagonal().max()
    assert np.allclose(u, np.linalg.solve(H + np.sqrt(e0) * top * np.eye(7), H @ u_star),
                       rtol=0, atol=1e-9)
    assert np.abs(u - u_star).max() <= 0.01 * np.abs(u_star).max()
    fixed = np.linalg.solve(H + MODEL_DAMPING * top * np.eye(7), H @ u_star)
    assert np.abs(fixed - u_star).max() > 0.1 * np.abs(u_star).max()  # what 2e-3 did


def test_a_long_model_move_is_shortened_along_its_direction():
    """A minimiser 200 steps away: the move keeps its direction and its largest joint moves
    MAX_MODEL_STEPS steps (a clip per joint would bend it)."""
    grid = BlockGrid(robot("ur5"), range(6))
    rng = np.random.default_rng(6)
    H = ill_conditioned(rng, 6, 0.1)
    u_star = rng.uniform(-1.0, 1.0, 6)
    u_star *= 200.0 / np.abs(u_star).max()
    u = grid.model.step(quadratic_grid(grid, H, -H @ u_star, 1e-12), np.ones(6, bool))
    assert np.abs(u).max() == pytest.approx(MAX_MODEL_STEPS, rel=1e-12)
    cos = u @ u_star / (np.linalg.norm(u) * np.linalg.norm(u_star))
    assert cos > 1.0 - 1e-9


def test_the_move_cap_grows_as_the_damping_shrinks():
    """move_cap: FAR_MODEL_STEPS at the full damping, times sqrt(MODEL_DAMPING / lam) below
    it, at most MAX_MODEL_STEPS (also at lam = 0)."""
    assert move_cap(MODEL_DAMPING) == pytest.approx(FAR_MODEL_STEPS, rel=1e-12)
    assert move_cap(MODEL_DAMPING / 4) == pytest.approx(2 * FAR_MODEL_STEPS, rel=1e-12)
    assert move_cap(1e-9) == MAX_MODEL_STEPS and move_cap(0.0) == MAX_MODEL_STEPS


def test_far_from_the_target_a_long_model_move_is_held_to_the_far_cap():
    """A large centre error (full damping): a minimiser 200 steps away gives a move of
    FAR_MODEL_STEPS along its direction (a drift along a near self-motion stays short)."""
    grid = BlockGrid(robot("ur5"), range(6))
    rng = np.random.default_rng(8)
    H = ill_conditioned(rng, 6, 0.1)
    u_star = rng.uniform(-1.0, 1.0, 6)
    u_star *= 200.0 / np.abs(u_star).max()
    u = grid.model.step(quadratic_grid(grid, H, -H @ u_star, 1.0), np.ones(6, bool))
    assert np.abs(u).max() == pytest.approx(FAR_MODEL_STEPS, rel=1e-12)
    expected = np.linalg.solve(H + MODEL_DAMPING * H.diagonal().max() * np.eye(6), H @ u_star)
    assert np.allclose(u, expected * FAR_MODEL_STEPS / np.abs(expected).max(), atol=1e-9)


@needs_numba
def test_the_compiled_kernel_uses_the_same_far_cap():
    """fast_kernels keeps its own copy of FAR_MODEL_STEPS (numba caches per file)."""
    from blind_search_ik.core.search import fast_kernels
    assert fast_kernels.FAR_MODEL_STEPS == FAR_MODEL_STEPS


@needs_numba
@pytest.mark.parametrize("name", ["ur5", "panda"])
def test_compiled_model_step_equals_numpy_near_the_target(name):
    """Seeds 3e-5 to 1e-3 rad from a solution (half of them along the weakest direction)
    and the model point from there, steps from
    the solver's own rule: the
    compiled model step reaches the same error as numpy's (within 1e-3 of the centre's),
    and moves alike (within 2 % of the move plus one step: near the tolerances the grid
    errors are ~1e-10 and their rounding sets how far two solves of a near-singular model
    agree)."""
    chain = robot(name)
    rng = np.random.default_rng(7)
    solver = BlindSearchSolver(chain, untimed(kernel="numpy"))
    grid = BlockGrid(chain, range(chain.n))
    backends = NumpyBackend(chain), NumbaBackend(chain, compiled_kernels("numba"))
    longest = 0.0
    for trial in range(16):
        q_goal = sample_q(chain, rng)
        off = rng.uniform(-1e-3, 1e-3, chain.n) * 10 ** rng.uniform(-1.5, 0)
        if trial % 2:  # along the weakest direction: a long move in steps
            off = 1e-3 * weakest_direction(chain, q_goal) + 1e-2 * off
        q = chain.clamp(q_goal + off)
        T = chain.fk(q_goal)
        prob = solver._problem(T, q)
        for _ in range(2):  # from the seed, then from numpy's model point (long moves)
            p_err, o_err = prob.measure(q)
            if p_err <= POS_TOL and o_err <= ORI_TOL:
                break  # the descent stops here: below, the grid errors are rounding
            step = solver._step(p_err, o_err)
            a, b = (be.block_search(grid, q, step, T, prob.w_pos, prob.w_ang, False, None, True)
                    for be in backends)
            assert (a[2] is None) == (b[2] is None)
            if a[2] is None:
                break
            e0 = prob.evaluate(q[None])[0][0]
            e_a, e_b = prob.evaluate(np.vstack([a[2], b[2]]))[0]
            assert abs(e_a - e_b) <= 1e-3 * e0
            u_a, u_b = (a[2] - q) / step, (b[2] - q) / step
            assert np.abs(u_a - u_b).max() <= 0.02 * np.abs(u_a).max() + 1.0
            longest = max(longest, np.abs(u_a).max())
            q = a[2]
    assert longest > 8.0  # some moves were longer than the old clip of 8 steps


@pytest.mark.parametrize("kernel", ["numpy", "numba"])
def test_stateless_tracking_needs_at_most_two_iterations_per_pose(kernel):
    """solve(T, q_previous) along 1 mm / 0.5 deg paths on the UR5 and the Panda: a median of at
    most 2 iterations per pose on every path, and every pose solved."""
    if kernel == "numba" and importlib.util.find_spec("numba") is None:
        pytest.skip("numba is not installed")
    for name in ("ur5", "panda"):
        chain = robot(name)
        solver = BlindSearchSolver(chain, untimed(kernel=kernel))
        for p in range(3):
            q_prev, targets = smooth_path(chain, np.random.default_rng([11, p]), 40)
            its = []
            for T in targets:
                r = solver.solve(T, q_prev)
                assert r.success, r.reason
                its.append(r.iterations)
                q_prev = r.q
            assert np.median(its) <= 2, (name, p, its)
