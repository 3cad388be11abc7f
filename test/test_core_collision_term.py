"""The clearance term in the goal search: an IK answer near a table that hits it without
the term and keeps the margin with it (verified with coal)."""

import numpy as np
import pytest

from blind_search_ik.core.collision.checker import CollisionChecker
from blind_search_ik.core.collision.geometry import load_geometry
from blind_search_ik.core.collision.scene import load_obstacles
from blind_search_ik.core.goals import Goal
from blind_search_ik.core.goals.clearance import ClearanceTerm
from blind_search_ik.core.goals.spec import build_term
from blind_search_ik.core.search.solver import BlindSearchSolver
from collision_helpers import ARM4, ARM4_POSITIONS, PROBE
from core_helpers import untimed

MARGIN = 0.02
TABLE = {"table": {"type": "box", "size": [0.5, 1.2, 0.04], "xyz": [0.55, 0, 0.30]}}
POINT = np.array([0.55, 0.0, 0.40])  # 8 cm above the table top
SEED = np.array([-0.67, 1.56, -1.36, 0.49])


@pytest.fixture(scope="module")
def arm():
    g = load_geometry(ARM4)
    chain = g.model.chain("base_link", "tool")
    checker = CollisionChecker(g, chain, MARGIN, load_obstacles(TABLE), ARM4_POSITIONS)
    return checker, BlindSearchSolver(chain, untimed(max_iterations=1500))


def test_without_the_term_the_answer_hits_the_table(arm):
    checker, solver = arm
    result = solver.solve(build_term("position", point=POINT), SEED)
    assert result.success
    verdict = checker.verify(result.q)
    assert not verdict.ok and verdict.distance < 0.0
    assert (verdict.body_a, verdict.body_b) == ("link3", "table")


def test_with_the_term_the_answer_keeps_the_margin_exactly(arm):
    checker, solver = arm
    goal = Goal([build_term("position", point=POINT), ClearanceTerm(checker)])
    with pytest.raises(NotImplementedError, match="needs every link frame"):
        goal.bind(solver.chain, 1e-4, 1e-4, solver.length, solver.q_preferred,
                  solver.joint_scale).hard[1].compiled()
    result = solver.solve(goal, SEED)
    assert result.success, result.reason
    assert result.term_errors["clearance"] == 0.0
    assert result.term_errors["position"] <= solver.config.etol
    verdict = checker.verify(result.q)
    assert verdict.ok and verdict.distance >= MARGIN
    np.testing.assert_allclose(solver.chain.fk(result.q)[:3, 3], POINT, atol=solver.config.etol)


def test_the_term_error_is_the_margin_violation_and_its_compiled_form_agrees(arm):
    checker, solver = arm
    bound = Goal([ClearanceTerm(checker)]).bind(solver.chain, 1e-4, 1e-4, solver.length,
                                                solver.q_preferred, solver.joint_scale)
    (term,) = bound.hard
    q = np.random.default_rng(5).uniform(solver.chain.lower, solver.chain.upper, (64, 4))
    T = solver.chain.fk_links(q)
    expected = np.maximum(0.0, -checker.clearance(q))
    np.testing.assert_allclose(term.errors(T, q)[:, 0], expected, atol=1e-12)
    assert 5 <= (expected > 0).sum() <= 60
    kernel, params = term.compiled_form()
    out = np.zeros(1)
    for k in range(len(q)):
        cost = kernel(np.ascontiguousarray(T[k]), q[k], q[k], params, out)
        assert out[0] == pytest.approx(expected[k], abs=1e-12)
        assert cost == pytest.approx((expected[k] / term.scales[0]) ** 2, abs=1e-12)


def test_a_single_configuration_adds_the_exact_violation(arm):
    checker, solver = arm
    bound = Goal([ClearanceTerm(checker)]).bind(solver.chain, 1e-4, 1e-4, solver.length,
                                                solver.q_preferred, solver.joint_scale)
    (term,) = bound.hard
    q = np.array([[-0.0, 2.0, -1.48, 1.73]])  # link3 in the table
    exact = checker.verify(q[0]).distance
    assert term.errors(solver.chain.fk_links(q), q)[0, 0] >= MARGIN - exact > 0.0


def test_a_checker_of_another_chain_is_refused():
    g = load_geometry(PROBE)
    probe = CollisionChecker(g, g.model.chain("base", "probe"))
    arm_chain = load_geometry(ARM4).model.chain("base_link", "tool")
    with pytest.raises(ValueError, match=r"clearance: the collision checker is for the chain "
                       r"base -> probe \['x', 'y', 'z'\], not base_link -> tool"):
        Goal([ClearanceTerm(probe)]).bind(arm_chain, 1e-4, 1e-4, 1.0, np.zeros(4), np.ones(4))
