"""Goal solves: every hard term met, combined goals met, failures that name the term."""

import numpy as np
import pytest
import yourdfpy

from blind_search_ik.core.goals import build_term
from blind_search_ik.core.robots import load_robot, robot_path
from blind_search_ik.core.search import BlindSearchSolver
from core_helpers import sample_q, untimed




def solver(name, kernel="numpy", **fields):
    chain = load_robot(name)[0]
    cfg = dict(kernel=kernel, max_iterations=3000, restarts=20)
    cfg.update(fields)
    return BlindSearchSolver(chain, untimed(**cfg))


def link_pose(name, chain, q, link):
    urdf = yourdfpy.URDF.load(robot_path(name))
    urdf.update_cfg(dict(zip(chain.joint_names, q)))
    return urdf.get_transform(link, chain.base_link)


def angle(a, b):
    return float(np.arccos(np.clip(a @ b / np.linalg.norm(a) / np.linalg.norm(b), -1, 1)))


@pytest.fixture(scope="module")
def ur5():
    return solver("ur5")


def test_free_axis_is_met_and_checked_by_yourdfpy(ur5):
    chain = ur5.chain
    q_t = sample_q(chain, np.random.default_rng(3))
    T = chain.fk(q_t)
    axis = np.array([0.0, 0.0, 1.0])
    r = ur5.solve(build_term("free_axis", target=T, axis=axis), np.zeros(6))
    assert r.success and r.reason == "converged"
    T_got = link_pose("ur5", chain, r.q, chain.tip_link)
    assert np.linalg.norm(T_got[:3, 3] - T[:3, 3]) <= 2e-5
    assert angle(T_got[:3, :3] @ axis, T[:3, :3] @ axis) <= 1e-4
    assert set(r.term_errors) == {"free_axis.position", "free_axis.orientation"}


def test_look_at_plane_and_line_on_links_are_met(ur5):
    chain = ur5.chain
    point = np.array([0.4, 0.3, 0.1])
    for term, link, check in [
            (build_term("look_at", point=point, axis=[0, 0, 1], link="wrist_3_link"),
             "wrist_3_link", lambda T: angle(T[:3, 2], point - T[:3, 3]) <= 1e-4),
            (build_term("plane", point=[0, 0, 0.25], normal=[0, 0, 1], link="forearm_link"),
             "forearm_link", lambda T: abs(T[2, 3] - 0.25) <= 2e-5),
            (build_term("line", point=[0.3, 0, 0.2], direction=[0, 1, 0]), "tool0",
             lambda T: np.hypot(T[0, 3] - 0.3, T[2, 3] - 0.2) <= 2e-5)]:
        r = ur5.solve(term, np.zeros(6))
        assert r.success, r.reason
        assert check(link_pose("ur5", chain, r.q, link))


def test_axis_bounds_free_about_z_is_met(ur5):
    chain = ur5.chain
    T = chain.fk(sample_q(chain, np.random.default_rng(3)))
    r = ur5.solve(build_term("axis_bounds", target=T, rotation_bounds=[0, 0, np.inf]),
                  np.zeros(6))
    assert r.success, r.reason
    T_got = chain.fk(r.q)
    assert np.linalg.norm(T_got[:3, 3] - T[:3, 3]) <= 2e-5 * np.sqrt(3) + 1e-12
    assert angle(T_got[:3, 2], T[:3, 2]) <= 2e-4


def test_tip_pose_plus_elbow_on_a_plane_are_both_met():
    s = solver("panda")
    chain = s.chain
    q_t = sample_q(chain, np.random.default_rng(3), margin=0.2)
    T = chain.fk(q_t)
    elbow = link_pose("panda", chain, q_t, "panda_link4")[:3, 3]
    normal = np.array([0.0, 1.0, 1.0]) / np.sqrt(2)
    goal = [build_term("pose", target=T),
            build_term("plane", point=elbow, normal=normal, link="panda_link4", name="elbow")]
    r = s.solve(goal, chain.mid)
    assert r.success, r.reason
    T_got = link_pose("panda", chain, r.q, chain.tip_link)
    assert np.linalg.norm(T_got[:3, 3] - T[:3, 3]) <= 2e-5
    e_got = link_pose("panda", chain, r.q, "panda_link4")[:3, 3]
    assert abs(np.dot(e_got - elbow, normal)) <= 2e-5
    assert list(r.term_errors) == ["pose.position", "pose.orientation", "elbow"]


@pytest.mark.parametrize("kind, fields, unit", [
    ("pose", dict(target=np.eye(4) + np.diag([0, 0, 0, 0])), "m"),
    ("position", dict(point=[3.0, 0, 0]), "m"),
    ("free_axis", dict(target=None, axis=[0, 0, 1]), "m"),
    ("axis_bounds", dict(target=None), "m"),
    ("plane", dict(point=[0, 0, 5.0], normal=[0, 0, 1]), "m"),
    ("line", dict(point=[0, 0, 5.0], direction=[1, 0, 0]), "m"),
    ("look_at", dict(point=[0, 0, -1.0], axis=[0, 0, 1], link="shoulder_link"), "rad"),
])
def test_an_unmet_hard_term_is_named_with_its_error(kind, fields, unit):
    s = solver("ur5", max_iterations=40, restarts=1)
    far = np.eye(4)
    far[:3, 3] = [3.0, 0.0, 0.0]
    fields = {k: (far if v is None or (k == "target" and kind == "pose") else v)
              for k, v in fields.items()}
    r = s.solve(build_term(kind, name=f"my_{kind}", **fields), np.zeros(6))
    assert not r.success and r.error_flag
    assert r.reason.split(":")[0] in ("not converged", "out of reach")
    unmet = r.reason.split("; unmet: ")[1]
    assert unmet.startswith(f"my_{kind}") and f" {unit} > " in unmet, r.reason


def test_soft_terms_never_turn_a_success_into_a_failure(ur5):
    chain = ur5.chain
    T = chain.fk(sample_q(chain, np.random.default_rng(3)))
    goal = [build_term("free_axis", target=T, axis=[0, 0, 1]),
            build_term("limit_margin", weight=1.0),
            build_term("user", weight=1.0, function=lambda Ts, q: 1.0 + q[:, 0] ** 2)]
    r = ur5.solve(goal, np.zeros(6))
    assert r.success and r.reason == "converged"
    assert r.term_errors["user"] == pytest.approx(1.0 + r.q[0] ** 2)


def test_free_axis_targets_near_the_workspace_edge_are_met(ur5):
    chain = ur5.chain
    met, rng = 0, np.random.default_rng(5)
    for _ in range(4):
        q_t = sample_q(chain, rng)
        q_t[2] = rng.uniform(-0.1, 0.1)  # the elbow nearly straight: the wrist near its reach
        T = chain.fk(q_t)
        r = ur5.solve(build_term("free_axis", target=T, axis=[0, 0, 1]), np.zeros(6))
        met += r.success
    assert met == 4


def test_a_seed_that_meets_the_goal_is_the_answer(ur5):
    q = np.array([0.1, -1.0, 1.2, -0.5, 0.3, 0.2])
    r = ur5.solve(build_term("free_axis", target=ur5.chain.fk(q), axis=[0, 0, 1]), q)
    assert r.success and r.iterations == 0 and np.array_equal(r.q, q)


@pytest.mark.parametrize("kind, link", [("pose", "wrist_3_link"), ("position", "forearm_link")])
def test_a_pose_or_position_of_another_link_is_met(ur5, kind, link):
    chain = ur5.chain
    q_t = sample_q(chain, np.random.default_rng(12))
    T_link = link_pose("ur5", chain, q_t, link)
    fields = dict(target=T_link) if kind == "pose" else dict(point=T_link[:3, 3])
    r = ur5.solve(build_term(kind, link=link, **fields), np.zeros(6))
    assert r.success, r.reason
    T_got = link_pose("ur5", chain, r.q, link)
    assert np.linalg.norm(T_got[:3, 3] - T_link[:3, 3]) <= 2e-5
    if kind == "pose":
        cos = (np.trace(T_got[:3, :3].T @ T_link[:3, :3]) - 1) / 2
        assert np.arccos(np.clip(cos, -1, 1)) <= 1e-4 + 1e-7
