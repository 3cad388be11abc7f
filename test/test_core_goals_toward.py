"""Which pose the kernels go to first for a free rotation (``goal_toward``): the nearest
one where the free rotation is the last joint's, else the given target; and the given
target's restarts after its first attempt, not repeating it."""

import numpy as np
import pytest

pytest.importorskip("numba")

from blind_search_ik.core.goals import build_term  # noqa: E402
from blind_search_ik.core.robots import load_robot  # noqa: E402
from blind_search_ik.core.search import BlindSearchSolver, goal_fast, goal_solve  # noqa: E402
from blind_search_ik.core.search.goal_toward import roll_axis, turns_last_joint  # noqa: E402
from core_helpers import sample_q, untimed  # noqa: E402


@pytest.fixture(scope="module")
def ur5():
    return BlindSearchSolver(load_robot("ur5")[0], untimed(kernel="numba"))


def test_the_roll_axis_is_the_last_joints_through_the_tip():
    """ur5 and panda: the last joint turns the tool about its z axis (their URDFs); the
    paper's leg and the snake end off their last joint's axis."""
    for name in ("ur5", "panda"):
        assert np.allclose(roll_axis(load_robot(name)[0]), [0, 0, 1], atol=1e-9)
    for name in ("paper_leg", "snake12"):
        assert roll_axis(load_robot(name)[0]) is None


@pytest.mark.parametrize("term, turns", [
    (dict(kind="free_axis", axis=[0, 0, 1]), True),
    (dict(kind="free_axis", axis=[0, 0, -1]), True),
    (dict(kind="free_axis", axis=[1, 0, 0]), False),
    (dict(kind="axis_bounds", rotation_bounds=[0, 0, np.inf]), True),
    (dict(kind="axis_bounds", rotation_bounds=[0, 0, 0.3]), True),
    (dict(kind="axis_bounds", rotation_bounds=[np.inf, 0, 0]), False),
    (dict(kind="axis_bounds", rotation_bounds=[0, 0, np.inf], position_bounds=[0.01, 0, 0]),
     False),
    (dict(kind="axis_bounds", rotation_bounds=[0.1, 0, np.inf]), False),
    (dict(kind="free_axis", axis=[0, 0, 1], link="wrist_2_link"), False),
])
def test_which_free_rotations_are_the_last_joints(ur5, term, turns):
    fields = dict(term)
    bound = goal_solve.bind(ur5, build_term(fields.pop("kind"), target=np.eye(4), **fields))
    assert turns_last_joint(ur5, bound.pose_term()) is turns


def _tracking(chain, rng):
    q = sample_q(chain, rng, margin=0.1)
    return q, chain.clamp(q + rng.normal(0.0, 0.02, chain.n))


def test_a_free_rotation_not_the_last_joints_goes_to_the_given_target_first(ur5):
    """Tool x free on the ur5 (its last joint turns z): from a tracking seed, the very
    answer of the pose goal at the given target (its first attempt), no restarts."""
    chain, rng = ur5.chain, np.random.default_rng(21)
    for _ in range(6):
        q, seed = _tracking(chain, rng)
        T = chain.fk(q)
        pose = ur5.solve(build_term("pose", target=T), seed)
        free = ur5.solve(build_term("free_axis", target=T, axis=[1, 0, 0]), seed)
        assert pose.success and pose.restarts == 0
        assert free.success and free.restarts == 0
        assert np.array_equal(free.q, pose.q) and free.iterations == pose.iterations


def test_the_last_joints_free_rotation_goes_to_the_nearest_pose_first(ur5):
    """Tool z free on the ur5: the first attempt is the kernels' solve toward the nearest
    pose at the seed (the seed's last joint kept), not the given target's."""
    chain, rng = ur5.chain, np.random.default_rng(22)
    for _ in range(6):
        q, seed = _tracking(chain, rng)
        term = build_term("free_axis", target=chain.fk(q), axis=[0, 0, 1])
        bound = goal_solve.bind(ur5, term)
        (T_near, _, _), q0, _, _ = goal_fast.nearest(ur5, bound, seed)
        one = BlindSearchSolver(chain, untimed(kernel="numba", restarts=0))
        near = one.solve(T_near, q0)
        free = ur5.solve(term, seed)
        assert near.success and free.success and free.restarts == 0
        assert np.array_equal(free.q, near.q) and free.iterations == near.iterations


def test_the_given_targets_restarts_follow_without_its_seed_attempt_again(ur5):
    """Tool x free, far targets from mid-limits: where neither the given target's first
    attempt nor the nearest pose's meets the goal, the kernels' restarts toward the given
    target give the pose goal's answer, having spent the pose goal's iterations plus the
    nearest pose's attempt (the seed attempt toward the given target is not repeated)."""
    chain, rng = ur5.chain, np.random.default_rng(23)
    one = BlindSearchSolver(chain, untimed(kernel="numba", restarts=0))
    found = 0
    for _ in range(80):
        T = chain.fk(sample_q(chain, rng))
        first = one.solve(T, chain.mid)
        term = build_term("free_axis", target=T, axis=[1, 0, 0])
        bound = goal_solve.bind(ur5, term)
        (T_near, _, _), q0, _, _ = goal_fast.nearest(ur5, bound, chain.mid)
        near = one.solve(T_near, q0)
        met = goal_fast.report(ur5, bound, np.array(near.q), q0)[0]
        if first.success or met:
            continue
        pose = ur5.solve(build_term("pose", target=T), chain.mid)
        free = ur5.solve(term, chain.mid)
        assert pose.success and free.success
        assert np.array_equal(free.q, pose.q)
        assert free.iterations == pose.iterations + near.iterations
        assert free.restarts == 1 + pose.restarts
        found += 1
        if found == 2:
            break
    assert found == 2


def test_with_a_posture_pull_the_given_targets_restarts_are_a_whole_solve(ur5):
    """Tool x free plus a posture pull (the kernels then have no compiled solve): far
    targets from mid-limits are met (origin and tool x checked by FK), some only after
    the given target's and the nearest pose's first attempts missed."""
    chain, rng = ur5.chain, np.random.default_rng(24)
    restarted = 0
    for _ in range(60):
        T = chain.fk(sample_q(chain, rng))
        r = ur5.solve([build_term("free_axis", target=T, axis=[1, 0, 0]),
                       build_term("posture", weight=0.01)], chain.mid)
        assert r.success, r.reason
        T_q = chain.fk(r.q)
        assert np.linalg.norm(T_q[:3, 3] - T[:3, 3]) <= 2e-5
        assert np.arccos(np.clip(T_q[:3, 0] @ T[:3, 0], -1, 1)) <= 1e-4 + 1e-12
        restarted += r.restarts >= 2
        if restarted == 2:
            break
    assert restarted == 2
