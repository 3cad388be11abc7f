"""Forward kinematics of Chain: the paper's leg (eqs 1-3), bundled robots vs yourdfpy."""

import numpy as np
import pytest
import yourdfpy

from blind_search_ik import Chain, chain_from_dh, load_chain
from core_helpers import sample_q
from blind_search_ik.core.robots import (DEFAULT_ROBOT, PAPER_LEG_DH, PAPER_LEG_PARAMS, ROBOTS,
                                    dh_to_urdf, load_robot, paper_leg_urdf, robot_path,
                                    robot_urdf)

L1, L2, L3, D2 = (PAPER_LEG_PARAMS[k] for k in ("l1", "l2", "l3", "d2"))


def paper_eqs(q):
    """Foot position of the Fig. 1 leg by the paper's eqs 1-3, for ``(B, 3)`` angles."""
    c1, c2, c3 = np.cos(q.T)
    s1, s2, s3 = np.sin(q.T)
    r = L3 * c3 + L2
    return np.stack([c1 * c2 * r + s1 * (D2 - L3 * s3) + L1 * c1,
                     s1 * c2 * r - c1 * (D2 - L3 * s3) + L1 * s1,
                     s2 * r], -1)


def random_q(chain, count, seed=0):
    """``(count, n)`` uniform random configurations inside the chain's limits."""
    return sample_q(chain, np.random.default_rng(seed), count)


def leg_chains():
    """The leg built from the D-H rows and from the bundled URDF file."""
    return [chain_from_dh(PAPER_LEG_DH, "leg_base", "foot"), load_robot("paper_leg")[0]]


# ---------------------------------------------------------------------- the paper's leg
def test_paper_leg_dh_fk_equals_eqs_1_to_3():
    """The D-H leg's foot position equals the paper's eqs 1-3 to 1e-12 at random angles."""
    chain = chain_from_dh(PAPER_LEG_DH)
    rng = np.random.default_rng(1)
    q = rng.uniform(-np.pi, np.pi, size=(500, 3))  # the equations hold beyond the limits too
    np.testing.assert_allclose(chain.fk_batch(q)[:, :3, 3], paper_eqs(q), rtol=0, atol=1e-12)
    for qi in q[:50]:
        np.testing.assert_allclose(chain.fk(qi)[:3, 3], paper_eqs(qi[None])[0], rtol=0,
                                   atol=1e-12)


def test_paper_leg_urdf_fk_equals_eqs_1_to_3():
    """The bundled paper_leg.urdf's foot position equals eqs 1-3 to 1e-12 within its limits."""
    chain, spec = load_robot("paper_leg")
    assert (spec.base_link, spec.tip_link) == ("leg_base", "foot")
    q = random_q(chain, 500, seed=2)
    np.testing.assert_allclose(chain.fk_batch(q)[:, :3, 3], paper_eqs(q), rtol=0, atol=1e-12)


def test_paper_leg_urdf_full_pose_equals_dh_chain():
    """The URDF leg's full tip pose (rotation too) equals chain_from_dh(PAPER_LEG_DH)'s."""
    dh, urdf = leg_chains()
    q = random_q(dh, 200, seed=3)
    np.testing.assert_allclose(urdf.fk_batch(q), dh.fk_batch(q), rtol=0, atol=1e-12)


def test_paper_leg_urdf_file_is_regenerated_output():
    """robots/paper_leg.urdf is byte-identical to dh_to_urdf(PAPER_LEG_DH) output."""
    assert robot_urdf("paper_leg") == paper_leg_urdf()


def test_paper_leg_limits_and_names():
    """The leg's joints are theta1..theta3 with the limits [-90,90], [-90,90], [-150,30] deg."""
    for chain in leg_chains():
        assert chain.joint_names == ("theta1", "theta2", "theta3")
        np.testing.assert_allclose(np.degrees(chain.lower), [-90, -90, -150], atol=1e-12)
        np.testing.assert_allclose(np.degrees(chain.upper), [90, 90, 30], atol=1e-12)
        assert not chain.is_sliding.any()


def test_paper_leg_singular_curve_foot_on_z1_axis():
    """At theta3 = -arccos(-l2/l3) (~-132.4 deg) the foot is on z1, so theta2 cannot move it."""
    theta3 = -np.arccos(-L2 / L3)
    assert round(np.degrees(theta3), 1) == -132.4
    frame1 = chain_from_dh(PAPER_LEG_DH[:1])  # T_B1 = A_1
    for chain in leg_chains():
        assert chain.lower[2] < theta3 < chain.upper[2]
        for theta1 in np.linspace(-1.5, 1.5, 7):
            q = np.array([[theta1, t2, theta3] for t2 in np.linspace(-1.5, 1.5, 13)])
            feet = chain.fk_batch(q)[:, :3, 3]
            np.testing.assert_allclose(feet, np.broadcast_to(feet[0], feet.shape), rtol=0,
                                       atol=1e-12)
            T1 = frame1.fk([theta1])
            offset = feet[0] - T1[:3, 3]
            np.testing.assert_allclose(np.cross(offset, T1[:3, 2]), 0.0, atol=1e-12)
        # at the rounded value from the paper's Fig. 2 the foot barely moves with theta2
        q = np.array([[0.3, t2, np.radians(-132.4)] for t2 in np.linspace(-1.5, 1.5, 13)])
        feet = chain.fk_batch(q)[:, :3, 3]
        assert np.ptp(feet, axis=0).max() < 1e-3


def test_paper_leg_away_from_singular_curve_theta2_moves_foot():
    """Away from the singular curve theta2 does move the foot (the check above is not vacuous)."""
    chain = chain_from_dh(PAPER_LEG_DH)
    feet = chain.fk_batch(np.array([[0.2, t2, -0.5] for t2 in (-0.5, 0.5)]))[:, :3, 3]
    assert np.linalg.norm(feet[1] - feet[0]) > 0.05


def test_dh_to_urdf_sliding_and_offsets_match_from_dh():
    """dh_to_urdf reproduces from_dh for sliding rows and nonzero constant theta/d offsets."""
    rows = [
        {"a": 0.1, "alpha": 0.3, "d": 0.2, "theta": 0.4, "type": "rotary",
         "lower": -2.0, "upper": 2.0, "velocity": 1.0},
        {"a": 0.05, "alpha": -1.1, "d": 0.07, "theta": -0.6, "type": "sliding",
         "lower": 0.0, "upper": 0.3, "velocity": 0.5},
        {"a": 0.0, "alpha": np.pi / 2, "d": 0.0, "theta": np.pi / 2, "type": "rotary",
         "lower": -np.inf, "upper": np.inf},
        {"a": 0.12, "alpha": 0.0, "d": -0.03, "theta": 0.0, "type": "rotary",
         "lower": -1.0, "upper": 1.0, "velocity": 1.0},
    ]
    dh = chain_from_dh(rows)
    urdf = load_chain(dh_to_urdf(rows, "mixed", "base", "tip"), "base", "tip")
    assert urdf.joint_types == dh.joint_types
    np.testing.assert_array_equal(urdf.lower, dh.lower)
    np.testing.assert_array_equal(urdf.upper, dh.upper)
    q = random_q(dh, 100, seed=4)
    np.testing.assert_allclose(urdf.fk_batch(q), dh.fk_batch(q), rtol=0, atol=1e-12)


# ---------------------------------------------------------------------- bundled robots
@pytest.mark.parametrize("name", sorted(ROBOTS))
def test_bundled_robot_fk_matches_yourdfpy(name):
    """Chain FK equals yourdfpy's FK to 1e-9 at 50 random configurations within limits."""
    chain, spec = load_robot(name)
    path = robot_path(name)
    robot = yourdfpy.URDF.load(path, build_scene_graph=True, load_meshes=False)
    off_chain = [j for j in robot.actuated_joint_names if j not in chain.joint_names]
    rng = np.random.default_rng(5)
    for q in random_q(chain, 50, seed=6):
        cfg = dict(zip(chain.joint_names, q))
        for j in off_chain:  # e.g. the panda fingers: they must not affect the arm's tip
            lim = robot.joint_map[j].limit
            cfg[j] = rng.uniform(lim.lower, lim.upper)
        robot.update_cfg(cfg)
        np.testing.assert_allclose(chain.fk(q), robot.get_transform(spec.tip_link, spec.base_link),
                                   rtol=0, atol=1e-9)


def test_bundled_robot_registry():
    """Every registered robot file exists, has fixed joints, and has the expected DOF."""
    expected = {"paper_leg": 3, "ur5": 6, "panda": 7, "gantry": 6, "snake12": 12}
    assert set(ROBOTS) == set(expected)
    assert DEFAULT_ROBOT in ROBOTS
    for name, dof in expected.items():
        chain, spec = load_robot(name)
        assert spec.name == name
        assert chain.n == dof
        assert robot_path(name).endswith(spec.file)
        robot = yourdfpy.URDF.load(robot_path(name), build_scene_graph=False, load_meshes=False)
        assert any(j.type == "fixed" for j in robot.robot.joints)
        assert "<robot" in robot_urdf(name)


def test_bundled_robot_specifics():
    """Gantry slides thrice then turns thrice; panda's mimic fingers stay off the chain."""
    gantry, _ = load_robot("gantry")
    assert gantry.is_sliding.tolist() == [True, True, True, False, False, False]
    panda, _ = load_robot("panda")
    assert not any("finger" in j for j in panda.joint_names + panda.element_names)
    ur5, _ = load_robot("ur5")
    np.testing.assert_allclose(ur5.upper, [2 * np.pi] * 2 + [np.pi] + [2 * np.pi] * 3)


def test_unknown_robot_raises_with_known_names():
    """An unknown robot name raises ValueError listing the known names."""
    for fn in (load_robot, robot_path, robot_urdf):
        with pytest.raises(ValueError) as err:
            fn("no_such_robot")
        for name in ROBOTS:
            assert name in str(err.value)


# ---------------------------------------------------------------------- batch and shapes
@pytest.mark.parametrize("name", sorted(ROBOTS))
def test_fk_batch_equals_loop_of_fk(name):
    """fk_batch of B configurations equals B separate fk calls."""
    chain, _ = load_robot(name)
    q = random_q(chain, 20, seed=7)
    np.testing.assert_allclose(chain.fk_batch(q), np.array([chain.fk(qi) for qi in q]),
                               rtol=0, atol=1e-14)


def test_fk_shape_errors_raise_value_error():
    """fk and fk_batch reject wrongly shaped q with a ValueError saying what was expected."""
    chain, _ = load_robot("paper_leg")
    for bad in (np.zeros(2), np.zeros(4), np.zeros((1, 3)), 0.0):
        with pytest.raises(ValueError, match="expected"):
            chain.fk(bad)
    for bad in (np.zeros(3), np.zeros((2, 4)), np.zeros((2, 3, 1))):
        with pytest.raises(ValueError, match="expected"):
            chain.fk_batch(bad)


def test_fk_batch_of_empty_batch():
    """fk_batch of zero configurations returns an empty (0, 4, 4) array."""
    chain, _ = load_robot("ur5")
    assert chain.fk_batch(np.zeros((0, 6))).shape == (0, 4, 4)
