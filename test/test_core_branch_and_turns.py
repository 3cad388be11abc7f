"""Answers stay near their seed: continuous joints within pi, redundant arms on their branch.

Both chains are built here as inline URDF: a PR2-like arm whose forearm and
wrist rolls are continuous, and a 7-joint arm whose joints 1 and 3 are
collinear when joint 2 is at zero (limits +-2 pi, so a whole turn is allowed).
Every solve is bounded by iterations (the timeout is an hour).
"""

import numpy as np
import pytest

from blind_search_ik import BlindSearchSolver, SearchConfig, Tracker, load_chain
from blind_search_ik.app.motion import ServoRun
from blind_search_ik.core.pose_error import orientation_error
from blind_search_ik.core.search import far as far_module
from blind_search_ik.core.search import solver as solver_module
from blind_search_ik.core.search.tracker import EXTRAPOLATION
from core_helpers import ORI_TOL, POS_TOL, assert_within_limits, sample_q

TWO_PI = 2 * np.pi


def _urdf(joints, tip_xyz):
    """A serial chain base -> l1 -> ... -> tip; ``joints`` are (xyz, axis, lower, upper)
    with None limits for a continuous joint."""
    links = ["base"] + [f"l{i + 1}" for i in range(len(joints))]
    body = "".join(f'<link name="{name}"/>' for name in links + ["tip"])
    for i, (xyz, axis, lo, hi) in enumerate(joints):
        kind = "continuous" if lo is None else "revolute"
        limit = "" if lo is None else f'<limit lower="{lo}" upper="{hi}" effort="1" velocity="2"/>'
        body += (f'<joint name="j{i + 1}" type="{kind}"><parent link="{links[i]}"/>'
                 f'<child link="{links[i + 1]}"/><origin xyz="{xyz}" rpy="0 0 0"/>'
                 f'<axis xyz="{axis}"/>{limit}</joint>')
    body += (f'<joint name="tool" type="fixed"><parent link="{links[-1]}"/><child link="tip"/>'
             f'<origin xyz="{tip_xyz}" rpy="0 0 0"/></joint>')
    return f'<robot name="arm">{body}</robot>'


# PR2-like: pan, lift, upper-arm roll, elbow, forearm roll (continuous), wrist flex,
# wrist roll (continuous).
PR2_LIKE = _urdf([("0 0 0", "0 0 1", -2.13, 0.56), ("0.1 0 0", "0 1 0", -0.35, 1.29),
                  ("0 0 0", "1 0 0", -3.75, 0.65), ("0.4 0 0", "0 1 0", -2.12, -0.15),
                  ("0 0 0", "1 0 0", None, None), ("0.321 0 0", "0 1 0", -2.0, -0.1),
                  ("0 0 0", "1 0 0", None, None)], "0.18 0 0")
# z, y, z, y, z, y, z axes stacked along z: joints 1 and 3 are collinear at q2 = 0.
COLLINEAR = _urdf([("0 0 0.1", "0 0 1", -TWO_PI, TWO_PI), ("0 0 0.3", "0 1 0", -TWO_PI, TWO_PI),
                   ("0 0 0.2", "0 0 1", -TWO_PI, TWO_PI), ("0 0 0.2", "0 1 0", -TWO_PI, TWO_PI),
                   ("0 0 0.2", "0 0 1", -TWO_PI, TWO_PI), ("0 0 0.2", "0 1 0", -TWO_PI, TWO_PI),
                   ("0 0 0.1", "0 0 1", -TWO_PI, TWO_PI)], "0.05 0 0.1")
CONFIG = SearchConfig(timeout=3600.0)


def pr2_like():
    return load_chain(PR2_LIKE, "base", "tip")


def collinear_arm():
    return load_chain(COLLINEAR, "base", "tip")


def assert_solved(chain, result, T):
    assert result.success, result.reason
    assert result.position_error <= POS_TOL and result.orientation_error <= ORI_TOL
    T_q = chain.fk(result.q)
    assert np.linalg.norm(T_q[:3, 3] - T[:3, 3]) <= POS_TOL
    assert orientation_error(T_q[None], T)[0] <= ORI_TOL
    assert_within_limits(chain, result.q)


def test_the_pr2_like_arm_has_exactly_two_continuous_joints():
    chain = pr2_like()
    assert list(np.flatnonzero(far_module.continuous_joints(chain))) == [4, 6]
    assert list(np.flatnonzero(~np.isfinite(chain.lower))) == [4, 6]


@pytest.mark.parametrize("kernel", ["numba", "numpy"])
def test_far_targets_keep_continuous_joints_within_pi_of_the_seed(kernel):
    """30 far targets from mid-limits (numba) / 8 (numpy): all solved, every continuous joint
    within pi of its seed (before the fix, 34 of 200 such answers turned more than pi)."""
    chain = pr2_like()
    solver = BlindSearchSolver(chain, CONFIG.replace(kernel=kernel))
    rng = np.random.default_rng(0)
    for _ in range(30 if kernel == "numba" else 8):
        T = chain.fk(sample_q(chain, rng))
        result = solver.solve(T, chain.mid)
        assert_solved(chain, result, T)
        assert np.all(np.abs(result.q - chain.mid)[[4, 6]] <= np.pi), result.q


def test_continuous_joints_end_nearest_a_seed_many_turns_away():
    """A seed at +-20 rad on the continuous joints: the answer stays within pi of it there."""
    chain = pr2_like()
    solver = BlindSearchSolver(chain, CONFIG)
    rng = np.random.default_rng(3)
    for sign in (1.0, -1.0):
        seed = chain.mid.copy()
        seed[[4, 6]] = sign * 20.0
        T = chain.fk(sample_q(chain, rng))
        result = solver.solve(T, seed)
        assert_solved(chain, result, T)
        assert np.all(np.abs(result.q - seed)[[4, 6]] <= np.pi), result.q


def test_nearest_turn_moves_only_continuous_joints_by_whole_turns():
    chain = pr2_like()
    solver = BlindSearchSolver(chain, CONFIG)
    seed = np.array([0.1, 0.2, -0.3, -1.0, 5.0, -1.0, -7.0])
    q = np.array([0.2, 0.3, -0.4, -1.1, 5.0 + 3 * TWO_PI + 0.5, -1.2, -7.0 - 5 * TWO_PI - 3.0])
    out = solver._nearest_turn(q, seed)
    np.testing.assert_array_equal(out[[0, 1, 2, 3, 5]], q[[0, 1, 2, 3, 5]])
    np.testing.assert_allclose(out[[4, 6]], [5.5, -10.0], rtol=0, atol=1e-12)
    np.testing.assert_allclose(chain.fk(out), chain.fk(q), rtol=0, atol=1e-12)


def test_pattern_extrapolations_are_capped_per_joint():
    """A history of long moves: every extrapolation ends within PATTERN_CAP steps of q_try."""
    chain = pr2_like()
    solver = BlindSearchSolver(chain, CONFIG)
    delta = np.array([0.0, 0.0, 0.0, 0.0, 0.5, 0.0, -0.5])  # along the continuous joints
    history = [chain.mid + i * delta for i in range(9)]
    q_try = history[-1] + delta
    step = np.full(7, 1e-3)
    cand = solver._pattern_moves(q_try, history, step)
    np.testing.assert_array_equal(cand[0], q_try)
    ext = cand[1:] - q_try
    assert np.abs(ext[:, [4, 6]]).max() == pytest.approx(solver_module.PATTERN_CAP * 1e-3,
                                                         rel=1e-12)
    assert np.all(np.abs(ext) <= solver_module.PATTERN_CAP * 1e-3 * (1 + 1e-12))


def test_tracking_a_path_keeps_continuous_joints_near_the_previous_answer():
    """Tracker and stateless solves along a 1 mm path that turns the wrist roll past pi."""
    chain = pr2_like()
    solver = BlindSearchSolver(chain, CONFIG)
    q = chain.mid.copy()
    path = []
    for i in range(40):  # wrist and forearm roll 0.12 rad per pose: 4.8 rad in all
        q = q + np.array([2e-4, -1e-4, 3e-4, 1e-4, 0.04, -1e-4, 0.12])
        path.append(q.copy())
    tracker, prev_t, prev_s = Tracker(solver), chain.mid, chain.mid
    for q_true in path:
        T = chain.fk(q_true)
        r_t, r_s = tracker.solve(T, prev_t), solver.solve(T, prev_s)
        for r, prev in ((r_t, prev_t), (r_s, prev_s)):
            assert_solved(chain, r, T)
            assert np.all(np.abs(r.q - prev)[[4, 6]] <= np.pi)
            assert np.abs(r.q - prev).max() <= 0.2  # it follows the path, no turn skipped
        prev_t, prev_s = r_t.q, r_s.q
    for prev in (prev_t, prev_s):  # the roll went on to about 4.8 rad, not wrapped back
        assert abs(prev[6] - path[-1][6]) <= 0.5


def collinear_paths(seeds=(101, 113, 116)):
    """Paths through the collinear region (q2 starts within 0.05 rad of zero), each pose
    up to 1 mm and 0.5 deg from the last."""
    chain = collinear_arm()
    for seed in seeds:
        rng = np.random.default_rng(seed)
        q = rng.uniform(-1, 1, 7)
        q[1] = rng.uniform(-0.05, 0.05)
        d = rng.normal(size=7)
        d *= 1e-3 / np.linalg.norm(d)
        qs = [q]
        for _ in range(60):
            move = d + rng.normal(size=7) * 2e-4
            while not _within_1mm(chain, q, q + move):
                move *= 0.9
            q = q + move
            qs.append(q)
        yield chain, qs


def _within_1mm(chain, q_a, q_b):
    T_a, T_b = chain.fk(q_a), chain.fk(q_b)
    return (np.linalg.norm(T_a[:3, 3] - T_b[:3, 3]) <= 1e-3
            and orientation_error(T_a[None], T_b)[0] <= np.radians(0.5))


@pytest.mark.parametrize("stateless", [True, False])
def test_a_redundant_arm_with_collinear_axes_keeps_its_branch(stateless):
    """Each pose within 1 mm and 0.5 deg of the last answer: no joint moves more than
    0.05 rad, and no restart (before the fix, on the first path: 7.8 rad stateless, a
    restart onto another branch, and 0.33 rad with Tracker, a drift along q1 = -q3)."""
    worst = 0.0
    for chain, qs in collinear_paths():
        solver = BlindSearchSolver(chain, CONFIG)
        tracker, prev = Tracker(solver), qs[0]
        for q_prev_true, q_true in zip(qs[:-1], qs[1:]):
            T, T_prev = chain.fk(q_true), chain.fk(q_prev_true)
            assert np.linalg.norm(T[:3, 3] - T_prev[:3, 3]) <= 1e-3
            assert orientation_error(T[None], T_prev)[0] <= np.radians(0.5)
            r = solver.solve(T, prev) if stateless else tracker.solve(T, prev)
            assert_solved(chain, r, T)
            assert r.restarts == 0
            worst = max(worst, np.abs(r.q - prev).max())
            prev = r.q
    assert worst <= 0.05


def test_tracker_lets_a_drift_along_the_self_motion_die_out():
    """A history carrying a pure self-motion (q1 +0.02, q3 -0.02 at q2 = 0, collinear)
    adds at most 10 times that drift in all, and the drift has stopped 100 poses later
    (an undamped extrapolation repeats it at every pose: 2.02 rad after 100 poses)."""
    chain = collinear_arm()
    tracker = Tracker(BlindSearchSolver(chain, CONFIG))
    q_true, step = np.array([0.3, 0.0, -0.2, 0.6, 0.4, -0.5, 0.2]), np.zeros(7)
    step[3] = 1e-3  # the pose moves: joint 4 alone, along a straight joint-space line
    null = np.zeros(7)
    null[[0, 2]] = 0.02, -0.02
    tracker.solve(chain.fk(q_true), q_true)
    q_true = q_true + step
    T = chain.fk(q_true)
    assert_solved(chain, tracker.solve(T, q_true + null), T)  # the drift enters the history
    q_prev = q_true + null
    for _ in range(100):
        q_true = q_true + step
        T = chain.fk(q_true)
        r = tracker.solve(T)
        assert_solved(chain, r, T)
        last_change, q_prev = np.abs(r.q - q_prev), r.q
    assert abs(r.q[0] - q_true[0]) <= 0.02 / (1 - EXTRAPOLATION) + 1e-3
    assert last_change[[0, 2]].max() <= 1e-4


@pytest.mark.parametrize("share", [1.0, -0.1, float("nan")])
def test_tracker_refuses_an_extrapolation_outside_zero_to_one(share):
    """An extrapolation share of 1 (the drift never dies out), a negative one or NaN
    is refused, saying what is accepted."""
    chain = collinear_arm()
    with pytest.raises(ValueError, match=r"expected a share in \[0, 1\)"):
        Tracker(BlindSearchSolver(chain, CONFIG), share)


def test_a_servo_run_on_the_collinear_arm_keeps_its_branch():
    """Servo mode's waypoint solves (ServoRun with Tracker, no velocity cap, waypoints 1 mm
    and 0.5 deg apart) from q2 = 0.01, near the collinear configuration, to a pose about
    0.1 m away: the run ends on the target, no setpoint moves a joint more than 0.05 rad
    from the last, and no waypoint solve restarts."""
    chain = collinear_arm()
    tracker = Tracker(BlindSearchSolver(chain, CONFIG))
    q0 = np.array([0.3, 0.01, -0.2, 0.6, 0.4, -0.5, 0.2])
    T_goal = chain.fk(q0 + np.array([0.15, 0.1, 0.1, -0.1, 0.1, 0.1, -0.1]))
    run = ServoRun(chain, tracker.solve, T_goal, q0, 1e-3, np.radians(0.5), None, 1e-5, False)
    assert run.pieces >= 100
    q_prev, steps = q0, 0
    while True:
        step = run.step()
        steps += 1
        assert not step.failed, step.reason
        if step.q is not None:
            assert np.abs(step.q - q_prev).max() <= 0.05
            q_prev = step.q
        if step.done or steps > 10 * run.pieces:
            break
    assert step.done
    assert_solved(chain, run.solves[-1], T_goal)
    assert len(run.solves) == run.pieces and all(r.restarts == 0 for r in run.solves)


@pytest.mark.parametrize("kernel", ["numba", "numpy"])
def test_the_first_extra_seed_that_meets_the_target_is_the_answer(kernel):
    """A seed that misses, then extra seeds that miss, meet only a turn away on a continuous
    joint, and meet: the answer is the last one as it is, with 0 iterations, from the
    compiled solve (numba) and the Python reference (numpy) alike; with none that meets,
    the solve searches from the best of them."""
    chain = pr2_like()
    solver = BlindSearchSolver(chain, SearchConfig(kernel=kernel, timeout=3600.0))
    q = sample_q(chain, np.random.default_rng(4), margin=0.2)
    T = chain.fk(q)
    seed = chain.clamp(q + 0.3)
    turned = q.copy()
    turned[4] += TWO_PI  # the forearm roll: the same pose, 2 pi - 0.3 from the seed
    near = q + 1e-9 * np.arange(chain.n)
    r = solver.solve(T, seed, np.stack([q + 0.2, turned, near]))
    assert (r.success, r.iterations) == (True, 0), r
    np.testing.assert_array_equal(r.q, near)
    r = solver.solve(T, seed, np.stack([q + 0.2, turned - 0.2]))
    assert r.success and r.iterations >= 1, r
    assert abs(r.q[4] - seed[4]) <= np.pi
    assert_solved(chain, r, T)
