"""Reach evaluators against independent computations: the planar 2R arm's closed-form
Jacobian and manipulability, the joint-limit margin by a plain loop, the FK check."""

import numpy as np
import pytest

from blind_search_ik.core import kinematics as kin
from blind_search_ik.core.reach import Targets
from blind_search_ik.core.reach.evaluators import (Context, JointMargin, Manipulability,
                                                   Reached, evaluate, jacobian,
                                                   make_evaluators, manipulability)

from core_helpers import robot
from reach_helpers import L1, L2, planar_2r


def closed_form_jacobian(q1, q2):
    """The 2R arm's 6 x 2 geometric Jacobian: z x (tip - joint origin) over z."""
    s1, c1, s12, c12 = np.sin(q1), np.cos(q1), np.sin(q1 + q2), np.cos(q1 + q2)
    a = [-L1 * s1 - L2 * s12, L1 * c1 + L2 * c12, 0, 0, 0, 1]
    b = [-L2 * s12, L2 * c12, 0, 0, 0, 1]
    return np.array([a, b]).T


def test_jacobian_and_manipulability_of_the_planar_2r_arm():
    """Central differences equal the closed-form Jacobian to 1e-8; the position-row measure
    is L1 L2 |sin q2|; the full one sqrt(det(J^T J)) of the closed form."""
    arm = planar_2r()
    q = np.random.default_rng(0).uniform(-np.pi, np.pi, (40, 2))
    J = jacobian(arm, q)
    ref = np.array([closed_form_jacobian(*row) for row in q])
    np.testing.assert_allclose(J, ref, atol=1e-8)
    np.testing.assert_allclose(manipulability(arm, q, "position"),
                               L1 * L2 * np.abs(np.sin(q[:, 1])), atol=1e-8)
    full = [np.sqrt(np.linalg.det(j.T @ j)) for j in ref]
    np.testing.assert_allclose(manipulability(arm, q, "full"), full, atol=1e-8)


def test_manipulability_score_is_over_the_chains_own_maximum():
    """The 2R arm's largest position-row measure is L1 L2 (at q2 = +-pi/2): the seeded
    reference comes within 0.1 % of it, and the score is raw / reference, at most 1."""
    arm = planar_2r()
    e = Manipulability("position")
    q = np.array([[0.3, np.pi / 2], [0.0, 0.5], [1.0, 0.0]])
    ctx = Context(arm, None, q, arm.fk_batch(q), 1e-3, np.inf)
    raw = e.raw(ctx)
    assert L1 * L2 * 0.999 <= e.reference <= L1 * L2
    np.testing.assert_allclose(e.score(raw), [1.0, np.sin(0.5) * L1 * L2 / e.reference, 0.0],
                               atol=1e-8)


@pytest.mark.parametrize("name", ["ur5", "panda", "gantry"])
def test_joint_margin_by_a_plain_loop(name):
    """min over joints of min(q - lo, hi - q) / ((hi - lo) / 2), clipped to [0, 1]."""
    chain = robot(name)
    lo, hi = chain.finite_box()
    q = np.random.default_rng(1).uniform(lo, hi, (30, chain.n))
    q[0] = chain.mid
    ctx = Context(chain, None, q, chain.fk_batch(q), 1e-3, 1e-3)
    expected = []
    for row in q:
        margins = [min(v - a, b - v) / ((b - a) / 2) for v, a, b in
                   zip(row, chain.lower, chain.upper) if np.isfinite(a) and np.isfinite(b)]
        expected.append(min(1.0, max(0.0, min(margins))) if margins else 1.0)
    np.testing.assert_allclose(JointMargin().raw(ctx), expected, atol=1e-12)


def test_reached_is_the_fk_check_of_pose_and_free_axis_targets():
    """Targets 0.5 and 2 mm off a tip (tolerance 1 mm): reached, not reached. A free_axis
    target turned 1 rad about the tool axis is reached, the pose target is not; a tilt
    of 0.01 rad (tolerance 0.005) is not reached either way."""
    arm = robot("ur5")
    q = np.tile(np.array([0.0, -1.57, 1.57, -1.57, -1.57, 0.0]), (5, 1))
    tip = arm.fk_batch(q)
    offsets = [kin.make_transform(xyz=[5e-4, 0, 0]), kin.make_transform(xyz=[2e-3, 0, 0]),
               np.eye(4), np.eye(4), np.eye(4)]
    turn = [np.eye(4), np.eye(4), kin.make_transform(kin.rot_z(1.0)[:3, :3]),
            kin.make_transform(kin.rot_x(0.01)[:3, :3]), np.eye(4)]
    T = np.array([o @ t @ r for o, t, r in zip(offsets, tip, turn)])
    got = {}
    for kind in ("pose", "free_axis"):
        ctx = Context(arm, Targets(T, kind), q, tip, 1e-3, 5e-3)
        got[kind] = Reached().raw(ctx).tolist()
    assert got == {"pose": [1.0, 0.0, 0.0, 0.0, 1.0], "free_axis": [1.0, 0.0, 1.0, 0.0, 1.0]}


def test_combined_score_is_the_weighted_mean_of_the_reached_targets_scores():
    """score = reached * (2 manipulability_score + joint_margin) / 3."""
    arm = planar_2r(-2.0, 2.0)
    q = np.array([[0.0, 1.0], [0.5, -1.5], [1.9, 0.2]])
    tip = arm.fk_batch(q)
    T = tip.copy()
    T[2, 0, 3] += 0.1  # the third is not reached
    ctx = Context(arm, Targets(T), q, tip, 1e-4, np.inf)
    weights = {"manipulability": 2.0, "joint_margin": 1.0}
    out = evaluate(ctx, make_evaluators(weights), weights)
    m, j = out["manipulability_score"], out["joint_margin"]
    np.testing.assert_array_equal(out["reached"], [1.0, 1.0, 0.0])
    np.testing.assert_allclose(out["score"], np.array([1, 1, 0]) * (2 * m + j) / 3, atol=1e-12)
    np.testing.assert_allclose(j, [0.5, 0.25, 0.05], atol=1e-12)  # (2 - 1.9) / 2
    only = evaluate(ctx, make_evaluators({}), {})
    np.testing.assert_array_equal(only["score"], [1.0, 1.0, 0.0])


def test_unknown_evaluator_and_bad_weight_are_refused():
    with pytest.raises(ValueError, match="unknown evaluator 'speed'; known: reached, "
                                         "manipulability, joint_margin, clearance"):
        make_evaluators({"speed": 1.0})
    with pytest.raises(ValueError, match=r"weights\['clearance'\]: needs a ClearanceSpec"):
        make_evaluators({"clearance": 1.0})
    with pytest.raises(ValueError, match=r"weights\['joint_margin'\]"):
        make_evaluators({"joint_margin": -1.0})
