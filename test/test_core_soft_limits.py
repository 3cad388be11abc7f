"""``<safety_controller>`` soft limits narrow a joint's range: the search, the clamp and
the limit checks all read ``chain.lower/upper``.

The fixture is a planar two-link arm (both axes z, links 0.5 m and 0.4 m; a mimic of the
second joint rolls the tip about the second link) built here as inline URDF; its two
position-only answers (elbow up and elbow down) have a closed form.
Every solve is bounded by iterations (UNTIMED).
"""

import math
import re

import numpy as np
import pytest

from blind_search_ik import BlindSearchSolver, load_chain, load_robot
from blind_search_ik.core.robots import robot_urdf
from blind_search_ik.core.search import far as far_module
from blind_search_ik.core.urdf import URDFError
from core_helpers import POS_TOL, assert_within_limits, untimed

L1, L2 = 0.5, 0.4


def arm(j1="", j2="", kind1="revolute", follower=""):
    """The planar 2-link arm; ``j1``/``j2``: extra XML inside each joint (a
    ``<safety_controller>``); ``kind1``: j1's type; ``follower``: extra XML inside the mimic
    joint ``m2``, which follows j2 one to one about the second link's own (x) axis (it
    turns the tip about that link, leaving the tip's position as the two links set it)."""
    limit1 = "" if kind1 == "continuous" else \
        '<limit lower="-3.0" upper="3.0" effort="1" velocity="2"/>'
    return f"""<robot name="arm">
  <link name="base"/><link name="l1"/><link name="l2"/><link name="tip"/><link name="side"/>
  <joint name="j1" type="{kind1}"><parent link="base"/><child link="l1"/>
    <axis xyz="0 0 1"/>{limit1}{j1}</joint>
  <joint name="j2" type="revolute"><parent link="l1"/><child link="l2"/>
    <origin xyz="{L1} 0 0"/><axis xyz="0 0 1"/>
    <limit lower="-3.0" upper="3.0" effort="1" velocity="2"/>{j2}</joint>
  <joint name="m2" type="revolute"><parent link="l2"/><child link="side"/>
    <axis xyz="1 0 0"/><limit lower="-3.0" upper="3.0" effort="1" velocity="2"/>
    <mimic joint="j2" multiplier="1" offset="0"/>{follower}</joint>
  <joint name="tool" type="fixed"><parent link="side"/><child link="tip"/>
    <origin xyz="{L2} 0 0"/></joint>
</robot>"""


def soft(lower=None, upper=None):
    """A ``<safety_controller>`` element with the soft limits that are not None."""
    attrs = "".join(f' {name}="{v}"' for name, v in (("soft_lower_limit", lower),
                                                      ("soft_upper_limit", upper))
                    if v is not None)
    return f'<safety_controller{attrs} k_position="10" k_velocity="1"/>'


def branches(x, y):
    """Both closed-form answers ``(q1, q2)`` of the planar arm reaching ``(x, y)``."""
    c2 = (x * x + y * y - L1 * L1 - L2 * L2) / (2 * L1 * L2)
    out = []
    for q2 in (math.acos(c2), -math.acos(c2)):
        q1 = math.atan2(y, x) - math.atan2(L2 * math.sin(q2), L1 + L2 * math.cos(q2))
        out.append(np.array([q1, q2]))
    return out


def test_soft_limits_narrow_the_range_on_each_side_given():
    chain = load_chain(arm(j1=soft(-1.0, 2.5), j2=soft(upper=0.7)), "base", "tip")
    np.testing.assert_array_equal(chain.lower, [-1.0, -3.0])
    np.testing.assert_array_equal(chain.upper, [2.5, 0.7])
    np.testing.assert_array_equal(chain.clamp(np.array([-2.0, 1.0])), [-1.0, 0.7])


def test_soft_limits_wider_than_the_limits_change_nothing():
    chain = load_chain(arm(j1=soft(-5.0, 5.0), j2=soft()), "base", "tip")
    np.testing.assert_array_equal(chain.lower, [-3.0, -3.0])
    np.testing.assert_array_equal(chain.upper, [3.0, 3.0])


def test_a_continuous_joint_with_soft_limits_has_them_as_its_range():
    plain = load_chain(arm(kind1="continuous"), "base", "tip")
    assert far_module.continuous_joints(plain).tolist() == [True, False]
    chain = load_chain(arm(kind1="continuous", j1=soft(-0.5, 4.0)), "base", "tip")
    np.testing.assert_array_equal(chain.lower, [-0.5, -3.0])
    np.testing.assert_array_equal(chain.upper, [4.0, 3.0])
    assert not far_module.continuous_joints(chain).any()


def test_a_follower_s_soft_limits_narrow_its_leader():
    """m2 = j2 with m2's soft range [-0.2, 0.4]: j2's range becomes that; and j2's own
    soft range is what the follower's limits narrow further."""
    chain = load_chain(arm(follower=soft(-0.2, 0.4)), "base", "tip")
    np.testing.assert_array_equal([chain.lower[1], chain.upper[1]], [-0.2, 0.4])
    chain = load_chain(arm(j2=soft(0.1, 2.0), follower=soft(-0.2, 0.4)), "base", "tip")
    np.testing.assert_array_equal([chain.lower[1], chain.upper[1]], [0.1, 0.4])


@pytest.mark.parametrize("xml, name", [(dict(j1=soft(2.0, 1.0)), "j1"),
                                       (dict(j2=soft(3.5)), "j2"),
                                       (dict(j2=soft(upper=-3.2)), "j2"),
                                       (dict(follower=soft(3.5, 4.0)), "m2")])
def test_an_empty_soft_range_raises_naming_the_joint(xml, name):
    with pytest.raises(URDFError, match=f"joint '{name}'.*soft limits"):
        load_chain(arm(**xml), "base", "tip")


def test_a_follower_whose_soft_range_misses_its_leader_s_soft_range_raises():
    """m2 in [2.0, 2.5] needs j2 there, but j2's soft range is [0, 1]: no range is left."""
    with pytest.raises(URDFError, match="mimic joint 'm2'.*leader 'j2'"):
        load_chain(arm(j2=soft(0.0, 1.0), follower=soft(2.0, 2.5)), "base", "tip")


def test_a_non_finite_soft_limit_raises_naming_the_joint():
    with pytest.raises(URDFError, match="joint 'j1'.*soft_lower_limit.*finite"):
        load_chain(arm(j1=soft("nan", 1.0)), "base", "tip")


@pytest.mark.parametrize("kernel", ["numba", "numpy"])
def test_a_solve_answers_inside_the_soft_range(kernel):
    """Position only, target from q = (1.0, 0.8): from the seed (0.9, 0.9) the answer
    without soft limits is that elbow-up branch; j1's soft range [1.2, 2.5] excludes it, and
    the answer is the other closed-form branch (q1 = 1.706...), the seed clamped to 1.2."""
    cfg = untimed(kernel=kernel, position_only=True, max_iterations=3000)
    q_true = np.array([1.0, 0.8])
    hard = load_chain(arm(), "base", "tip")
    T = hard.fk(q_true)
    up, down = branches(T[0, 3], T[1, 3])
    np.testing.assert_allclose(up, q_true, atol=1e-12)
    seed = np.array([0.9, 0.9])
    r = BlindSearchSolver(hard, cfg).solve(T, seed)
    assert r.success and not r.seed_clamped
    np.testing.assert_allclose(r.q, up, atol=1e-3)

    chain = load_chain(arm(j1=soft(1.2, 2.5)), "base", "tip")
    r = BlindSearchSolver(chain, cfg).solve(T, seed)
    assert r.success, r.reason
    assert r.seed_clamped  # 0.9 is below the soft lower limit 1.2
    assert_within_limits(chain, r.q)
    assert 1.2 <= r.q[0] <= 2.5
    np.testing.assert_allclose(r.q, down, atol=1e-3)
    assert np.linalg.norm(chain.fk(r.q)[:3, 3] - T[:3, 3]) <= POS_TOL


@pytest.mark.parametrize("kernel", ["numba", "numpy"])
def test_a_solve_with_no_answer_inside_the_soft_range_fails_inside_it(kernel):
    """The whole pose of q = (1.0, 0.8) has the one answer q (in [-3, 3]^2), outside j1's
    soft range [1.2, 2.5]: the solve fails, and its best joints stay in the soft range."""
    cfg = untimed(kernel=kernel, restarts=3, max_iterations=2000)
    chain = load_chain(arm(j1=soft(1.2, 2.5)), "base", "tip")
    T = load_chain(arm(), "base", "tip").fk(np.array([1.0, 0.8]))
    r = BlindSearchSolver(chain, cfg).solve(T, np.array([0.9, 0.9]))
    assert not r.success
    assert_within_limits(chain, r.q)
    assert r.q[0] >= 1.2


def test_bundled_robots_without_safety_controller_keep_their_limits():
    """ur5 (no <safety_controller>): the chain's limits are the <limit> attributes of its
    URDF text, read here with a regular expression."""
    text = robot_urdf("ur5")
    assert "safety_controller" not in text
    chain, _ = load_robot("ur5")
    for i, name in enumerate(chain.joint_names):
        joint = re.search(rf'<joint name="{name}".*?</joint>', text, re.S).group(0)
        lo, hi = re.search(r'lower="([^"]+)" upper="([^"]+)"', joint).groups()
        assert (chain.lower[i], chain.upper[i]) == (float(lo), float(hi))
