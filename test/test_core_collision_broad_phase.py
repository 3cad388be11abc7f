"""The compiled proxy clearance's broad phase: what it measures and what it skips, by
exact counts on a hand-built robot of spheres (whose proxies are the spheres themselves);
the same minimum as the numpy form on every pair; the near pairs of the exact check."""

import numpy as np
import pytest

from blind_search_ik.core.collision.bodies import Bodies
from blind_search_ik.core.collision.clearance import ProxyClearance
from blind_search_ik.core.collision.compiled import clearance_counts, near_groups
from blind_search_ik.core.collision.geometry import load_geometry
from blind_search_ik.core.collision.kernels import group_keys, pack
from blind_search_ik.core.collision.scene import load_obstacles
from collision_helpers import ARM4_SCENE, arm4_checker

MARGIN = 0.01
_SPHERE = '<collision><origin xyz="{} 0 0"/><geometry><sphere radius="0.05"/></geometry>' \
    '</collision>'
# link a: spheres (r 0.05) at x = 0, 0.1, 0.2 of its frame, sliding along x (joint ja);
# link b: spheres at x = 0, 0.1 of its frame, 0.5 + jb along x from a's frame
SLIDES = f"""<robot name="slides">
  <link name="base"/>
  <link name="a">{_SPHERE.format(0)}{_SPHERE.format(0.1)}{_SPHERE.format(0.2)}</link>
  <link name="b">{_SPHERE.format(0)}{_SPHERE.format(0.1)}</link>
  <joint name="ja" type="prismatic"><parent link="base"/><child link="a"/>
    <axis xyz="1 0 0"/><limit lower="-1" upper="1" effort="1" velocity="1"/></joint>
  <joint name="jb" type="prismatic"><parent link="a"/><child link="b"/>
    <origin xyz="0.5 0 0"/><axis xyz="1 0 0"/>
    <limit lower="-1" upper="1" effort="1" velocity="1"/></joint>
</robot>"""
FAR = {"far": {"type": "box", "size": [0.2, 0.2, 0.2], "xyz": [10, 0, 0]}}


def _slides(post_xyz):
    g = load_geometry(SLIDES)
    chain = g.model.chain("base", "b")
    obstacles = load_obstacles(dict(FAR, post={"type": "sphere", "radius": 0.05,
                                               "xyz": post_xyz}))
    proxy = ProxyClearance(Bodies(g.model, chain, ["a", "b"]), g.shapes, [("a", "b")],
                           obstacles, MARGIN)
    return proxy, chain


def _counts(proxy, chain, q, cutoff=np.inf):
    T = chain.fk_links(np.array([q], dtype=float))[0]
    d, counts = clearance_counts(T, pack(proxy, chain), cutoff)
    return d, counts.tolist()


def test_the_groups_are_the_link_pair_and_each_body_against_each_obstacle():
    proxy, chain = _slides([0.35, 1.0, 0.0])
    assert group_keys(proxy, chain) == [
        ("pair", ("a", "b")), ("obstacle", ("a", 0)), ("obstacle", ("a", 1)),
        ("obstacle", ("b", 0)), ("obstacle", ("b", 1))]


def test_the_closest_group_is_measured_and_the_far_obstacles_are_skipped():
    proxy, chain = _slides([0.35, 1.0, 0.0])
    # b's spheres at x = 0.5, 0.6: a's sphere at 0.2 to b's at 0.5, 0.2 apart; each of a's
    # spheres comes closer than the one before, so all 3 x 2 pairs are measured; the post
    # (at least 0.83 from a's bounding sphere) and the far box are skipped whole
    d, counts = _counts(proxy, chain, [0.0, 0.0])
    assert d == pytest.approx(0.2 - MARGIN, abs=1e-12)
    assert counts == [6, 0, 1]  # sphere pairs, sphere-obstacle distances, groups
    assert proxy.clearance(np.array([[0.0, 0.0]]))[0] == pytest.approx(d, abs=1e-12)


def test_the_spheres_of_a_link_farther_than_the_best_from_the_other_are_skipped():
    proxy, chain = _slides([0.35, 1.0, 0.0])
    # b's spheres at x = -0.4, -0.3: a's first sphere gives 0.2 (to b's at -0.3); a's
    # spheres at 0.1 and 0.2 are at least 0.3 from b's bounding sphere: 2 pairs of 6
    d, counts = _counts(proxy, chain, [0.0, -0.9])
    assert d == pytest.approx(0.2 - MARGIN, abs=1e-12)
    assert counts == [2, 0, 1]
    assert proxy.clearance(np.array([[0.0, -0.9]]))[0] == pytest.approx(d, abs=1e-12)


def test_with_the_margin_as_cutoff_nothing_beyond_it_is_measured():
    proxy, chain = _slides([0.35, 1.0, 0.0])
    d, counts = _counts(proxy, chain, [0.0, 0.0], cutoff=MARGIN)
    assert counts == [0, 0, 0] and d == np.inf  # nothing measured: at least cutoff - margin


def test_an_obstacle_touching_a_link_is_measured_on_that_link_only():
    # the post (r 0.05) at (0.2, 0.08, 0) overlaps a's sphere at x = 0.2 by 0.02; a's
    # bounding sphere is the nearest group, its 3 spheres measured; the link pair (its
    # bound 0.2) and b against the post (bound 0.209) cannot beat -0.02
    proxy, chain = _slides([0.2, 0.08, 0.0])
    for cutoff in (np.inf, MARGIN):
        d, counts = _counts(proxy, chain, [0.0, 0.0], cutoff)
        assert d == pytest.approx(-0.02 - MARGIN, abs=1e-12)
        assert counts == [0, 3, 1]
    T = chain.fk_links(np.zeros((1, 2)))[0]
    flags = np.zeros(5, dtype=np.bool_)
    near_groups(T, pack(proxy, chain), MARGIN, flags)
    assert flags.tolist() == [False, False, True, False, False]
    near_groups(T, pack(proxy, chain), 0.25, flags)  # the pair 0.2, b and the post 0.21
    assert flags.tolist() == [True, False, True, False, True]
    assert proxy.near_pairs(np.zeros(2), 0.25) == ([("a", "b")], [("a", 1), ("b", 1)])


@pytest.fixture(scope="module")
def arm():
    ball = {"type": "sphere", "radius": 0.1, "xyz": [0.3, 0.4, 0.6]}
    scene = {"table": ARM4_SCENE["table"], "bin": ARM4_SCENE["bin"], "ball": ball,
             "floor": ARM4_SCENE["floor"]}  # this order: the obstacles' indices
    return arm4_checker(MARGIN, scene)


def test_on_an_arm_the_broad_phase_gives_every_pairs_minimum_with_less_work(arm):
    checker, chain = arm
    proxy = checker.proxy
    q = np.random.default_rng(11).uniform(chain.lower, chain.upper, (300, chain.n))
    T = chain.fk_links(q)
    params = pack(proxy, chain)
    full = proxy.clearance(q)
    got, work = zip(*(clearance_counts(np.ascontiguousarray(t), params) for t in T))
    np.testing.assert_allclose(got, full, atol=1e-12)
    work = np.array(work)
    assert np.all(work[:, 0] <= len(proxy.ia)) and np.all(work[:, 1] <= len(proxy.so_s))
    assert work[:, :2].sum() < 0.5 * len(q) * (len(proxy.ia) + len(proxy.so_s))
    cut = np.array([clearance_counts(np.ascontiguousarray(t), params, MARGIN)[0] for t in T])
    near = full < 0.0  # closer than the margin: the term's form is exact there
    assert 20 <= near.sum() <= 280
    np.testing.assert_allclose(cut[near], full[near], atol=1e-12)
    assert np.all(cut[~near] >= 0.0)


@pytest.mark.parametrize("below", [0.0, MARGIN, 0.05, 0.2])
def test_the_compiled_near_pairs_are_those_of_every_sphere_pair(arm, below):
    checker, chain = arm
    proxy = checker.proxy
    q = np.random.default_rng(12).uniform(chain.lower, chain.upper, (120, chain.n))
    got = [proxy.near_pairs(x, below) for x in q]
    assert got == [proxy.near_pairs_all(x, below) for x in q]
    assert sum(bool(p or o) for p, o in got) >= 10
