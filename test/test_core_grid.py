"""The combination table and the split grid: every combination, exactly as brute force."""

import numpy as np
import pytest

from blind_search_ik import combination_table, load_chain
from blind_search_ik.core.search.grid import BlockGrid
from blind_search_ik.core.search.model_step import MODEL_DAMPING
from blind_search_ik.core.pose_error import total_error
from core_helpers import MIMIC_ARM, robot, sample_q, snake


def test_combination_table_is_the_papers_table_1():
    """For n joints the table has all 3^n - 1 distinct +/-/0 rows and leaves out 'no change'."""
    for n in range(1, 7):
        table = combination_table(n)
        assert table.shape == (3 ** n - 1, n)
        assert len({tuple(r) for r in table}) == 3 ** n - 1
        assert set(np.unique(table)) <= {-1.0, 0.0, 1.0}
        assert not np.any(np.all(table == 0, axis=1))


def test_combination_table_rejects_zero_joints():
    """A table for zero joints is an error, not an empty array."""
    with pytest.raises(ValueError, match="n >= 1"):
        combination_table(0)


def brute_force(chain, q, step, T, Kp, Ka, metric, position_only, length):
    """Minimum total error over the paper's table and 'no change', by flat FK."""
    combos = np.vstack([np.zeros(chain.n), combination_table(chain.n)])
    qs = chain.clamp(q + combos * step)
    E = total_error(chain.fk_batch(qs), T, Kp, Ka, metric, length, position_only)
    return qs, E


CHAINS = {
    "ur5": lambda: robot("ur5"),
    "panda": lambda: robot("panda"),
    "gantry": lambda: robot("gantry"),
    "paper_leg": lambda: robot("paper_leg"),
    "mimic_arm": lambda: load_chain(MIMIC_ARM, "base", "tip"),
}


@pytest.mark.parametrize("name", sorted(CHAINS))
@pytest.mark.parametrize("metric,position_only", [("squared", False), ("paper", False),
                                                  ("squared", True)])
def test_grid_equals_brute_force(name, metric, position_only):
    """The split grid finds the same best combination and error as FK of all 3^n rows."""
    chain = CHAINS[name]()
    rng = np.random.default_rng(11)
    grid = BlockGrid(chain, range(chain.n))
    L = 0.7
    for _ in range(5):
        q = sample_q(chain, rng)
        T = chain.fk(sample_q(chain, rng))
        step = rng.uniform(0.01, 0.4, chain.n)
        w_pos = 1.0 if metric == "paper" else 1.0 / L ** 2
        q_best, e_best = grid.search_numpy(q, step, T, w_pos, 0.0 if position_only else 1.0,
                                     metric == "paper", None)
        qs, E = brute_force(chain, q, step, T, 1.0, 1.0, metric, position_only, L)
        assert e_best == pytest.approx(E.min(), abs=1e-9)
        assert total_error(chain.fk(q_best)[None], T, 1.0, 1.0, metric, L, position_only)[0] \
            == pytest.approx(E.min(), abs=1e-9)


def test_grid_clamps_every_test_value_to_the_limits():
    """Steps that would cross a limit are evaluated, and returned, at the limit."""
    chain = robot("panda")
    grid = BlockGrid(chain, range(chain.n))
    q = chain.upper - 1e-3
    T = chain.fk(chain.clamp(q + 0.5))  # pushes every joint past its upper limit
    q_best, _ = grid.search_numpy(q, np.full(chain.n, 0.5), T, 1.0, 1.0, False, None)
    assert np.all(q_best <= chain.upper) and np.all(q_best >= chain.lower)


def test_grid_blocks_of_a_long_chain_match_brute_force_over_the_block():
    """A block in the middle of a 12-joint chain is searched exactly, other joints held."""
    chain = snake(12)
    rng = np.random.default_rng(5)
    block = range(4, 9)
    grid = BlockGrid(chain, block)
    q, T = sample_q(chain, rng), chain.fk(sample_q(chain, rng))
    step = np.full(chain.n, 0.2)
    q_best, e_best = grid.search_numpy(q, step, T, 1.0, 1.0, False, None)
    combos = np.zeros((3 ** 5, chain.n))
    combos[:, 4:9] = np.vstack([np.zeros(5), combination_table(5)])
    E = total_error(chain.fk_batch(chain.clamp(q + combos * step)), T)
    assert e_best == pytest.approx(E.min(), abs=1e-9)
    assert np.array_equal(q_best[:4], q[:4]) and np.array_equal(q_best[9:], q[9:])


def test_grid_adds_a_per_joint_regulariser_exactly():
    """A posture term per joint is added to every combination's error, as brute force does."""
    chain = robot("ur5")
    rng = np.random.default_rng(2)
    grid = BlockGrid(chain, range(chain.n))
    q, T = sample_q(chain, rng), chain.fk(sample_q(chain, rng))
    step, ref = np.full(chain.n, 0.1), sample_q(chain, rng)
    _, e_best = grid.search_numpy(q, step, T, 1.0, 1.0, False, lambda v, x: 0.3 * (x - ref[v]) ** 2)
    qs, E = brute_force(chain, q, step, T, 1.0, 1.0, "squared", False, 1.0)
    E = E + 0.3 * ((qs - ref) ** 2).sum(1)
    assert e_best == pytest.approx(E.min(), abs=1e-9)


def test_model_step_is_the_minimum_of_the_interpolating_quadratic():
    """From the grid values of a quadratic, the model step is the exact minimiser of that
    quadratic with the Levenberg damping MODEL_DAMPING * max(diag H) on the diagonal."""
    chain = robot("panda")
    grid = BlockGrid(chain, range(chain.n))
    rng = np.random.default_rng(4)
    A = rng.normal(size=(7, 7))
    H, g = A @ A.T + 7 * np.eye(7), rng.normal(size=7)
    n_suf = grid.suf_digits.shape[0]
    E = np.empty(grid.pre_digits.shape[0] * n_suf)
    for f in range(len(E)):
        i, j = divmod(f, n_suf)
        u = np.zeros(7)
        for c, v in enumerate(grid.pre_vars):
            u[list(grid.block).index(v)] = grid.pre_digits[i, c] - 1
        for c, v in enumerate(grid.suf_vars):
            u[list(grid.block).index(v)] = grid.suf_digits[j, c] - 1
        E[f] = 0.5 * u @ H @ u + g @ u + 3.0
    def damped(Hs):
        return Hs + MODEL_DAMPING * Hs.diagonal().max() * np.eye(len(Hs))

    step = grid.model.step(E, np.ones(7, bool))
    assert np.allclose(step, np.linalg.solve(damped(H), -g), atol=1e-9)
    assert not np.allclose(step, np.linalg.solve(H, -g), atol=1e-6)  # the damping is on
    held = np.ones(7, bool)
    held[2] = False
    step = grid.model.step(E, held)
    assert step[2] == 0.0
    keep = np.flatnonzero(held)
    assert np.allclose(step[keep], np.linalg.solve(damped(H[np.ix_(keep, keep)]), -g[keep]),
                       atol=1e-9)


def test_model_step_is_refused_without_a_minimum():
    """A grid that curves down along a joint gives no model step."""
    grid = BlockGrid(robot("ur5"), range(6))
    E = -np.arange(3 ** 6, dtype=float) ** 2
    assert grid.model.step(E, np.ones(6, bool)) is None


def test_grid_digits_cover_exactly_the_papers_table():
    """The prefix x suffix digit tables of a block enumerate every row of Table 1 once,
    plus 'no change'."""
    for name in ("ur5", "panda"):
        grid = BlockGrid(robot(name), range(robot(name).n))
        order = list(grid.block)
        rows = set()
        for i in range(grid.pre_digits.shape[0]):
            for j in range(grid.suf_digits.shape[0]):
                d = np.zeros(len(order))
                for c, v in enumerate(grid.pre_vars):
                    d[order.index(v)] = grid.pre_digits[i, c] - 1
                for c, v in enumerate(grid.suf_vars):
                    d[order.index(v)] = grid.suf_digits[j, c] - 1
                rows.add(tuple(d))
        table = {tuple(r) for r in combination_table(len(order))}
        assert len(rows) == 3 ** len(order) and rows - table == {tuple([0.0] * len(order))}
