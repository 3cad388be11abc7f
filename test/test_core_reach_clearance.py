"""The reach ``clearance`` evaluator against closed-form distances: the probe's sphere
(radius 0.05, centred on q) to the fixed pillar sphere (radius 0.1 at (-0.5, 0, 0)), a
sphere obstacle and an axis-aligned box obstacle; a study whose answer is in collision
scores 0; the obstacles follow the base in a placement."""

import numpy as np
import pytest

from blind_search_ik.core import kinematics as kin
from blind_search_ik.core.reach import ReachStudy, Targets, clearance_spec, study_config
from blind_search_ik.core.reach.evaluators import Clearance, Context, evaluate, make_evaluators
from blind_search_ik.core.urdf import load_chain

from collision_helpers import PROBE

PROBE_R, PILLAR_R, PILLAR = 0.05, 0.1, np.array([-0.5, 0.0, 0.0])
BALL_R, BALL = 0.2, np.array([0.6, 0.0, 0.0])
BOX_C, BOX_H = np.array([0.0, 0.7, 0.0]), np.array([0.2, 0.1, 0.3])  # centre, half sizes
SCENE = {"ball": {"type": "sphere", "radius": BALL_R, "xyz": BALL.tolist()},
         "crate": {"type": "box", "size": (2 * BOX_H).tolist(), "xyz": BOX_C.tolist()}}


def closed_form(q, ball=BALL, box=BOX_C):
    """The probe's smallest distance [m] to the pillar, the ball and the box (outside it)."""
    pillar = np.linalg.norm(q - PILLAR, axis=1) - PROBE_R - PILLAR_R
    sphere = np.linalg.norm(q - ball, axis=1) - PROBE_R - BALL_R
    crate = np.linalg.norm(np.maximum(np.abs(q - box) - BOX_H, 0.0), axis=1) - PROBE_R
    return np.minimum(np.minimum(pillar, sphere), crate)


@pytest.fixture(scope="module")
def probe():
    return load_chain(PROBE, "base", "probe")


def test_clearance_equals_the_closed_form_distances(probe):
    """60 probe positions outside every solid: the exact distance to 1e-6 m; the score
    (raw - margin) / span clipped to [0, 1]."""
    spec = clearance_spec(probe, PROBE, SCENE, margin=0.01, span=0.1)
    rng = np.random.default_rng(3)
    q = rng.uniform([-0.3, -0.4, -0.4], [0.3, 0.5, 0.4], (200, 3))
    q = q[closed_form(q) > 0.0][:60]
    assert len(q) == 60
    e = Clearance(spec)
    raw = e.raw(Context(probe, None, q, probe.fk_batch(q), 1e-3, np.inf))
    np.testing.assert_allclose(raw, closed_form(q), atol=1e-6)
    np.testing.assert_allclose(e.score(raw), np.clip((closed_form(q) - 0.01) / 0.1, 0, 1),
                               atol=1e-5)


def test_penetration_is_negative_and_scores_zero(probe):
    """The probe 0.1 m from the ball's centre: signed distance 0.1 - 0.25 = -0.15 m; its
    clearance score and combined score are 0, the free one's are not."""
    spec = clearance_spec(probe, PROBE, SCENE)
    q = np.array([[0.5, 0.0, 0.0], [0.0, 0.0, 0.0]])
    T = np.tile(np.eye(4), (2, 1, 1))
    T[:, :3, 3] = q
    weights = {"joint_margin": 1.0, "clearance": 1.0}
    ctx = Context(probe, Targets(T, "pose", [0, 0, 1]), q, probe.fk_batch(q), 1e-3, np.inf)
    out = evaluate(ctx, make_evaluators(weights, spec), weights)
    np.testing.assert_allclose(out["clearance"], [-0.15, 0.35], atol=1e-6)
    np.testing.assert_allclose(out["clearance_score"], [0.0, 1.0])
    assert out["score"][0] == 0.0 and out["score"][1] > 0.5


def test_study_scores_an_answer_in_collision_zero(probe):
    """Position targets are reached at q = target; the one inside the ball is reached but
    scores 0; the others' clearance is the closed form and their score the weighted mean."""
    spec = clearance_spec(probe, PROBE, SCENE, margin=0.0, span=0.1)
    p = np.array([[0.0, 0.0, 0.0], [0.3, 0.0, 0.0], [0.55, 0.05, 0.0], [-0.3, 0.0, 0.1],
                  [0.1, 0.4, 0.0]])
    T = np.tile(np.eye(4), (len(p), 1, 1))
    T[:, :3, 3] = p
    study = ReachStudy(probe, study_config(position_only=True), {"joint_margin": 0.0},
                       clearance=spec, chunk_size=2)
    assert study.weights == {"joint_margin": 0.0, "clearance": 1.0}
    r = study.run(Targets(T, "pose", [0, 0, 1]), workers=1)
    assert r.reached.tolist() == [True] * 5
    expected = closed_form(r.q)
    expected[2] = np.linalg.norm(r.q[2] - BALL) - PROBE_R - BALL_R  # inside the ball
    np.testing.assert_allclose(r.scores["clearance"], expected, atol=1e-6)
    assert expected[2] < 0 and r.score[2] == 0.0
    np.testing.assert_allclose(r.score, np.clip(expected / 0.1, 0, 1), atol=1e-5)


def test_moved_obstacles_follow_the_base(probe):
    """With the base at (x 0.2, yaw pi/2) the ball is at inv(T) @ its nominal centre."""
    spec = clearance_spec(probe, PROBE, SCENE)
    T = kin.make_transform(kin.rot_z(np.pi / 2), [0.2, 0.0, 0.0])
    inv = np.linalg.inv(T)
    q = np.array([[0.0, 0.0, 0.0], [0.1, -0.2, 0.1]])
    study = ReachStudy(probe, clearance=spec).placed(T)
    raw = Clearance(study.clearance).raw(Context(probe, None, q, probe.fk_batch(q), 1e-3,
                                                 np.inf))
    ball, box = (inv @ np.append(BALL, 1))[:3], (inv @ np.append(BOX_C, 1))[:3]
    pillar = np.linalg.norm(q - PILLAR, axis=1) - PROBE_R - PILLAR_R
    sphere = np.linalg.norm(q - ball, axis=1) - PROBE_R - BALL_R
    R = inv[:3, :3]  # the box turned by -pi/2 about z: its half sizes swap x and y
    crate = np.linalg.norm(np.maximum(np.abs(q - box) - np.abs(R) @ BOX_H, 0), axis=1) - PROBE_R
    np.testing.assert_allclose(raw, np.minimum(np.minimum(pillar, sphere), crate), atol=1e-6)


def test_clearance_errors_name_the_field(probe):
    with pytest.raises(ValueError, match="needs a ClearanceSpec"):
        ReachStudy(probe, weights={"clearance": 1.0})
    with pytest.raises(ValueError, match="no link that the chain"):
        bare = _urdf_without_geometry()
        clearance_spec(load_chain(bare, "base", "tip"), bare)
    with pytest.raises(ValueError, match="clearance margin: expected a finite number >= 0"):
        clearance_spec(probe, PROBE, margin=-0.1)
    with pytest.raises(ValueError, match="clearance span: expected a finite number > 0"):
        clearance_spec(probe, PROBE, span=0.0)
    with pytest.raises(ValueError, match="obstacle 'ball' field 'type'"):
        clearance_spec(probe, PROBE, {"ball": {"type": "cone"}})


def _urdf_without_geometry() -> str:
    from blind_search_ik import dh_to_urdf

    return dh_to_urdf([{"type": "rotary", "a": 0.3, "alpha": 0.0, "d": 0.0, "theta": 0.0,
                        "lower": -1.0, "upper": 1.0}], "bare")


def test_a_pickled_chunk_scores_the_same_and_checkpoints_name_the_spec(probe, tmp_path):
    """A chunk job travels pickled (as to a Dask worker) and scores the same; a checkpoint
    of the study without clearance is not reused by the study with it."""
    import pickle

    from blind_search_ik.core.reach.chunks import solve_chunk

    spec = clearance_spec(probe, PROBE, SCENE)
    T = np.tile(np.eye(4), (3, 1, 1))
    T[:, :3, 3] = [[0.0, 0.0, 0.0], [0.3, 0.0, 0.0], [0.5, 0.0, 0.0]]
    targets = Targets(T, "pose", [0, 0, 1])
    study = ReachStudy(probe, study_config(position_only=True), clearance=spec)
    job = study.jobs(targets)[0]
    here, there = solve_chunk(job), solve_chunk(pickle.loads(pickle.dumps(job)))
    np.testing.assert_array_equal(here["clearance"], there["clearance"])
    np.testing.assert_array_equal(here["score"], there["score"])
    plain = ReachStudy(probe, study_config(position_only=True))
    plain.run(targets, workers=1, checkpoint=str(tmp_path))
    r = study.run(targets, workers=1, checkpoint=str(tmp_path))
    np.testing.assert_allclose(r.scores["clearance"], closed_form(r.q), atol=1e-6)
