"""A pose goal with the clearance term: its fixed costs cut without changing an answer.
The pose kernels run with their restarts at once (the same answer and iterations as the
collision-blind solve where that answer is clear), the nearest pose needs no link frames,
the compiled report agrees with the numpy one, and the node builds its term once."""

import numpy as np
import pytest

from blind_search_ik.app.collision_setup import with_clearance
from blind_search_ik.core.collision.checker import CollisionChecker
from blind_search_ik.core.collision.geometry import load_geometry
from blind_search_ik.core.collision.scene import load_obstacles
from blind_search_ik.core.goals import Goal
from blind_search_ik.core.goals.clearance import ClearanceTerm
from blind_search_ik.core.goals.spec import build_term
from blind_search_ik.core.search import goal_fast, goal_solve
from blind_search_ik.core.search.solver import BlindSearchSolver
from collision_helpers import ARM4, ARM4_POSITIONS
from core_helpers import untimed

MARGIN = 0.02
TABLE = {"table": {"type": "box", "size": [0.5, 1.2, 0.04], "xyz": [0.55, 0, 0.30]}}


@pytest.fixture(scope="module")
def arm():
    g = load_geometry(ARM4)
    chain = g.model.chain("base_link", "tool")
    checker = CollisionChecker(g, chain, MARGIN, load_obstacles(TABLE), ARM4_POSITIONS)
    return checker, BlindSearchSolver(chain, untimed(kernel="numba", max_iterations=1500))


def _targets(checker, chain, count, seed):
    """Tip poses of random configurations coal finds clear, and random seeds."""
    rng = np.random.default_rng(seed)
    out = []
    while len(out) < count:
        q = rng.uniform(chain.lower, chain.upper)
        if checker.verify(q).ok:
            out.append((chain.fk(q), rng.uniform(chain.lower, chain.upper)))
    return out


def test_a_clear_blind_answer_is_the_answer_with_the_same_iterations(arm):
    checker, solver = arm
    term = ClearanceTerm(checker)
    same = restarted = 0
    for T, seed in _targets(checker, solver.chain, 30, 21):
        blind = solver.solve(T, seed)
        if not (blind.success and checker.clearance(blind.q[None])[0] >= 0.0):
            continue  # an answer the proxies flag: the goal's own test and search follow
        both = solver.solve(Goal([build_term("pose", target=T), term]), seed)
        assert both.success and both.term_errors["clearance"] == 0.0
        np.testing.assert_array_equal(both.q, blind.q)
        assert both.iterations == blind.iterations
        same += 1
        restarted += blind.restarts > 0  # the first descent missed: no second run of it
    assert same >= 15 and restarted >= 1


def test_the_nearest_pose_of_a_pose_and_the_clearance_needs_no_link_frames(arm):
    checker, solver = arm
    T = solver.chain.fk(solver.chain.mid + 0.3)
    bound = goal_solve.bind(solver, [build_term("pose", target=T), ClearanceTerm(checker)])
    given = bound.given()
    assert given == bound.nearest(None)  # no frames read
    np.testing.assert_array_equal(given[0], T)
    assert given[1] == {"etol": solver.config.etol, "position_only": False,
                        "orientation_tolerance": solver.config.orientation_tolerance}
    free = goal_solve.bind(solver, [build_term("free_axis", target=T, axis=[0, 0, 1]),
                                    ClearanceTerm(checker)])
    assert free.given() is None  # its nearest pose depends on the seed's frames


def test_the_compiled_report_is_the_numpy_report_with_coal_deciding(arm):
    checker, solver = arm
    bound = goal_solve.bind(solver, [build_term("pose", target=solver.chain.fk(solver.chain.mid)),
                                     ClearanceTerm(checker)])
    q = np.random.default_rng(9).uniform(solver.chain.lower, solver.chain.upper, (150, 4))
    proxy_refused = checker.clearance(q) < 0.0
    exact_ok = np.array([checker.verify(x).ok for x in q])
    kinds = {"clear": 0, "cautious": 0, "hit": 0}
    for x, refused, ok in zip(q, proxy_refused, exact_ok):
        fast, numpy_form = goal_fast.report(solver, bound, x, solver.chain.mid), \
            bound.report(x, solver.chain.mid)
        assert fast[0] == numpy_form[0] and fast[2] == numpy_form[2]
        assert fast[1].keys() == numpy_form[1].keys()
        for key, value in numpy_form[1].items():
            assert fast[1][key] == pytest.approx(value, abs=1e-12)
        assert (fast[1]["clearance"] == 0.0) == ok
        kinds["hit" if not ok else "cautious" if refused else "clear"] += 1
    assert min(kinds.values()) >= 3, kinds


def test_the_node_builds_one_clearance_term_per_checker(arm):
    checker, _ = arm
    T = np.eye(4)
    first, second = with_clearance(None, T, checker), with_clearance(None, T, checker, True)
    assert first.terms[-1] is second.terms[-1]
    assert [t.kind for t in first.terms] == ["pose", "clearance"]
    assert [t.kind for t in second.terms] == ["position", "clearance"]
    assert first.terms[-1].margin == MARGIN
