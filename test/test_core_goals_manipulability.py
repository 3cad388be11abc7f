"""The manipulability term's compiled form against the analytic two-link Jacobian and the
numpy measure, and in the compiled search."""

import numpy as np
import pytest

numba = pytest.importorskip("numba")

from blind_search_ik.core.goals import build_term  # noqa: E402
from blind_search_ik.core.goals.manipulability import HALF, measure  # noqa: E402
from blind_search_ik.core.robots import load_robot  # noqa: E402
from blind_search_ik.core.search import BlindSearchSolver, goal_solve  # noqa: E402
from blind_search_ik.core.search.goal_compiled import CompiledGoalSearch  # noqa: E402
from core_helpers import sample_q, two_link_arm, two_link_manipulability, untimed  # noqa: E402


def compiled_cost(solver, term, q):
    bound = goal_solve.bind(solver, term)
    fn, params = bound.terms[0].compiled()
    T_links = np.ascontiguousarray(solver.chain.fk_links(q[None])[0])
    return fn(T_links, np.array(q, dtype=float), np.array(q, dtype=float), params, np.zeros(0))


def test_the_compiled_measure_is_the_analytic_two_link_one():
    l1, l2 = 0.4, 0.3
    chain = two_link_arm(l1, l2)
    solver = BlindSearchSolver(chain, untimed(kernel="numba"))
    L = solver.length
    for q, weight in (([0.3, 0.9], 1.0), ([0.1, 0.0], 2.0), ([-1.0, 2.5], 0.5)):
        q = np.array(q)
        w = two_link_manipulability(l1, l2, q, L)
        cost = compiled_cost(solver, build_term("manipulability", weight=weight), q)
        assert cost == pytest.approx(weight * HALF / (HALF + w), abs=1e-5)


@pytest.mark.parametrize("robot", ["ur5", "panda", "gantry", "paper_leg"])
def test_the_compiled_measure_is_the_numpy_one(robot):
    chain = load_robot(robot)[0]
    solver = BlindSearchSolver(chain, untimed(kernel="numba"))
    rng = np.random.default_rng(2)
    links = [None, chain.link_names[len(chain.link_names) // 2]]
    for _ in range(5):
        q = sample_q(chain, rng)
        for link in links:
            term = build_term("manipulability", weight=0.7, link=link)
            index = chain.link_names.index(link or chain.tip_link)
            w = measure(chain, index, q[None], solver.length)[0]
            assert compiled_cost(solver, term, q) == pytest.approx(
                0.7 * HALF / (HALF + w), rel=1e-9, abs=1e-12)


def test_a_goal_with_manipulability_runs_compiled_and_follows_numpy():
    chain = load_robot("ur5")[0]
    cfg = dict(max_iterations=600, restarts=3)
    slow = BlindSearchSolver(chain, untimed(kernel="numpy", **cfg))
    fast = BlindSearchSolver(chain, untimed(kernel="numba", **cfg))
    goal = [build_term("plane", point=[0, 0, 0.3], normal=[0, 0, 1]),
            build_term("manipulability", weight=0.05)]
    assert isinstance(goal_solve.searcher(fast, goal_solve.bind(fast, goal)), CompiledGoalSearch)
    seed = sample_q(chain, np.random.default_rng(9))
    a, b = slow.solve(goal, seed), fast.solve(goal, seed)
    assert a.success and b.success, (a.reason, b.reason)
    assert (a.iterations, a.restarts) == (b.iterations, b.restarts)
    # the measure's finite differences round differently in numba and numpy (1e-10), and
    # the base and the last joint leave both terms unchanged: the searches part along
    # those two joints, not in what the goal sees
    assert np.allclose(a.q[1:5], b.q[1:5], atol=5e-3)
    assert b.term_errors["manipulability"] == pytest.approx(a.term_errors["manipulability"],
                                                            rel=1e-3)
