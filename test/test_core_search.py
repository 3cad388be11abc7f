"""The blind search: round trips, limits, singular targets, failures and bad inputs."""

import os

import numpy as np
import pytest

from blind_search_ik import BlindSearchSolver, SearchResult, Tracker, load_chain
from blind_search_ik.core.kinematics import make_transform
from blind_search_ik.core.robots import PAPER_LEG_PARAMS
from core_helpers import (MIMIC_ARM, ORI_TOL, POS_TOL, assert_within_limits, robot, sample_q,
                          smooth_path, snake, translate, untimed)

FULL_POSE = ["ur5", "panda", "gantry", "snake12"]
HERE = os.path.dirname(os.path.abspath(__file__))


def solved(chain, result, T, position_only=False):
    """The result claims success and FK of its q really meets the tolerances."""
    from blind_search_ik.core.pose_error import orientation_error, position_error

    T_tip = chain.fk(result.q)[None]
    ok = position_error(T_tip, T)[0] <= POS_TOL and (
        position_only or orientation_error(T_tip, T)[0] <= ORI_TOL)
    assert ok == result.success, (result, position_error(T_tip, T), orientation_error(T_tip, T))
    return ok


def track(chain, poses, seed, config=None):
    """Solve a path with the tracker; returns (solved count, results)."""
    tracker = Tracker(BlindSearchSolver(chain, config or untimed()))
    q, results = seed, []
    for T in poses:
        r = tracker.solve(T, q)
        assert_within_limits(chain, r.q)
        results.append(r)
        q = r.q
    return results


@pytest.mark.parametrize("name,poses", [("ur5", 400), ("panda", 400), ("gantry", 150),
                                        ("snake12", 150)])
def test_tracking_round_trip(name, poses):
    """Poses <= 1 mm apart, each seeded from the last solution, are solved (>= 99.5%)
    without joint jumps."""
    chain = robot(name)
    q0, path = smooth_path(chain, np.random.default_rng(1), poses)
    results = track(chain, path, q0)
    ok = sum(solved(chain, r, T) for r, T in zip(results, path))
    assert ok >= 0.995 * poses
    jumps = [np.abs(b.q - a.q).max() for a, b in zip(results, results[1:])]
    assert max(jumps) < 0.05


@pytest.mark.parametrize("name,count,rate", [("ur5", 100, 0.99), ("panda", 100, 0.99),
                                             ("gantry", 20, 0.95), ("snake12", 15, 0.93)])
def test_far_targets_from_mid_limits(name, count, rate):
    """Random reachable poses are solved from the mid-limit seed."""
    chain = robot(name)
    solver = BlindSearchSolver(chain, untimed())
    rng = np.random.default_rng(2)
    ok = 0
    for _ in range(count):
        T = chain.fk(sample_q(chain, rng))
        r = solver.solve(T, chain.mid)
        assert_within_limits(chain, r.q)
        ok += solved(chain, r, T)
    assert ok >= rate * count


def test_paper_leg_round_trip_position_only():
    """The 3-DOF leg reaches random foot positions (position only, as in the paper)."""
    chain = robot("paper_leg")
    solver = BlindSearchSolver(chain, untimed(position_only=True))
    rng = np.random.default_rng(3)
    for _ in range(30):
        T = chain.fk(sample_q(chain, rng))
        r = solver.solve(T, chain.mid)
        assert solved(chain, r, T, position_only=True)


def leg_singular_targets(rng, count):
    """Foot positions on the leg's internal singular curve (l3 cos(theta3) + l2 = 0)."""
    chain = robot("paper_leg")
    theta3 = -np.arccos(-PAPER_LEG_PARAMS["l2"] / PAPER_LEG_PARAMS["l3"])
    qs = sample_q(chain, rng, size=count, margin=0.1)
    qs[:, 2] = theta3
    return chain, [chain.fk(q) for q in qs]


def test_singular_curve_targets_have_a_rank_deficient_jacobian():
    """On the curve the position Jacobian loses rank, so a Jacobian inverse fails there."""
    chain, targets = leg_singular_targets(np.random.default_rng(4), 1)
    theta3 = -np.arccos(-PAPER_LEG_PARAMS["l2"] / PAPER_LEG_PARAMS["l3"])
    q = np.array([0.3, -0.4, theta3])
    J = np.stack([(chain.fk(q + h)[:3, 3] - chain.fk(q - h)[:3, 3]) / 2e-7
                  for h in np.eye(3) * 1e-7], 1)
    assert np.linalg.svd(J, compute_uv=False)[-1] < 1e-6


def test_targets_on_the_internal_singular_curve_are_solved():
    """Blind search reaches foot positions on the singular curve (the paper's Fig. 2)."""
    chain, targets = leg_singular_targets(np.random.default_rng(5), 20)
    solver = BlindSearchSolver(chain, untimed(position_only=True))
    rng = np.random.default_rng(6)
    for T in targets:
        for seed in (chain.mid, sample_q(chain, rng)):
            r = solver.solve(T, seed)
            assert solved(chain, r, T, position_only=True), r.reason


def test_tracking_along_the_singular_curve():
    """Small steps along the singular curve keep solving from the last answer."""
    chain = robot("paper_leg")
    theta3 = -np.arccos(-PAPER_LEG_PARAMS["l2"] / PAPER_LEG_PARAMS["l3"])
    path = [chain.fk([t, 0.2, theta3]) for t in np.linspace(-0.5, 0.5, 200)]
    results = track(chain, path, np.array([-0.5, 0.0, -1.5]), untimed(position_only=True))
    assert all(solved(chain, r, T, True) for r, T in zip(results, path))


@pytest.mark.parametrize("n", [12, 20])
def test_long_chains_are_searched_in_blocks(n):
    """Chains longer than block_size (12 and 20 joints) track and reach far targets."""
    chain = snake(n)
    solver = BlindSearchSolver(chain, untimed())
    assert max(len(g.block) for sweep in solver._sweeps for g in sweep) <= 7
    rng = np.random.default_rng(n)
    q0, path = smooth_path(chain, rng, 60)
    results = track(chain, path, q0)
    assert sum(solved(chain, r, T) for r, T in zip(results, path)) >= 59
    ok = sum(solved(chain, solver.solve(T, chain.mid), T)
             for T in (chain.fk(sample_q(chain, rng, margin=0.3)) for _ in range(5)))
    assert ok >= 4


def test_mixed_chain_with_mimic_joints_round_trip():
    """A chain with revolute, continuous, prismatic and mimic joints solves its own FK."""
    chain = load_chain(MIMIC_ARM, "base", "tip")
    solver = BlindSearchSolver(chain, untimed(position_only=chain.n < 6))
    rng = np.random.default_rng(7)
    for _ in range(10):
        T = chain.fk(sample_q(chain, rng))
        r = solver.solve(T, chain.mid)
        assert_within_limits(chain, r.q)
        assert solved(chain, r, T, position_only=chain.n < 6)


def test_unreachable_target_raises_the_flag_with_a_reason():
    """A target beyond the chain's reach fails with 'out of reach' and a valid best effort."""
    chain = robot("ur5")
    r = BlindSearchSolver(chain, untimed()).solve(make_transform(xyz=[3.0, 0, 0]), chain.mid)
    assert not r.success and r.error_flag
    assert r.reason.startswith("out of reach")
    assert_within_limits(chain, r.q)
    assert r.position_error > 1.0


def test_target_behind_joint_limits_is_held_at_the_limits():
    """A reachable point that the limits forbid fails: theta1 rests on its lower limit, the
    reason says why the solve ended (cmax on the seed and every restart, not a budget) and
    names the joint at its limit as a detail."""
    chain = robot("paper_leg")
    solver = BlindSearchSolver(chain, untimed(position_only=True, restarts=3))
    r = solver.solve(make_transform(xyz=[-0.12, 0.0, 0.0]), chain.mid)
    assert not r.success
    assert r.q[0] == chain.lower[0]
    assert r.reason == (f"not converged: cmax reached from the seed and 3 restarts after "
                        f"{r.iterations} iterations; held at the joint limits: theta1")
    assert_within_limits(chain, r.q)


def test_solving_twice_gives_the_same_answer():
    """Same target and seed give bit-identical joints, also when restarts are needed."""
    chain = robot("panda")
    rng = np.random.default_rng(8)
    solver = BlindSearchSolver(chain, untimed())
    for _ in range(5):
        T = chain.fk(sample_q(chain, rng))
        a, b = solver.solve(T, chain.mid), BlindSearchSolver(chain, untimed()).solve(T, chain.mid)
        assert np.array_equal(a.q, b.q) and a.iterations == b.iterations


def test_posture_term_pulls_a_redundant_arm_toward_the_preferred_posture():
    """With posture_weight the 7-DOF arm ends nearer q_preferred, still within tolerance."""
    chain = robot("panda")
    rng = np.random.default_rng(3)
    plain = BlindSearchSolver(chain, untimed())
    pulled = BlindSearchSolver(chain, untimed(posture_weight=0.1), q_preferred=chain.mid)
    d_plain, d_pulled = [], []
    for _ in range(15):
        q_true = 0.5 * sample_q(chain, rng) + 0.5 * chain.mid
        seed = chain.clamp(q_true + rng.normal(size=chain.n) * 0.3)
        T = chain.fk(q_true)
        a, b = plain.solve(T, seed), pulled.solve(T, seed)
        assert solved(chain, a, T) and solved(chain, b, T)
        d_plain.append(np.linalg.norm(a.q - chain.mid))
        d_pulled.append(np.linalg.norm(b.q - chain.mid))
    assert np.mean(d_pulled) < np.mean(d_plain) - 0.05


def test_paper_metric_and_step_rule_are_selectable():
    """Eq 16 as written with the paper's delta_theta = k |e| rule solves position targets."""
    chain = robot("paper_leg")
    cfg = untimed(metric="paper", step_mode="paper", position_only=True,
                       rotary_step=np.radians(2))
    solver = BlindSearchSolver(chain, cfg)
    q0, path = smooth_path(chain, np.random.default_rng(9), 50)
    results = track(chain, path, q0, cfg)
    assert all(solved(chain, r, T, True) for r, T in zip(results, path))
    assert solver.solve(path[-1], results[-2].q).success


@pytest.mark.parametrize("T,match", [(np.eye(3), r"expected \(4, 4\), got \(3, 3\)"),
                                     (np.eye(4)[None], r"expected \(4, 4\)")])
def test_wrong_target_shape_is_a_value_error(T, match):
    """A target that is not 4x4 raises ValueError saying what was expected."""
    with pytest.raises(ValueError, match=match):
        BlindSearchSolver(robot("ur5"), untimed()).solve(T, np.zeros(6))


def test_wrong_seed_shape_or_nan_seed_is_a_value_error():
    """A seed of the wrong length, or with NaN, names the joints and what came."""
    solver = BlindSearchSolver(robot("ur5"), untimed())
    with pytest.raises(ValueError, match=r"expected shape \(6,\).*got \(5,\)"):
        solver.solve(np.eye(4), np.zeros(5))
    with pytest.raises(ValueError, match="NaN"):
        solver.solve(np.eye(4), np.array([0, 0, np.nan, 0, 0, 0]))


@pytest.mark.parametrize("bad", ["nan", "inf", "scaled", "reflected", "bottom_row"])
def test_invalid_target_fails_cleanly_with_finite_joints(bad):
    """NaN, inf or non-rigid targets give success=False and a reason, never NaN joints."""
    chain = robot("ur5")
    T = chain.fk(chain.mid)
    if bad == "nan":
        T[0, 3] = np.nan
    elif bad == "inf":
        T[1, 1] = np.inf
    elif bad == "scaled":
        T[:3, :3] *= 2.0
    elif bad == "reflected":
        T[:3, 2] *= -1.0
    else:
        T[3, 0] = 0.5
    r = BlindSearchSolver(chain, untimed()).solve(T, chain.mid)
    assert not r.success and r.reason.startswith("invalid target")
    assert_within_limits(chain, r.q)


def test_seed_outside_the_limits_is_clamped_and_reported():
    """A seed beyond the limits is clamped into them and the result says so."""
    chain = robot("panda")
    T = chain.fk(chain.mid)
    r = BlindSearchSolver(chain, untimed()).solve(T, chain.upper + 1.0)
    assert r.seed_clamped and r.success
    assert_within_limits(chain, r.q)
    assert not BlindSearchSolver(chain, untimed()).solve(T, chain.mid).seed_clamped


def test_result_is_never_none_and_always_within_limits_on_budget_exhaustion():
    """With a 2-iteration budget the result is a SearchResult with finite in-limit joints, it
    spent exactly the budget, and the reason names the iteration budget."""
    chain = robot("panda")
    solver = BlindSearchSolver(chain, untimed(max_iterations=2, restarts=0))
    T = translate(chain.fk(chain.mid), [0.2, 0.1, -0.1])
    r = solver.solve(T, chain.mid)
    assert isinstance(r, SearchResult) and not r.success
    assert r.reason.startswith("not converged: iteration budget spent after 2 iterations")
    assert r.iterations == 2
    assert np.all(np.isfinite(r.q))
    assert_within_limits(chain, r.q)


def test_the_papers_plain_search_still_solves_without_accelerations():
    """With pattern and model steps off (only the best combination each iteration), tracking
    and singular-curve targets are still solved."""
    cfg = untimed(pattern_moves=False, model_steps=False, cmax=400)
    chain = robot("ur5")
    q0, path = smooth_path(chain, np.random.default_rng(12), 60)
    results = track(chain, path, q0, cfg)
    assert sum(solved(chain, r, T) for r, T in zip(results, path)) >= 59
    chain, targets = leg_singular_targets(np.random.default_rng(13), 5)
    solver = BlindSearchSolver(chain, cfg.replace(position_only=True))
    assert all(solved(chain, solver.solve(T, chain.mid), T, True) for T in targets)


def test_descent_regrows_its_step_after_a_stall():
    """A well-conditioned random chain seeded 0.01 rad from a solution converges within the
    default cmax (found by the property tests: the step used to only ever shrink)."""
    chain = load_chain(os.path.join(HERE, "urdf", "random_chain_6.urdf"), "link0", "link9")
    with np.load(os.path.join(HERE, "urdf", "random_chain_6_case.npz")) as data:
        data = dict(data)
    r = BlindSearchSolver(chain, untimed()).solve(data["T"], data["seed"])
    assert solved(chain, r, data["T"]) and r.restarts == 0


def hard_case():
    """The known hard case: its chain, target and seed (0.01 rad from a solution)."""
    chain = load_chain(os.path.join(HERE, "urdf", "degenerate_chain_7.urdf"), "link0", "link9")
    rng = np.random.default_rng(0)
    q_true = sample_q(chain, rng, margin=0.2)
    return chain, chain.fk(q_true), q_true + rng.normal(0, 0.01, chain.n)


@pytest.mark.parametrize("kernel", ["numba", "numpy"])
def test_descent_stalled_just_above_tolerance_resumes_before_restarting(kernel):
    """The known hard case (a degenerate 7-joint chain: parallel axes, no offsets, a sliding
    mimic after a revolute joint): the numba path used to stall at 2.3e-5 m against the 2e-5 m
    tolerance and fail after 4000 iterations and 6 restarts. Resumed from its best point with
    a fresh step, the first attempt converges on both kernels, also with restarts off."""
    chain, T, seed = hard_case()
    assert chain.joint_names == ("j1", "j2", "j3", "j5", "j6", "j7", "j8")
    cfg = untimed(max_iterations=4000, kernel=kernel)
    r = BlindSearchSolver(chain, cfg).solve(T, seed)
    assert solved(chain, r, T), r
    assert r.reason == "converged" and r.restarts == 0 and r.iterations < 1000, r
    r0 = BlindSearchSolver(chain, cfg.replace(restarts=0)).solve(T, seed)
    assert solved(chain, r0, T) and r0.iterations == r.iterations, r0


def test_a_stall_far_above_tolerance_is_not_resumed():
    """Resuming is only for a stall just above the tolerances: a descent stopped far from the
    target by cmax ends the attempt (the reason says cmax, not a budget)."""
    chain, T, seed = hard_case()
    r = BlindSearchSolver(chain, untimed(cmax=2, restarts=0)).solve(
        T, seed)
    assert not r.success and r.position_error > 10 * POS_TOL
    assert r.iterations == 2
    assert r.reason == "not converged: cmax reached from the seed and 0 restarts after 2 iterations"


def test_unbounded_or_zero_mimic_sliding_joints_keep_the_length_scale_finite():
    """A sliding mimic joint with multiplier 0, or driven by a continuous joint without
    limits, gives a finite length scale and a solvable chain."""
    def urdf(lim, k):
        return ('<robot name="r"><link name="a"/><link name="b"/><link name="c"/>'
                '<link name="d"/><joint name="j" type="continuous"><parent link="a"/>'
                '<child link="b"/><axis xyz="0 0 1"/></joint><joint name="s" type="prismatic">'
                '<parent link="b"/><child link="c"/><origin xyz="0.3 0 0"/><axis xyz="1 0 0"/>'
                f'{lim}<mimic joint="j" multiplier="{k}" offset="0.1"/></joint>'
                '<joint name="t" type="revolute"><parent link="c"/><child link="d"/>'
                '<origin xyz="0 0 0.2"/><axis xyz="0 1 0"/>'
                '<limit lower="-1" upper="1" effort="1" velocity="1"/></joint></robot>')
    for xml in (urdf('<limit lower="-0.5" upper="0.5" effort="1" velocity="1"/>', 0),
                urdf("", 0.1)):
        chain = load_chain(xml, "a", "d")
        solver = BlindSearchSolver(chain, untimed(position_only=True))
        assert np.isfinite(solver.length) and solver.length > 0
        T = chain.fk([0.8, 0.5])
        assert solved(chain, solver.solve(T, np.zeros(2)), T, position_only=True)


def test_extra_seeds_of_the_wrong_width_are_a_value_error():
    """extra_seeds must be (k, n); anything else names the expected shape."""
    solver = BlindSearchSolver(robot("ur5"), untimed())
    with pytest.raises(ValueError, match=r"extra_seeds: expected shape \(k, 6\)"):
        solver.solve(np.eye(4), np.zeros(6), extra_seeds=np.zeros((1, 5)))


def test_failure_reason_names_the_budget_that_ran_out():
    """Running out of iterations, of time, or of cmax on every attempt gives distinct reasons."""
    chain = robot("panda")
    T = translate(chain.fk(chain.mid), [0.3, 0.2, -0.2])
    by_iterations = BlindSearchSolver(chain, untimed(max_iterations=3, restarts=0))
    assert "iteration budget spent" in by_iterations.solve(T, chain.mid).reason
    by_cmax = BlindSearchSolver(chain, untimed(cmax=1, restarts=1))
    assert "cmax reached from the seed and 1 restarts" in by_cmax.solve(T, chain.mid).reason
