"""The Newton polish of a goal's hard cost (``goal_polish``): its step against a closed
form, its convergence on goals of several hard terms, numpy against compiled."""

import numpy as np
import pytest

from blind_search_ik.core.goals import build_term
from blind_search_ik.core.robots import load_robot
from blind_search_ik.core.search import BlindSearchSolver, goal_solve
from blind_search_ik.core.search.goal_polish import lm_step, points, polish_numpy
from blind_search_ik.core.search.goal_search import GoalSearch
from blind_search_ik.core.search.problem import Budget
from core_helpers import sample_q, untimed


@pytest.mark.parametrize("mu", [0.0, 1e-3, 0.5])
def test_the_step_of_a_quadratic_is_the_damped_newton_step(mu):
    """On ``f(x) = x^T A x / 2 + b^T x`` the differences are exact up to rounding, so the
    step is ``-(A + mu diag(A))^-1 (A x + b)``."""
    rng = np.random.default_rng(1)
    n = 5
    R = rng.normal(size=(n, n))
    A, b, x = R @ R.T + n * np.eye(n), rng.normal(size=n), rng.normal(size=n)
    h = np.full(n, 1e-3)
    f = np.array([0.5 * p @ A @ p + b @ p for p in points(x, h)])
    fpp = np.zeros((n, n))
    fpp[np.triu_indices(n, 1)] = f[1 + 2 * n:]
    d = np.empty(n)
    assert lm_step(f[0], f[1:1 + n], f[1 + n:1 + 2 * n], fpp, h, mu, d)
    expected = -np.linalg.solve(A + mu * np.diag(np.diag(A)), A @ x + b)
    assert np.allclose(d, expected, rtol=1e-5, atol=1e-7)


def test_the_points_are_the_centre_the_single_and_the_paired_steps():
    P = points(np.zeros(3), np.array([1.0, 2.0, 3.0]))
    assert P.tolist() == [[0, 0, 0], [1, 0, 0], [0, 2, 0], [0, 0, 3], [-1, 0, 0], [0, -2, 0],
                          [0, 0, -3], [1, 2, 0], [1, 0, 3], [0, 2, 3]]


def combined(chain, q, link):
    """A tip pose and ``link`` on a plane through its place at ``q``: met at ``q``."""
    p = chain.fk_links(q[None])[0, chain.link_names.index(link), :3, 3]
    return [build_term("pose", target=chain.fk(q)),
            build_term("plane", point=p, normal=[0, 1, 1], link=link, name="elbow")]


@pytest.mark.parametrize("robot,link", [("panda", "panda_link4"), ("ur5", "forearm_link")])
def test_the_polish_meets_a_goal_of_two_hard_terms_from_near_it(robot, link):
    chain = load_robot(robot)[0]
    solver = BlindSearchSolver(chain, untimed(kernel="numpy"))
    rng = np.random.default_rng(3)
    met = 0
    for _ in range(4):
        q = sample_q(chain, rng, margin=0.2)
        bound = goal_solve.bind(solver, combined(chain, q, link))
        search = GoalSearch(solver, bound)
        start = q + rng.normal(0.0, 0.01, chain.n)
        assert not search.met(bound.evaluate_hard(start[None], start)[1][0])
        budget = Budget(100, np.inf)
        q_out, cost, E = polish_numpy(search, start, start, budget)
        assert search.met(E) and bound.report(q_out, start)[0]
        assert 1 <= budget.used <= 12
        met += 1
    assert met == 4


def test_the_compiled_polish_follows_the_numpy_one():
    pytest.importorskip("numba")
    chain = load_robot("panda")[0]
    slow = BlindSearchSolver(chain, untimed(kernel="numpy"))
    fast = BlindSearchSolver(chain, untimed(kernel="numba"))
    rng = np.random.default_rng(4)
    for _ in range(3):
        q = sample_q(chain, rng, margin=0.2)
        goal = combined(chain, q, "panda_link4")
        start = q + rng.normal(0.0, 0.01, chain.n)
        out = []
        for solver in (slow, fast):
            search = goal_solve.searcher(solver, goal_solve.bind(solver, goal))
            budget = Budget(100, np.inf)
            q_out, cost, E = search.polish(start, start, budget)
            out.append((q_out, cost, np.asarray(E), budget.used))
        (qa, ca, Ea, ua), (qb, cb, Eb, ub) = out
        assert ua == ub and np.allclose(qa, qb, atol=1e-9)
        assert np.allclose(Ea, Eb, rtol=0, atol=1e-9)  # q within 1e-9: errors within that
        assert type(goal_solve.searcher(fast, goal_solve.bind(fast, goal))).__name__ == \
            "PolishedGoalSearch"


def test_a_solve_of_a_tip_pose_and_a_link_on_a_plane_meets_both():
    chain = load_robot("panda")[0]
    solver = BlindSearchSolver(chain, untimed(max_iterations=3000))
    rng = np.random.default_rng(5)
    for _ in range(3):
        q = sample_q(chain, rng)
        result = solver.solve(combined(chain, q, "panda_link4"), chain.mid)
        assert result.success, result.reason
        T = chain.fk(result.q)
        assert np.linalg.norm(T[:3, 3] - chain.fk(q)[:3, 3]) <= 2e-5
