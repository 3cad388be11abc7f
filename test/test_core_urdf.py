"""Cutting chains out of URDFs: every joint type, mimic joints, and bad inputs."""

import io
import os
import pathlib

import numpy as np
import pytest
import yourdfpy

from blind_search_ik import load_chain
from blind_search_ik.core.kinematics import make_transform, rpy_to_matrix
from blind_search_ik.core.urdf import RobotModel, URDFError

HERE = os.path.dirname(os.path.abspath(__file__))
MIMIC_ARM = os.path.join(HERE, "urdf", "mimic_arm.urdf")


def robot(*joints, links=("a", "b", "c", "d")):
    """A small URDF with the given links and ``<joint>`` snippets."""
    body = "".join(f'<link name="{name}"/>' for name in links) + "".join(joints)
    return f'<?xml version="1.0"?><robot name="t">{body}</robot>'


def joint(name, jtype, parent, child, origin='<origin xyz="0.1 0.2 0.3" rpy="0.3 -0.2 0.1"/>',
          axis="0 0 1", limit='<limit lower="-1" upper="1" effort="1" velocity="2"/>', extra=""):
    """One ``<joint>`` element as text."""
    return (f'<joint name="{name}" type="{jtype}"><parent link="{parent}"/>'
            f'<child link="{child}"/>{origin}<axis xyz="{axis}"/>{limit}{extra}</joint>')


def rot(axis, angle):
    """``(4, 4)`` rotation by ``angle`` about the unit ``axis`` (Rodrigues)."""
    k = np.asarray(axis, float) / np.linalg.norm(axis)
    K = np.array([[0, -k[2], k[1]], [k[2], 0, -k[0]], [-k[1], k[0], 0]])
    return make_transform(R=np.eye(3) + np.sin(angle) * K + (1 - np.cos(angle)) * K @ K)


ORIGIN = make_transform(R=rpy_to_matrix([0.3, -0.2, 0.1]), xyz=[0.1, 0.2, 0.3])


def yourdfpy_T(urdf, base, tip, cfg):
    """``T_base_tip`` by yourdfpy's own FK, for a path or XML text."""
    source = io.BytesIO(urdf.encode()) if "<" in urdf else urdf
    model = yourdfpy.URDF.load(source, build_scene_graph=True, load_meshes=False)
    model.update_cfg(cfg)
    return model.get_transform(tip, base)


# ---------------------------------------------------------------------- joint types
def test_revolute_joint():
    """A revolute joint turns about its axis after its origin and keeps its limits and velocity."""
    xml = robot(joint("j", "revolute", "a", "b", axis="0 1 0"))
    chain = load_chain(xml, "a", "b")
    assert chain.joint_names == ("j",) and chain.joint_types == ("rotary",)
    assert (chain.lower[0], chain.upper[0], chain.velocity[0]) == (-1.0, 1.0, 2.0)
    for q in (-1.0, -0.3, 0.0, 0.7):
        np.testing.assert_allclose(chain.fk([q]), ORIGIN @ rot([0, 1, 0], q), atol=1e-15)
        np.testing.assert_allclose(chain.fk([q]), yourdfpy_T(xml, "a", "b", {"j": q}),
                                   atol=1e-12)


def test_continuous_joint_has_infinite_limits():
    """A continuous joint gets limits -inf/+inf and turns freely past 2 pi."""
    xml = robot(joint("j", "continuous", "a", "b", axis="1 0 0",
                      limit='<limit effort="1" velocity="3"/>'))
    chain = load_chain(xml, "a", "b")
    assert chain.lower[0] == -np.inf and chain.upper[0] == np.inf
    assert chain.joint_types == ("rotary",) and chain.velocity[0] == 3.0
    np.testing.assert_allclose(chain.fk([10.0]), ORIGIN @ rot([1, 0, 0], 10.0), atol=1e-14)
    np.testing.assert_allclose(chain.fk([10.0]), chain.fk([10.0 - 2 * np.pi]), atol=1e-14)


def test_continuous_joint_without_limit_element():
    """A continuous joint needs no <limit>; its velocity limit is then unknown (inf)."""
    chain = load_chain(robot(joint("j", "continuous", "a", "b", limit="")), "a", "b")
    assert chain.lower[0] == -np.inf and chain.upper[0] == np.inf
    assert chain.velocity[0] == np.inf


def test_prismatic_joint():
    """A prismatic joint translates along its axis after its origin and is marked sliding."""
    xml = robot(joint("j", "prismatic", "a", "b", axis="0 1 0",
                      limit='<limit lower="0" upper="0.5" effort="1" velocity="0.1"/>'))
    chain = load_chain(xml, "a", "b")
    assert chain.joint_types == ("sliding",) and chain.is_sliding.tolist() == [True]
    for q in (0.0, 0.2, 0.5):
        np.testing.assert_allclose(chain.fk([q]), ORIGIN @ make_transform(xyz=[0, q, 0]),
                                   atol=1e-15)
        np.testing.assert_allclose(chain.fk([q]), yourdfpy_T(xml, "a", "b", {"j": q}),
                                   atol=1e-12)


def test_non_unit_axis_is_normalised():
    """A non-unit <axis> is normalised (as MoveIt and KDL do), for rotary and sliding joints."""
    for jtype in ("revolute", "prismatic"):
        long = load_chain(robot(joint("j", jtype, "a", "b", axis="0 0 3")), "a", "b")
        unit = load_chain(robot(joint("j", jtype, "a", "b", axis="0 0 1")), "a", "b")
        np.testing.assert_allclose(long.fk([0.6]), unit.fk([0.6]), atol=1e-15)


def test_fixed_joints_are_folded():
    """Fixed joints add no joint variable and fold into the neighbouring transforms."""
    xml = robot(joint("f1", "fixed", "a", "b", limit=""),
                joint("j", "revolute", "b", "c", origin='<origin xyz="0 0 0.4"/>'),
                joint("f2", "fixed", "c", "d", origin='<origin xyz="0.2 0 0" rpy="0 1 0"/>',
                      limit=""))
    chain = load_chain(xml, "a", "d")
    assert chain.joint_names == ("j",) and chain.element_names == ("j",)
    assert chain.F.shape == (1, 4, 4)
    tail = make_transform(R=rpy_to_matrix([0, 1, 0]), xyz=[0.2, 0, 0])
    for q in (-0.8, 0.5):
        expected = ORIGIN @ make_transform(xyz=[0, 0, 0.4]) @ rot([0, 0, 1], q) @ tail
        np.testing.assert_allclose(chain.fk([q]), expected, atol=1e-15)
        np.testing.assert_allclose(chain.fk([q]), yourdfpy_T(xml, "a", "d", {"j": q}),
                                   atol=1e-12)


def test_joint_without_origin_is_identity():
    """A joint with no <origin> element sits at the identity transform."""
    xml = robot(joint("j", "revolute", "a", "b", origin=""))
    chain = load_chain(xml, "a", "b")
    np.testing.assert_array_equal(chain.F[0], np.eye(4))
    np.testing.assert_allclose(chain.fk([0.4]), rot([0, 0, 1], 0.4), atol=1e-15)
    np.testing.assert_array_equal(chain.fk([0.0]), np.eye(4))


def test_joint_without_axis_defaults_to_x():
    """A joint with no <axis> element turns about x, the URDF default."""
    xml = robot(joint("j", "revolute", "a", "b", origin="").replace('<axis xyz="0 0 1"/>', ""))
    chain = load_chain(xml, "a", "b")
    np.testing.assert_allclose(chain.fk([0.4]), rot([1, 0, 0], 0.4), atol=1e-15)


def test_sub_chain_with_base_not_root():
    """A chain may start at a link in the middle of the tree; FK is then relative to that link."""
    chain = load_chain(MIMIC_ARM, "l3", "tip")
    assert chain.joint_names == ("slide", "wrist")
    assert chain.element_names == ("slide", "slide_mimic", "wrist")
    for q in ([0.0, 0.0], [0.2, -1.0], [-0.1, 1.5]):
        cfg = {"slide": q[0], "wrist": q[1], "elbow": 0.7}  # elbow is above the base
        np.testing.assert_allclose(chain.fk(q), yourdfpy_T(MIMIC_ARM, "l3", "tip", cfg),
                                   atol=1e-12)


# ---------------------------------------------------------------------- mimic joints
def test_mimic_joints_are_not_joint_variables():
    """Mimic joints are chain elements but not independent joint variables."""
    chain = load_chain(MIMIC_ARM, "base", "tip")
    assert chain.joint_names == ("shoulder", "elbow", "slide", "wrist")
    assert chain.element_names == ("shoulder", "elbow", "elbow_mimic", "slide", "slide_mimic",
                                   "wrist")
    assert chain.joint_types == ("rotary", "rotary", "sliding", "rotary")
    np.testing.assert_array_equal(chain.src, [0, 1, 1, 2, 2, 3])
    np.testing.assert_array_equal(chain.mult, [1, 1, -0.5, 1, 2, 1])
    np.testing.assert_array_equal(chain.offset, [0, 0, 0.2, 0, -0.05, 0])


def test_mimic_follows_leader_through_multiplier_and_offset():
    """A mimic joint moves exactly like a free joint set to multiplier * leader + offset."""
    chain = load_chain(MIMIC_ARM, "base", "tip")
    with open(MIMIC_ARM, encoding="utf-8") as f:
        freed = f.read().replace('<mimic joint="elbow" multiplier="-0.5" offset="0.2"/>', "")
        freed = freed.replace('<mimic joint="slide" multiplier="2" offset="-0.05"/>', "")
    free = load_chain(freed, "base", "tip")
    assert free.joint_names == chain.element_names
    rng = np.random.default_rng(0)
    for _ in range(20):
        s, e, p, w = rng.uniform(chain.lower, chain.upper)
        q_free = [s, e, -0.5 * e + 0.2, p, 2 * p - 0.05, w]
        np.testing.assert_allclose(chain.fk([s, e, p, w]), free.fk(q_free), atol=1e-14)


def test_mimic_chain_matches_yourdfpy():
    """FK with revolute, continuous, prismatic, fixed and mimic joints equals yourdfpy's."""
    chain = load_chain(MIMIC_ARM, "base", "tip")
    model = yourdfpy.URDF.load(MIMIC_ARM, build_scene_graph=True, load_meshes=False)
    rng = np.random.default_rng(1)
    for q in rng.uniform(chain.lower, chain.upper, size=(50, chain.n)):
        cfg = dict(zip(chain.joint_names, q), side_joint=rng.uniform(-1, 1))
        model.update_cfg(cfg)
        np.testing.assert_allclose(chain.fk(q), model.get_transform("tip", "base"), atol=1e-9)


def test_mimic_limits_narrow_the_leader():
    """A leader's range shrinks so that its mimic joints stay inside their own limits."""
    chain = load_chain(MIMIC_ARM, "base", "tip")
    # elbow is continuous, but elbow_mimic = -0.5 elbow + 0.2 must stay in [-3, 3]
    np.testing.assert_allclose([chain.lower[1], chain.upper[1]], [-5.6, 6.4], atol=1e-12)
    # slide_mimic = 2 slide - 0.05 in [-1, 1] allows [-0.475, 0.525], wider than slide's own
    np.testing.assert_allclose([chain.lower[2], chain.upper[2]], [-0.1, 0.3], atol=1e-15)


def test_mimic_with_leader_outside_chain_raises():
    """A mimic joint whose leader is not in the chain raises ValueError naming both joints."""
    with pytest.raises(ValueError, match="elbow_mimic.*elbow"):
        load_chain(MIMIC_ARM, "l2", "l4")


def test_model_link_transform_matches_yourdfpy_with_mimics():
    """RobotModel.T_link_link equals yourdfpy's transform, mimic joints included."""
    xml = robot(joint("j", "revolute", "a", "b"),
                joint("m0", "revolute", "b", "c", extra='<mimic joint="j" multiplier="0"'
                      ' offset="0.3"/>'),
                joint("m", "revolute", "c", "d", axis="0 1 0",
                      extra='<mimic joint="j" multiplier="-2" offset="0.1"/>'))
    model = RobotModel.load(xml)
    for q in (-0.4, 0.0, 0.3):
        np.testing.assert_allclose(model.T_link_link("a", "d", {"j": q}),
                                   yourdfpy_T(xml, "a", "d", {"j": q}), atol=1e-12)
        np.testing.assert_allclose(model.T_link_link("a", "d", {"j": q}),
                                   load_chain(xml, "a", "d").fk([q]), atol=1e-12)


# ---------------------------------------------------------------------- loading
def test_load_from_path_pathlib_and_text_agree():
    """A URDF given as a path string, a pathlib.Path, or XML text gives the same chain."""
    with open(MIMIC_ARM, encoding="utf-8") as f:
        text = f.read()
    sources = (MIMIC_ARM, pathlib.Path(MIMIC_ARM), text)
    chains = [load_chain(u, "base", "tip") for u in sources]
    q = [0.3, -0.2, 0.1, 0.5]
    for c in chains[1:]:
        assert c.joint_names == chains[0].joint_names
        np.testing.assert_array_equal(c.fk(q), chains[0].fk(q))


FLOATING = robot(joint("float", "floating", "a", "b", limit=""), joint("j", "revolute", "b", "c"),
                 joint("m", "revolute", "c", "d", extra='<mimic joint="j" multiplier="3"/>'))


def test_floating_joint_above_base_is_fine():
    """A floating joint outside the chain (here above the base) does not stop the chain."""
    chain = load_chain(FLOATING, "b", "d")
    assert chain.joint_names == ("j",) and chain.element_names == ("j", "m")
    np.testing.assert_allclose(chain.fk([0.2]), ORIGIN @ rot([0, 0, 1], 0.2) @ ORIGIN
                               @ rot([0, 0, 1], 0.6), atol=1e-14)


def test_urdf_error_is_a_value_error():
    """URDFError subclasses ValueError, so callers can catch either."""
    assert issubclass(URDFError, ValueError)


# ---------------------------------------------------------------------- bad inputs
def test_floating_joint_in_chain_raises_naming_it():
    """A floating joint inside the chain raises ValueError naming the joint."""
    with pytest.raises(ValueError, match="'float' is floating"):
        load_chain(FLOATING, "a", "d")


def test_planar_joint_in_chain_raises():
    """A planar joint inside the chain raises ValueError naming the joint."""
    xml = robot(joint("j", "revolute", "a", "b"), joint("pl", "planar", "b", "c", limit=""))
    with pytest.raises(ValueError, match="pl.*planar"):
        load_chain(xml, "a", "c")


def test_unknown_joint_type_raises():
    """A joint of a type URDF does not define raises ValueError naming the joint."""
    xml = robot(joint("j", "revolute", "a", "b"), joint("weird", "bogus", "b", "c", limit=""))
    with pytest.raises(ValueError, match="weird"):
        load_chain(xml, "a", "c")


def test_unknown_link_raises_listing_links():
    """An unknown base or tip link raises ValueError listing the links the URDF has."""
    xml = robot(joint("j", "revolute", "a", "b"))
    for base, tip in (("nope", "b"), ("a", "nope")):
        with pytest.raises(ValueError) as err:
            load_chain(xml, base, tip)
        msg = str(err.value)
        assert "'nope'" in msg and all(link in msg for link in ("a", "b", "c", "d"))


@pytest.mark.parametrize("empty", ["", "   \n\t", None])
def test_empty_urdf_raises(empty):
    """An empty or blank URDF (or None) raises ValueError saying it is empty."""
    with pytest.raises(ValueError, match="empty"):
        load_chain(empty, "a", "b")


def test_empty_file_raises(tmp_path):
    """An existing but empty URDF file raises ValueError saying it is empty."""
    path = tmp_path / "empty.urdf"
    path.write_text("")
    with pytest.raises(ValueError, match="empty"):
        load_chain(str(path), "a", "b")


@pytest.mark.parametrize("text", [
    "<robot name='t'><link name='a'></robot>",  # unclosed tag
    "<robot",  # truncated
    robot(joint("j", "revolute", "a", "b")).replace("</robot>", ""),  # lxml would recover this
    robot(joint("j", "revolute", "a", "b")).replace("<child", "<!-- <child"),  # open comment
    "<foo/>",  # not a robot
    "<robot name='t'><link name='a'/><joint name='j' type='revolute'><parent link='a'/>"
    "</joint></robot>",  # joint without child
    robot(joint("j", "revolute", "a", "b", origin='<origin xyz="0 0"/>')),  # 2-vector xyz
    robot(joint("j", "revolute", "a", "b", origin='<origin xyz="a b c"/>')),  # not numbers
])
def test_malformed_xml_raises(text):
    """Malformed or non-URDF XML raises ValueError."""
    with pytest.raises(ValueError, match="malformed"):
        load_chain(text, "a", "b")


def test_missing_file_raises():
    """A path to a file that does not exist raises ValueError naming the path."""
    missing = os.path.join(HERE, "urdf", "no_such_robot.urdf")
    with pytest.raises(ValueError, match="not found.*no_such_robot"):
        load_chain(missing, "a", "b")


def test_base_equal_to_tip_raises():
    """base_link == tip_link raises ValueError."""
    with pytest.raises(ValueError, match="must differ"):
        load_chain(MIMIC_ARM, "l2", "l2")


def test_tip_not_below_base_raises():
    """A tip on another branch than the base, or above it, raises ValueError."""
    with pytest.raises(ValueError, match="not below"):
        load_chain(MIMIC_ARM, "side", "tip")  # sibling branch
    with pytest.raises(ValueError, match="not below"):
        load_chain(MIMIC_ARM, "tip", "base")  # reversed
    with pytest.raises(ValueError, match="not below"):
        load_chain(MIMIC_ARM, "l3", "side_mimic")


def test_no_movable_joints_raises():
    """A chain made only of fixed joints raises ValueError."""
    xml = robot(joint("f1", "fixed", "a", "b", limit=""), joint("f2", "fixed", "b", "c", limit=""),
                joint("j", "revolute", "c", "d"))
    with pytest.raises(ValueError, match="no movable joints"):
        load_chain(xml, "a", "c")
    with pytest.raises(ValueError, match="no movable joints"):
        load_chain(MIMIC_ARM, "l6", "tip")


def test_lower_above_upper_raises():
    """A joint whose lower limit is above its upper limit raises ValueError naming the joint."""
    xml = robot(joint("j", "revolute", "a", "b",
                      limit='<limit lower="1" upper="-1" effort="1" velocity="1"/>'))
    loaded = yourdfpy.URDF.load(io.BytesIO(xml.encode()), load_meshes=False)
    assert loaded.joint_map["j"].limit.lower > loaded.joint_map["j"].limit.upper  # accepted
    with pytest.raises(ValueError, match="'j'.*lower"):
        load_chain(xml, "a", "b")


def test_missing_limit_on_revolute_raises():
    """A revolute or prismatic joint without lower/upper limits raises ValueError."""
    for jtype in ("revolute", "prismatic"):
        with pytest.raises(ValueError, match="needs <limit"):
            load_chain(robot(joint("j", jtype, "a", "b", limit="")), "a", "b")
        with pytest.raises(ValueError, match="needs <limit"):
            load_chain(robot(joint("j", jtype, "a", "b", limit='<limit effort="1" '
                                        'velocity="1"/>')), "a", "b")


@pytest.mark.filterwarnings("ignore:invalid value encountered:RuntimeWarning")
@pytest.mark.parametrize("origin", ['<origin xyz="nan 0 0"/>',
                                    '<origin xyz="0 0 0" rpy="0 nan 0"/>',
                                    '<origin xyz="inf 0 0"/>'])
def test_nan_in_origin_raises(origin):
    """A NaN or inf in an <origin> raises ValueError, though yourdfpy accepts it silently."""
    xml = robot(joint("j", "revolute", "a", "b", origin=origin))
    loaded = yourdfpy.URDF.load(io.BytesIO(xml.encode()), load_meshes=False)
    assert not np.all(np.isfinite(loaded.joint_map["j"].origin))  # yourdfpy keeps the NaN
    with pytest.raises(ValueError, match="'j'.*NaN"):
        load_chain(xml, "a", "b")


@pytest.mark.parametrize("axis", ["0 0 0", "nan 0 1"])
def test_bad_axis_raises(axis):
    """A zero or NaN joint axis raises ValueError naming the joint."""
    with pytest.raises(ValueError, match="'j'.*axis"):
        load_chain(robot(joint("j", "revolute", "a", "b", axis=axis)), "a", "b")


def test_nan_limit_raises():
    """A NaN joint limit raises ValueError."""
    xml = robot(joint("j", "revolute", "a", "b",
                      limit='<limit lower="nan" upper="1" effort="1" velocity="1"/>'))
    with pytest.raises(ValueError, match="'j'"):
        load_chain(xml, "a", "b")
