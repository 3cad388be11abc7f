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
    result = solver.solve(goal, SEED)
    assert result.success, result.reason
    assert result.term_errors["clearance"] == 0.0
    assert result.term_errors["position"] <= solver.config.etol
    verdict = checker.verify(result.q)
    assert verdict.ok and verdict.distance >= MARGIN
    np.testing.assert_allclose(solver.chain.fk(result.q)[:3, 3], POINT, atol=solver.config.etol)


def _bound_clearance(checker, solver):
    """The clearance term of ``checker`` bound to ``solver``'s chain (its one hard term)."""
    bound = Goal([ClearanceTerm(checker)]).bind(solver.chain, 1e-4, 1e-4, solver.length,
                                                solver.q_preferred, solver.joint_scale)
    (term,) = bound.hard
    return term


def test_the_term_error_is_the_margin_violation_and_its_compiled_form_agrees(arm):
    checker, solver = arm
    term = _bound_clearance(checker, solver)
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


def test_a_configuration_the_exact_check_refuses_is_never_met(arm):
    """The term does not call coal: its proxies are conservative, so every configuration
    coal finds closer than the margin has a positive error (single ones too)."""
    checker, solver = arm
    term = _bound_clearance(checker, solver)
    q = np.random.default_rng(7).uniform(solver.chain.lower, solver.chain.upper, (200, 4))
    errors = term.errors(solver.chain.fk_links(q), q)[:, 0]
    refused = np.array([not checker.verify(x).ok for x in q])
    assert 10 <= refused.sum() <= 190
    assert np.all(errors[refused] > 0.0)
    one = np.array([[-0.0, 2.0, -1.48, 1.73]])  # link3 in the table
    verdict = checker.verify(one[0])
    assert not verdict.ok and checker.clearance(one)[0] < 0.0
    assert term.errors(solver.chain.fk_links(one), one)[0, 0] == \
        pytest.approx(MARGIN - verdict.distance, abs=1e-12)  # coal's violation


def test_a_single_configuration_the_proxies_refuse_but_coal_clears_is_met(arm):
    checker, solver = arm
    term = _bound_clearance(checker, solver)
    q = np.random.default_rng(8).uniform(solver.chain.lower, solver.chain.upper, (600, 4))
    proxy_refused = checker.clearance(q) < 0.0
    exact_ok = np.array([checker.verify(x).ok for x in q])
    cautious = np.flatnonzero(proxy_refused & exact_ok)
    assert len(cautious) >= 3
    assert np.all(exact_ok[~proxy_refused])  # proxy clear: coal too
    for k in cautious[:5]:
        one = q[k][None]
        assert term.errors(solver.chain.fk_links(one), one)[0, 0] == 0.0


def test_a_checker_of_another_chain_is_refused():
    g = load_geometry(PROBE)
    probe = CollisionChecker(g, g.model.chain("base", "probe"))
    arm_chain = load_geometry(ARM4).model.chain("base_link", "tool")
    with pytest.raises(ValueError, match=r"clearance: the collision checker is for the chain "
                       r"base -> probe \['x', 'y', 'z'\], not base_link -> tool"):
        Goal([ClearanceTerm(probe)]).bind(arm_chain, 1e-4, 1e-4, 1.0, np.zeros(4), np.ones(4))


@pytest.fixture(scope="module")
def compiled_arm(arm):
    checker, _ = arm
    return checker, BlindSearchSolver(checker.chain, untimed(max_iterations=1500,
                                                             kernel="numba"))


def test_clearance_is_a_kind_with_a_margin_field(arm):
    checker, solver = arm
    term = build_term("clearance", checker=checker, margin=0.05)
    assert (term.kind, term.hard, term.margin, term.name) == ("clearance", True, 0.05,
                                                              "clearance")
    assert build_term("clearance", checker=checker).margin == MARGIN
    for bad, match in ((dict(checker=checker, margin=-0.01), r"clearance\.margin: must be >= 0"),
                       (dict(checker=checker, margin=float("inf")),
                        r"clearance\.margin: must be >= 0 and finite"),
                       (dict(margin=0.01), r"clearance\.checker: required field missing"),
                       (dict(checker="arm"), r"clearance\.checker: expected a CollisionChecker"),
                       (dict(checker=checker, link="link3"), r"clearance\.link: clearance "
                        r"covers every link")):
        with pytest.raises(ValueError, match=match):
            build_term("clearance", **bad)


def test_a_term_margin_wider_than_the_checker_shifts_the_error(arm):
    checker, solver = arm
    wide = Goal([build_term("clearance", checker=checker, margin=0.1)]).bind(
        solver.chain, 1e-4, 1e-4, solver.length, solver.q_preferred, solver.joint_scale)
    q = np.random.default_rng(7).uniform(solver.chain.lower, solver.chain.upper, (32, 4))
    expected = np.maximum(0.0, -(checker.clearance(q) + MARGIN - 0.1))
    np.testing.assert_allclose(wide.hard[0].errors(solver.chain.fk_links(q), q)[:, 0],
                               expected, atol=1e-12)


def test_the_compiled_search_takes_the_term_and_reads_every_proxy_frame(compiled_arm):
    from blind_search_ik.core.search.goal_compiled import CompiledGoalSearch, compiled_terms
    from blind_search_ik.core.search.goal_solve import searcher

    checker, solver = compiled_arm
    goal = Goal([build_term("position", point=POINT),
                 build_term("clearance", checker=checker, margin=0.03)])
    bound = goal.bind(solver.chain, 1e-4, 1e-4, solver.length, solver.q_preferred,
                      solver.joint_scale)
    term = bound.hard[1]
    frames, _ = checker.proxy.link_frame_centers(solver.chain)
    assert term.links_read() == sorted({int(f) for f in frames if f >= 0})
    assert len(term.links_read()) >= 3
    assert isinstance(searcher(solver, bound), CompiledGoalSearch)
    fn, params = term.compiled()
    assert params[1] == 0.03  # the header's margin is the term's
    q = np.random.default_rng(11).uniform(solver.chain.lower, solver.chain.upper, (64, 4))
    T = solver.chain.fk_links(q)
    numpy_errors = term.errors(T, q)[:, 0]
    out = np.zeros(1)
    compiled_errors = []
    for k in range(len(q)):
        fn(np.ascontiguousarray(T[k]), q[k], q[k], params, out)
        compiled_errors.append(out[0])
    np.testing.assert_allclose(compiled_errors, numpy_errors, atol=1e-12)
    assert 5 <= (numpy_errors > 0).sum() <= 60
    assert compiled_terms(bound) is not None


def test_the_compiled_goal_search_answer_keeps_the_margin_exactly(compiled_arm):
    checker, solver = compiled_arm
    goal = Goal([build_term("position", point=POINT),
                 build_term("clearance", checker=checker)])
    result = solver.solve(goal, SEED)
    assert result.success, result.reason
    assert result.term_errors["clearance"] == 0.0
    verdict = checker.verify(result.q)
    assert verdict.ok and verdict.distance >= MARGIN
    np.testing.assert_allclose(solver.chain.fk(result.q)[:3, 3], POINT, atol=solver.config.etol)


def test_a_clear_pose_kernel_answer_is_the_answer_and_one_in_collision_is_searched_on(arm):
    """Position + clearance: the pose kernels run first (the clearance is only a test);
    their answer stands when it is clear, else the goal search moves it clear."""
    checker, solver = arm
    bound = Goal([build_term("position", point=POINT), ClearanceTerm(checker)]).bind(
        solver.chain, 1e-4, 1e-4, solver.length, solver.q_preferred, solver.joint_scale)
    near = bound.nearest(solver.chain.fk_links(SEED[None])[0])
    assert near is not None
    T, changes, q_pref = near
    np.testing.assert_array_equal(T[:3, 3], POINT)
    assert changes == {"etol": 1e-4, "position_only": True, "orientation_tolerance": 1e-4}
    assert q_pref is None
    # a seed whose position answer is clear: the same answer as the bare position solve
    clear_seed = np.array([0.1, 0.3, -0.5, 1.0])  # its answer 0.031 m from the table
    bare = solver.solve(build_term("position", point=POINT), clear_seed)
    assert bare.success and checker.verify(bare.q).ok
    both = solver.solve(Goal([build_term("position", point=POINT), ClearanceTerm(checker)]),
                        clear_seed)
    assert both.success
    np.testing.assert_array_equal(both.q, bare.q)
    # SEED's position answer hits the table (above): the goal's answer is clear
    hit = solver.solve(Goal([build_term("position", point=POINT), ClearanceTerm(checker)]),
                       SEED)
    assert hit.success and checker.verify(hit.q).ok


def test_an_answer_in_collision_is_retried_from_the_same_random_starts(arm):
    """The pose kernels' answer from SEED hits the table: the restarts from random seeds
    (the solver's random_seed) give a clear answer, the same one every time."""
    checker, solver = arm
    goal = Goal([build_term("position", point=POINT), ClearanceTerm(checker)])
    first, second = solver.solve(goal, SEED), solver.solve(goal, SEED)
    assert first.success and second.success
    np.testing.assert_array_equal(first.q, second.q)
    assert checker.verify(first.q).distance >= MARGIN
    np.testing.assert_allclose(solver.chain.fk(first.q)[:3, 3], POINT, atol=solver.config.etol)
