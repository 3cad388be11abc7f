"""Every goal term's error against an independent reference: yourdfpy FK and closed forms."""

import numpy as np
import pytest
import yourdfpy

from blind_search_ik.core.goals import FIELDS, KINDS, Goal, build_term
from blind_search_ik.core.kinematics import make_transform, rot_z
from blind_search_ik.core.robots import load_robot, robot_path
from core_helpers import sample_q, two_link_arm, two_link_manipulability

RNG = np.random.default_rng(7)


@pytest.fixture(scope="module")
def ur5():
    chain, spec = load_robot("ur5")
    return chain, yourdfpy.URDF.load(robot_path("ur5")), spec.base_link


def bound(chain, *terms):
    return Goal(terms).bind(chain, 2e-5, 1e-4, chain.length_scale(), chain.mid,
                            np.where(chain.is_sliding, chain.length_scale(), 1.0))


def urdf_pose(urdf, base, chain, q, link):
    urdf.update_cfg(dict(zip(chain.joint_names, q)))
    return urdf.get_transform(link, base)


def angle(a, b):  # arccos form, not the terms' atan2 one
    return np.arccos(np.clip(a @ b / np.linalg.norm(a) / np.linalg.norm(b), -1, 1))


def test_kinds_and_fields_cover_each_other():
    assert KINDS == ("pose", "position", "free_axis", "axis_bounds", "look_at", "plane", "line",
                     "posture", "displacement", "limit_margin", "manipulability", "user",
                     "clearance")
    assert set(FIELDS) == set(KINDS)


def test_fk_links_match_yourdfpy_on_every_link(ur5):
    chain, urdf, base = ur5
    for q in sample_q(chain, RNG, 3):
        T = chain.fk_links(q[None])[0]
        for i, link in enumerate(chain.link_names):
            assert np.allclose(T[i], urdf_pose(urdf, base, chain, q, link), atol=1e-12)


@pytest.mark.parametrize("link", [None, "forearm_link", "wrist_2_link"])
def test_hard_terms_match_the_references(ur5, link):
    chain, urdf, base = ur5
    q_t, q = sample_q(chain, RNG), sample_q(chain, RNG)
    name = link or chain.tip_link
    T_tgt = urdf_pose(urdf, base, chain, q_t, name)
    T = urdf_pose(urdf, base, chain, q, name)
    p, R = T[:3, 3], T[:3, :3]
    axis = np.array([0.3, -0.5, 0.8]) / np.linalg.norm([0.3, -0.5, 0.8])
    point, normal = np.array([0.2, -0.1, 0.3]), np.array([0.0, 0.6, 0.8])
    terms = [build_term("pose", target=T_tgt, link=link),
             build_term("position", point=point, link=link),
             build_term("free_axis", target=T_tgt, axis=axis, link=link),
             build_term("look_at", point=point, axis=axis, link=link),
             build_term("plane", point=point, normal=2 * normal, link=link),
             build_term("line", point=point, direction=normal, link=link)]
    g = bound(chain, *terms)
    _, errors, _ = g.report(q, q)
    cos = np.clip((np.trace(R.T @ T_tgt[:3, :3]) - 1) / 2, -1, 1)
    assert errors["pose.position"] == pytest.approx(np.linalg.norm(p - T_tgt[:3, 3]), abs=1e-12)
    assert errors["pose.orientation"] == pytest.approx(np.arccos(cos), abs=1e-7)
    assert errors["position"] == pytest.approx(np.linalg.norm(p - point), abs=1e-12)
    assert errors["free_axis.position"] == pytest.approx(errors["pose.position"], abs=1e-12)
    assert errors["free_axis.orientation"] == pytest.approx(
        angle(R @ axis, T_tgt[:3, :3] @ axis), abs=1e-7)
    assert errors["look_at"] == pytest.approx(angle(R @ axis, point - p), abs=1e-7)
    assert errors["plane"] == pytest.approx(abs(np.dot(p - point, normal)), abs=1e-12)
    d = p - point
    assert errors["line"] == pytest.approx(np.linalg.norm(np.cross(d, normal)), abs=1e-12)


def test_axis_bounds_is_zero_inside_and_the_excess_outside(ur5):
    chain, _, _ = ur5
    q = sample_q(chain, RNG)
    T_tip = chain.fk(q)
    # the tip is the target turned by 0.3 rad about its own z and moved (0.01, -0.02, 0) in it
    T_tgt = T_tip @ np.linalg.inv(make_transform(rot_z(0.3), [0.01, -0.02, 0.0]))
    free_z = build_term("axis_bounds", target=T_tgt, position_bounds=[0.02, 0.03, 0.0],
                        rotation_bounds=[0, 0, np.inf])
    tight = build_term("axis_bounds", target=T_tgt, position_bounds=[0.004, 0.0, 0.0],
                       rotation_bounds=[0.0, 0.0, 0.1], name="tight")
    _, errors, unmet = bound(chain, free_z, tight).report(q, q)
    assert errors["axis_bounds.position"] == pytest.approx(0.0, abs=1e-12)
    assert errors["axis_bounds.orientation"] == pytest.approx(0.0, abs=1e-12)
    assert errors["tight.position"] == pytest.approx(np.hypot(0.006, 0.02), abs=1e-9)
    assert errors["tight.orientation"] == pytest.approx(0.2, abs=1e-9)
    assert [u.split(" ")[0] for u in unmet] == ["tight.position", "tight.orientation"]


def test_soft_terms_match_closed_forms(ur5):
    chain, _, _ = ur5
    q, seed = sample_q(chain, RNG), sample_q(chain, RNG)
    q_ref = np.linspace(-1, 1, 6)
    terms = [build_term("posture", weight=2.0, q_ref=q_ref), build_term("displacement"),
             build_term("limit_margin", weight=3.0),
             build_term("user", function=lambda T, qs: T[:, -1, 2, 3] + qs[:, 0])]
    g = bound(chain, *terms)
    T = chain.fk_links(q[None])
    lo, hi = chain.lower, chain.upper
    u = np.abs(2 * q - lo - hi) / (hi - lo)
    margin = np.sum((np.maximum(u - 0.5, 0) / 0.5) ** 2)
    expect = [((q - q_ref) ** 2).sum(), ((q - seed) ** 2).sum(), margin,
              chain.fk(q)[2, 3] + q[0]]
    for t, value, w in zip(g.terms, expect, (2.0, 1.0, 3.0, 1.0)):
        assert t.value(T, q[None], seed)[0] == pytest.approx(value, abs=1e-12)
        assert t.cost(T, q[None], seed)[0] == pytest.approx(w * value, abs=1e-12)
    _, errors, unmet = g.report(q, seed)
    assert unmet == [] and list(errors) == ["posture", "displacement", "limit_margin", "user"]


def test_limit_margin_is_one_per_joint_at_a_limit(ur5):
    chain, _, _ = ur5
    g = bound(chain, build_term("limit_margin"))
    q = chain.mid.copy()
    q[[1, 4]] = chain.upper[1], chain.lower[4]
    assert g.terms[0].value(chain.fk_links(q[None]), q[None], q)[0] == pytest.approx(2.0)


def test_manipulability_matches_the_analytic_two_link_jacobian():
    l1, l2 = 0.4, 0.3
    chain = two_link_arm(l1, l2)
    L = chain.length_scale()
    g = bound(chain, build_term("manipulability"))
    for q in ([0.3, 0.9], [0.1, 0.0], [-1.0, 2.5]):
        q = np.array(q)
        w = two_link_manipulability(l1, l2, q, L)
        got = g.terms[0].value(chain.fk_links(q[None]), q[None], q)[0]
        assert got == pytest.approx(w, abs=1e-5)
        assert g.terms[0].cost(chain.fk_links(q[None]), q[None], q)[0] == \
            pytest.approx(0.1 / (0.1 + got))


@pytest.mark.parametrize("fields, message", [
    (dict(kind="nope"), "kind: unknown goal kind 'nope'; kinds: pose, position"),
    (dict(kind="plane", point=[0, 0, 0], normal=[0, 0, 0]), "plane.normal: zero vector"),
    (dict(kind="free_axis", target=np.eye(4), axis=[0, 0, 0]), "free_axis.axis: zero vector"),
    (dict(kind="pose", target=np.eye(4), position_tolerance=-1e-3),
     "pose.position_tolerance: must be >= 0"),
    (dict(kind="look_at", point=[0, 0, 1], axis=[0, 0, 1], orientation_tolerance=np.nan),
     "look_at.orientation_tolerance: must be >= 0"),
    (dict(kind="position", point=[0, np.nan, 0]), "position.point: contains NaN or inf"),
    (dict(kind="pose", target=np.full((4, 4), np.nan)), "pose.target: contains NaN or inf"),
    (dict(kind="pose", target=np.ones((4, 4))), "pose.target: not a rigid transform"),
    (dict(kind="line", point=[0, 0, 0]), "line.direction: required field missing"),
    (dict(kind="plane", point=[0, 0, 0], normal=[0, 0, 1], colour=1),
     "plane.colour: unknown field; plane takes: point, normal"),
    (dict(kind="posture", weight=-1.0), "posture.weight: must be >= 0"),
    (dict(kind="axis_bounds", target=np.eye(4), rotation_bounds=[0, -1, 0]),
     "axis_bounds.rotation_bounds: expected 3 numbers >= 0"),
    (dict(kind="user"), "user.function: give exactly one of function"),
])
def test_bad_fields_are_refused_naming_the_field(fields, message):
    with pytest.raises(ValueError) as info:
        build_term(**fields)
    assert str(info.value).startswith(message), str(info.value)


def test_unknown_link_lists_the_chain_links(ur5):
    chain, _, _ = ur5
    with pytest.raises(ValueError, match="plane.link: unknown link 'elbow'; the chain's links "
                                         "are: shoulder_link, upper_arm_link, forearm_link"):
        build_term("plane", point=[0, 0, 0], normal=[0, 0, 1], link="elbow", chain=chain)
    term = build_term("plane", point=[0, 0, 0], normal=[0, 0, 1], link="elbow", name="p")
    with pytest.raises(ValueError, match="p.link: unknown link 'elbow'"):
        bound(chain, term)


def test_goal_names_must_be_unique_and_a_bare_pose_is_a_pose_goal():
    with pytest.raises(ValueError, match=r"repeated: \['plane'\]"):
        Goal([build_term("plane", point=[0, 0, 0], normal=[0, 0, 1])] * 2)
    g = Goal.of(np.eye(4))
    assert [t.kind for t in g.terms] == ["pose"] and Goal.of(g) is g
