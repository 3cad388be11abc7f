"""ReachStudy on the planar 2R arm: exact reached counts, the seeding order, worker-count
independence, resume from a checkpoint, the results file and the summary."""

import os

import numpy as np
import pytest

from blind_search_ik.core.reach import ReachResult, ReachStudy, Targets, study_config, summary

from reach_helpers import planar_2r, ring_poses

RADII = (0.05, 0.15, 0.3, 0.45, 0.55, 0.7)  # the annulus is 0.1 <= r <= 0.5: 3 radii inside
PER_RING = 12


@pytest.fixture(scope="module")
def arm():
    return planar_2r()


def position_study(arm, **kw):
    return ReachStudy(arm, study_config(position_only=True), **kw)


@pytest.fixture(scope="module")
def ring_result(arm):
    return position_study(arm, chunk_size=20).run(Targets(ring_poses(RADII, PER_RING)),
                                                  workers=1)


def test_exactly_the_targets_in_the_annulus_are_reached(ring_result):
    """36 of 72 targets, exactly those at radius 0.15, 0.3 and 0.45, in the given order."""
    inside = np.repeat([r <= 0.5 and r >= 0.1 for r in RADII], PER_RING)
    assert int(ring_result.reached.sum()) == 36
    np.testing.assert_array_equal(ring_result.reached, inside)
    assert np.all(ring_result.score[~inside] == 0) and np.all(ring_result.score[inside] > 0)
    assert np.all(ring_result.rows["fk_position_error"][inside] <= 2e-5)
    assert set(ring_result.reason[inside]) == {"reached"}
    assert all(r.startswith(("out of reach", "not converged")) for r in
               ring_result.reason[~inside])


def test_pose_targets_of_the_2r_arm_reached_only_with_a_reachable_heading(arm):
    """The 2R tip's heading is q1 + q2: of three pose targets at one position, the two
    elbow solutions' headings are reached, a heading 1 rad from the first is not."""
    from blind_search_ik.core.kinematics import rot_z

    q1, q2 = 0.4, 1.1
    mirror = [q1 + 2 * np.arctan2(0.2 * np.sin(q2), 0.3 + 0.2 * np.cos(q2)), -q2]
    T = arm.fk_batch(np.array([[q1, q2], [q1, q2], mirror]))
    np.testing.assert_allclose(T[2, :3, 3], T[0, :3, 3], atol=1e-12)  # one position
    T[1, :3, :3] = T[1, :3, :3] @ rot_z(1.0)[:3, :3]
    result = ReachStudy(arm, study_config(), chunk_size=3, stride=1).run(Targets(T), workers=1)
    np.testing.assert_array_equal(result.reached, [True, False, True])


def test_seeds_come_from_the_nearest_reached_anchor(arm):
    """Round 0 holds every stride-th target of a chunk (seed: none); every round-1 target's
    seed is the reached anchor of its chunk nearest to it (a brute-force search here)."""
    study = position_study(arm, chunk_size=24, stride=6)
    targets = Targets(ring_poses((0.2, 0.3, 0.4), 16))
    result = study.run(targets, workers=1)
    P = targets.points
    for job in study.jobs(targets):
        rows = job.rows
        anchors = rows[::6]
        assert np.all(result.rows["round"][anchors] == 0)
        assert np.all(result.rows["seed_from"][anchors] == -1)
        reached_anchors = anchors[result.reached[anchors]]
        for i in np.setdiff1d(rows, anchors):
            d = [np.linalg.norm(P[i] - P[a]) for a in reached_anchors]
            assert result.rows["round"][i] == 1
            assert result.rows["seed_from"][i] == reached_anchors[int(np.argmin(d))]
    assert result.reached.all()


def test_answers_do_not_depend_on_the_worker_count(arm, ring_result):
    """workers=1 and workers=2: every array equal."""
    two = position_study(arm, chunk_size=20).run(Targets(ring_poses(RADII, PER_RING)),
                                                 workers=2)
    assert_same(ring_result, two)


def assert_same(a: ReachResult, b: ReachResult) -> None:
    np.testing.assert_array_equal(a.q, b.q)
    np.testing.assert_array_equal(a.reached, b.reached)
    np.testing.assert_array_equal(a.score, b.score)
    assert a.scores.keys() == b.scores.keys() and a.rows.keys() == b.rows.keys()
    for k in a.scores:
        np.testing.assert_array_equal(a.scores[k], b.scores[k])
    for k in a.rows:
        np.testing.assert_array_equal(a.rows[k], b.rows[k])


def test_resume_redoes_only_the_missing_chunks(arm, ring_result, tmp_path):
    """A run writes its 4 chunks; with one file deleted a second run solves one chunk and
    loads three (progress: 3 loaded, then 4 of 4), with the same answers. A checkpoint of
    another study (other weights) is not used: all 4 solved again."""
    targets = Targets(ring_poses(RADII, PER_RING))
    study = position_study(arm, chunk_size=20)
    first = study.run(targets, workers=1, checkpoint=str(tmp_path))
    files = sorted(os.listdir(tmp_path))
    assert files == [f"chunk_{i:06d}.npz" for i in range(4)]
    os.remove(tmp_path / files[2])
    calls = []
    again = study.run(targets, workers=1, checkpoint=str(tmp_path),
                      progress=lambda done, total: calls.append((done, total)))
    assert calls == [(4, 4)]
    assert_same(first, again)
    assert_same(first, ring_result)
    other = ReachStudy(arm, study_config(position_only=True), {"joint_margin": 1.0},
                       chunk_size=20)
    calls.clear()
    other.run(targets, workers=1, checkpoint=str(tmp_path),
              progress=lambda done, total: calls.append((done, total)))
    assert calls == [(1, 4), (2, 4), (3, 4), (4, 4)]


def test_results_file_round_trip_and_summary(ring_result, tmp_path):
    """save/load keep every array; the summary gives the reached share and the worst
    regions (the rings' outer boxes: no target reached there)."""
    path = str(tmp_path / "r.npz")
    ring_result.save(path)
    back = ReachResult.load(path)
    assert_same(ring_result, back)
    np.testing.assert_array_equal(back.T_base_target, ring_result.T_base_target)
    assert back.joint_names == ("joint1", "joint2") and back.kind == "pose"
    text = summary(back)
    assert text.splitlines()[0] == "reached 36 of 72 targets (50.0 %)"
    worst = text.splitlines()[text.splitlines().index(
        "worst regions (box centre in the base frame [m], targets, reached, mean score):") + 1]
    assert worst.endswith("  0.0 %  0.000")


def test_bad_study_settings_are_refused(arm):
    with pytest.raises(ValueError, match="chunk_size: expected an integer >= 1"):
        ReachStudy(arm, chunk_size=0)
    with pytest.raises(ValueError, match=r"seed: expected 2 finite joint values for "
                                         r"\['joint1', 'joint2'\]"):
        ReachStudy(arm, seed=[0.0, np.nan])
    with pytest.raises(ValueError, match="workers: expected an integer >= 1"):
        ReachStudy(arm).run(Targets(ring_poses((0.3,), 4)), workers=0)


def test_a_free_axis_target_is_reached_at_the_spin_that_fits():
    """A planar 3R arm, tool axis x (its heading; it cannot roll about it). A target frame
    rolled pi about x leaves the pose error flat in the heading, so the whole-pose solve
    (spin 0) ends at some other heading; the quarter turn (spin 1) is a heading error the
    search removes: reached at spin 1, the tip's x along the target's, on its point. As
    a pose target it is not reached."""
    from blind_search_ik import chain_from_dh
    from blind_search_ik.core.kinematics import make_transform, rot_x

    arm3 = chain_from_dh([{"type": "rotary", "a": a, "alpha": 0.0, "d": 0.0, "theta": 0.0,
                           "lower": -np.pi, "upper": np.pi} for a in (0.3, 0.2, 0.1)])
    q = np.array([[0.4, 1.1, -0.5], [-1.0, 0.7, 0.9], [2.0, -1.3, 0.6]])
    T = arm3.fk_batch(q) @ make_transform(rot_x(np.pi))
    pose = ReachStudy(arm3, study_config(), stride=1).run(Targets(T, "pose"), workers=1)
    free = ReachStudy(arm3, study_config(), stride=1, spins=4, free_axis_goal=False).run(
        Targets(T, "free_axis", (1.0, 0.0, 0.0)), workers=1)
    assert pose.reached.tolist() == [False] * 3
    assert free.reached.tolist() == [True] * 3 and free.rows["spin"].tolist() == [1, 1, 1]
    tip = arm3.fk_batch(free.q)
    assert np.all(np.einsum("ki,ki->k", tip[:, :3, 0], T[:, :3, 0]) > np.cos(1e-4))
    np.testing.assert_allclose(tip[:, :3, 3], T[:, :3, 3], atol=2e-5)


def test_a_free_axis_target_missed_at_spin_0_is_solved_as_a_free_axis_goal():
    """The same three rolled targets with free_axis_goal: each solved as a free_axis goal
    from its spin-0 answer (spin -1), reached, the tip's x along the target's, on its
    point (FK here)."""
    from blind_search_ik import chain_from_dh
    from blind_search_ik.core.kinematics import make_transform, rot_x

    arm3 = chain_from_dh([{"type": "rotary", "a": a, "alpha": 0.0, "d": 0.0, "theta": 0.0,
                           "lower": -np.pi, "upper": np.pi} for a in (0.3, 0.2, 0.1)])
    q = np.array([[0.4, 1.1, -0.5], [-1.0, 0.7, 0.9], [2.0, -1.3, 0.6]])
    T = arm3.fk_batch(q) @ make_transform(rot_x(np.pi))
    study = ReachStudy(arm3, study_config(), stride=1, free_axis_goal=True)
    free = study.run(Targets(T, "free_axis", (1.0, 0.0, 0.0)), workers=1)
    assert free.reached.tolist() == [True] * 3 and free.rows["spin"].tolist() == [-1, -1, -1]
    tip = arm3.fk_batch(free.q)
    assert np.all(np.einsum("ki,ki->k", tip[:, :3, 0], T[:, :3, 0]) > np.cos(1e-4))
    np.testing.assert_allclose(tip[:, :3, 3], T[:, :3, 3], atol=2e-5)
    assert not ReachStudy(arm3).free_axis_goal  # off by default
