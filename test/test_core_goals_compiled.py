"""The compiled goal search and the terms' compiled forms against the numpy ones."""

import numpy as np
import pytest

numba = pytest.importorskip("numba")

from blind_search_ik.core.goals import Goal, build_term  # noqa: E402
from blind_search_ik.core.robots import load_robot  # noqa: E402
from blind_search_ik.core.search import BlindSearchSolver  # noqa: E402
from blind_search_ik.core.search.goal_compiled import compiled_terms  # noqa: E402
from core_helpers import sample_q, untimed  # noqa: E402


@numba.njit
def tip_height(T_links, q):
    """A user term: the tip's height above 0.2 m, squared."""
    return (T_links[-1, 2, 3] - 0.2) ** 2


def tip_height_numpy(T_links, q):
    return (T_links[:, -1, 2, 3] - 0.2) ** 2


def goals(chain, rng):
    q_t = sample_q(chain, rng)
    T = chain.fk(q_t)
    elbow = chain.fk_links(q_t[None])[0, 2, :3, 3]
    return {
        "look_at": [build_term("look_at", point=[0.5, 0.2, 0.1], axis=[0, 0, 1])],
        "plane": [build_term("plane", point=[0, 0, 0.3], normal=[0, 1, 1], link="forearm_link")],
        "line": [build_term("line", point=[0.3, 0.1, 0.2], direction=[1, 1, 0])],
        "pose+plane": [build_term("pose", target=T),
                       build_term("plane", point=elbow, normal=[0, 0, 1], link="forearm_link")],
        "free_axis+margin": [build_term("free_axis", target=T, axis=[1, 0, 0], link="wrist_3_link"),
                             build_term("limit_margin", weight=0.1)],
        "axis_bounds+posture": [build_term("axis_bounds", target=T, position_bounds=[0.01, 0, 0],
                                           rotation_bounds=[0.1, 0.1, 0.1]),
                                build_term("posture", weight=0.01), build_term("displacement")],
    }


@pytest.fixture(scope="module")
def solvers():
    chain = load_robot("ur5")[0]
    cfg = dict(max_iterations=600, restarts=3)
    return (BlindSearchSolver(chain, untimed(kernel="numpy", **cfg)),
            BlindSearchSolver(chain, untimed(kernel="numba", **cfg)))


@pytest.mark.parametrize("name", ["look_at", "plane", "line", "pose+plane", "free_axis+margin",
                                  "axis_bounds+posture"])
def test_compiled_search_follows_the_numpy_search(solvers, name):
    slow, fast = solvers
    goal = goals(slow.chain, np.random.default_rng(2))[name]
    seed = sample_q(slow.chain, np.random.default_rng(9))
    a, b = slow.solve(goal, seed), fast.solve(goal, seed)
    assert (a.success, a.iterations, a.restarts) == (b.success, b.iterations, b.restarts)
    assert np.allclose(a.q, b.q, atol=1e-9)
    assert a.success, a.reason


def test_each_compiled_form_gives_the_numpy_errors_and_costs(solvers):
    slow, _ = solvers
    chain = slow.chain
    rng = np.random.default_rng(4)
    terms = [t for g in goals(chain, rng).values() for t in g]
    names = [f"t{i}" for i in range(len(terms))]
    for t, name in zip(terms, names):
        t.name = name
    bound = Goal(terms + [build_term("user", compiled=tip_height, name="u")]).bind(
        chain, 2e-5, 1e-4, slow.length, slow.q_preferred, slow.joint_scale)
    fns, params, poffs, eoffs, hard = compiled_terms(bound)
    q, seed = sample_q(chain, rng, 5), sample_q(chain, rng)
    T = chain.fk_links(q)
    for i, t in enumerate(bound.terms):
        for b in range(len(q)):
            out = np.zeros(eoffs[i + 1] - eoffs[i])
            cost = fns[i](np.ascontiguousarray(T[b]), q[b], seed, params[poffs[i]:poffs[i + 1]],
                          out)
            assert cost == pytest.approx(t.cost(T[b:b + 1], q[b:b + 1], seed)[0], rel=1e-9,
                                         abs=1e-12)
            assert np.allclose(out, t.errors(T[b:b + 1], q[b:b + 1])[0], atol=1e-12)


def test_a_compiled_user_term_steers_as_its_numpy_twin(solvers):
    slow, fast = solvers
    T = slow.chain.fk(sample_q(slow.chain, np.random.default_rng(6)))
    seed = np.zeros(6)
    py = [build_term("free_axis", target=T, axis=[0, 1, 0]),
          build_term("user", weight=0.5, function=tip_height_numpy)]
    nj = [py[0], build_term("user", weight=0.5, compiled=tip_height)]
    a, b, c = slow.solve(py, seed), fast.solve(nj, seed), slow.solve(nj, seed)
    assert a.success and b.success and c.success
    assert a.iterations == b.iterations == c.iterations
    assert np.allclose(a.q, b.q, atol=1e-9) and np.allclose(a.q, c.q, atol=1e-9)
    assert b.term_errors["user"] == pytest.approx(tip_height_numpy(
        slow.chain.fk_links(b.q[None]), b.q[None])[0], abs=1e-15)


def test_solve_batch_of_goals_equals_solve_row_by_row(solvers):
    _, fast = solvers
    chain = fast.chain
    rng = np.random.default_rng(8)
    targets = [chain.fk(sample_q(chain, rng)) for _ in range(3)]
    batch = [[build_term("free_axis", target=T, axis=[0, 0, 1])] for T in targets]
    out = fast.solve_batch(batch, np.zeros(6))
    for i, goal in enumerate(batch):
        r = fast.solve(goal, np.zeros(6))
        assert np.array_equal(out.q[i], r.q) and out.success[i] == r.success
        assert out.iterations[i] == r.iterations


@numba.njit
def pull_to_zero(T_links, q):
    """A user term: the built-in posture's cost toward q = 0."""
    s = 0.0
    for j in range(q.shape[0]):
        s += q[j] ** 2
    return s


def test_a_compiled_user_term_reading_no_link_is_the_built_in_search(solvers):
    _, fast = solvers
    T = fast.chain.fk(sample_q(fast.chain, np.random.default_rng(6)))
    look = [build_term("position", point=T[:3, 3]),
            build_term("look_at", point=T[:3, 3] + 0.3 * T[:3, 2], axis=[0, 0, 1])]
    built = fast.solve(look + [build_term("posture", weight=0.01, q_ref=np.zeros(6))],
                       fast.chain.mid)
    user = fast.solve(look + [build_term("user", weight=0.01, compiled=pull_to_zero, links=())],
                      fast.chain.mid)
    assert built.iterations == user.iterations and np.array_equal(built.q, user.q)
    assert built.term_errors["posture"] == pytest.approx(user.term_errors["user"], rel=1e-12)


def test_user_links_are_checked_against_the_chain(solvers):
    _, fast = solvers
    with pytest.raises(ValueError, match="u.links: unknown link 'hand'; the chain's links"):
        fast.solve([build_term("position", point=[0.3, 0, 0.3]),
                    build_term("user", compiled=pull_to_zero, links=["hand"], name="u")],
                   np.zeros(6))
