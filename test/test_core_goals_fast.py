"""A goal solve's compiled fixed costs (``goal_fast``) against the numpy references:
the nearest pose and the clamped seed, the link frames, the report."""

import numpy as np
import pytest

numba = pytest.importorskip("numba")

from blind_search_ik.core.goals import Goal, build_term  # noqa: E402
from blind_search_ik.core.robots import load_robot  # noqa: E402
from blind_search_ik.core.search import BlindSearchSolver, goal_fast, goal_solve  # noqa: E402
from core_helpers import sample_q, untimed  # noqa: E402


@numba.njit
def tip_height(T_links, q):
    return (T_links[-1, 2, 3] - 0.2) ** 2


@pytest.fixture(scope="module", params=["ur5", "panda"])
def solver(request):
    return BlindSearchSolver(load_robot(request.param)[0], untimed(kernel="numba"))


def nearest_terms(T):
    return [build_term("free_axis", target=T, axis=[0, 0, 1]),
            build_term("free_axis", target=T, axis=[1, 2, -0.5]),
            build_term("axis_bounds", target=T, rotation_bounds=[0, 0, np.inf]),
            build_term("axis_bounds", target=T, position_bounds=[0.01, 0.0, 0.02],
                       rotation_bounds=[0.2, np.inf, 0.1])]


def test_the_compiled_nearest_pose_is_the_numpy_one(solver):
    chain, rng = solver.chain, np.random.default_rng(4)
    lo, hi = chain.lower, chain.upper
    compared = 0
    for _ in range(6):
        T = chain.fk(sample_q(chain, rng))
        # seeds inside and outside the limits
        for seed in (sample_q(chain, rng), hi + 0.3 * (hi - lo) * rng.uniform(0, 1, chain.n)):
            for term in nearest_terms(T):
                bound = goal_solve.bind(solver, term)
                near, q0, clamped, as_given = goal_fast.nearest(solver, bound, seed)
                assert np.array_equal(q0, chain.clamp(seed))
                assert clamped == bool(np.any(chain.clamp(seed) != seed))
                assert np.array_equal(as_given, seed)
                ref = bound.nearest(chain.fk_links(q0[None])[0])
                assert (near is None) == (ref is None)
                if ref is not None:
                    assert np.allclose(near[0], ref[0], rtol=0, atol=1e-12)
                    assert near[1:] == ref[1:]
                    compared += 1
    assert compared >= 40


def test_the_nearest_pose_meets_its_term_exactly(solver):
    """An independent check: the nearest pose has zero error for its term, and among the
    target's turns about the axis none is nearer the seed's tip orientation."""
    chain, rng = solver.chain, np.random.default_rng(5)
    from blind_search_ik.core.kinematics import rotation_angle, rotvec_to_matrix
    for _ in range(5):
        T, seed = chain.fk(sample_q(chain, rng)), sample_q(chain, rng)
        term = build_term("free_axis", target=T, axis=[0, 0, 1])
        near = goal_fast.nearest(solver, goal_solve.bind(solver, term), seed)[0][0]
        assert np.allclose(near[:3, 3], T[:3, 3], atol=1e-15)
        assert np.allclose(near[:3, 2], T[:3, 2], atol=1e-12)
        R_seed = chain.fk(seed)[:3, :3]
        best = rotation_angle(R_seed.T @ near[:3, :3])
        turns = [T[:3, :3] @ rotvec_to_matrix([0, 0, a]) for a in np.linspace(-np.pi, np.pi, 721)]
        assert best <= min(rotation_angle(R_seed.T @ R) for R in turns) + 1e-12


def test_a_seed_that_is_not_finite_or_of_the_wrong_shape_is_refused(solver):
    T = solver.chain.fk(solver.chain.mid)
    term = build_term("free_axis", target=T, axis=[0, 0, 1])
    bad = solver.chain.mid.copy()
    bad[1] = np.nan
    with pytest.raises(ValueError, match="q_seed contains NaN or inf"):
        solver.solve(term, bad)
    with pytest.raises(ValueError, match=r"q_seed: expected shape \(%d,\)" % solver.chain.n):
        solver.solve(term, np.zeros(solver.chain.n + 1))


def test_the_compiled_link_frames_are_the_chains(solver):
    chain, rng = solver.chain, np.random.default_rng(6)
    bound = goal_solve.bind(solver, build_term("position", point=[0.3, 0, 0.2]))
    for _ in range(4):
        q = sample_q(chain, rng)
        ref = chain.fk_links(q[None])[0]
        for i in range(len(chain.link_names)):
            assert np.allclose(goal_fast.frames(solver, bound, q, i)[i], ref[i], atol=1e-12)


def test_the_compiled_report_is_the_numpy_report(solver):
    chain, rng = solver.chain, np.random.default_rng(7)
    T = chain.fk(sample_q(chain, rng))
    mid = chain.link_names[len(chain.link_names) // 2]
    goal = Goal([build_term("pose", target=T), build_term("free_axis", target=T, axis=[0, 1, 0]),
                 build_term("plane", point=[0, 0, 0.3], normal=[0, 0, 1], link=mid),
                 build_term("look_at", point=[0.5, 0.2, 0.1], axis=[0, 0, 1]),
                 build_term("axis_bounds", target=T, rotation_bounds=[0, 0, 0.2]),
                 build_term("posture", weight=0.3), build_term("limit_margin", weight=2.0),
                 build_term("displacement", weight=0.5),
                 build_term("user", compiled=tip_height, weight=0.7)])
    bound = goal_solve.bind(solver, goal)
    for _ in range(4):
        q, seed = sample_q(chain, rng), sample_q(chain, rng)
        ok_a, errors_a, unmet_a = bound.report(q, seed)
        ok_b, errors_b, unmet_b = goal_fast.report(solver, bound, q, seed)
        assert list(errors_a) == list(errors_b) and len(errors_a) == 12
        for key in errors_a:
            assert errors_b[key] == pytest.approx(errors_a[key], rel=1e-9, abs=1e-12), key
        assert ok_a == ok_b and len(unmet_a) == len(unmet_b)
        assert [u.split(" (")[0] for u in unmet_a] == [u.split(" (")[0] for u in unmet_b]


def test_reports_of_goals_that_share_kernels_or_links_are_each_their_own(solver):
    """The kernels' offsets are kept per layout and the link masks per set of links, shared
    by the goals that have them: goals in turn, in both orders, on different links and with
    the same kinds in another order, each give the numpy report."""
    chain, rng = solver.chain, np.random.default_rng(8)
    T = chain.fk(sample_q(chain, rng))
    a, b = chain.link_names[2], chain.link_names[-2]
    goals = [[build_term("plane", point=[0, 0, 0.3], normal=[0, 0, 1], link=a)],
             [build_term("plane", point=[0, 0, 0.3], normal=[0, 0, 1], link=b)],
             [build_term("free_axis", target=T, axis=[0, 0, 1]), build_term("posture", weight=0.3)],
             [build_term("posture", weight=0.3), build_term("free_axis", target=T, axis=[0, 0, 1])],
             [build_term("pose", target=T),
              build_term("plane", point=[0, 0, 0.2], normal=[0, 1, 0], link=a, name="p2")]]
    compared = 0
    for goal in goals + goals[::-1]:
        bound = goal_solve.bind(solver, goal)
        for _ in range(2):
            q, seed = sample_q(chain, rng), sample_q(chain, rng)
            ok_a, errors_a, unmet_a = bound.report(q, seed)
            ok_b, errors_b, unmet_b = goal_fast.report(solver, bound, q, seed)
            assert list(errors_a) == list(errors_b)
            for key in errors_a:
                assert errors_b[key] == pytest.approx(errors_a[key], rel=1e-9, abs=1e-12), key
            assert ok_a == ok_b and len(unmet_a) == len(unmet_b)
            compared += 1
    assert compared == 20


def test_the_report_of_a_zero_weight_or_numpy_term_falls_back_to_numpy(solver):
    chain = solver.chain
    T = chain.fk(chain.mid)
    for extra in (build_term("posture", weight=0.0),
                  build_term("user", function=lambda T_links, q: q[:, 0] ** 2, weight=1.0)):
        bound = goal_solve.bind(solver, [build_term("pose", target=T), extra])
        q = chain.mid + 0.2
        assert goal_fast.report(solver, bound, q, chain.mid) == bound.report(q, chain.mid)


def test_free_axis_goals_missed_by_the_first_descent_are_met_by_the_next_attempts():
    """Far targets on the panda from mid-limits: every one met (checked by FK: the
    origin and the tool axis), some of them only after the first descent toward the
    nearest pose missed (``restarts`` counts the attempts after it)."""
    chain = load_robot("panda")[0]
    solver = BlindSearchSolver(chain, untimed(kernel="numba", max_iterations=4000))
    rng = np.random.default_rng(12)
    restarted = 0
    for _ in range(12):
        T = chain.fk(sample_q(chain, rng))
        r = solver.solve(build_term("free_axis", target=T, axis=[0, 0, 1]), chain.mid)
        assert r.success, r.reason
        T_q = chain.fk(r.q)
        assert np.linalg.norm(T_q[:3, 3] - T[:3, 3]) <= 2e-5
        assert np.arccos(np.clip(T_q[:3, 2] @ T[:3, 2], -1, 1)) <= 1e-4 + 1e-12
        restarted += r.restarts > 0
    assert restarted >= 1
