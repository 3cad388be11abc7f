"""The proxy clearance against closed forms and against the exact check (coal); the
numba form against the numpy one; the proxies never above the exact distance."""

import numpy as np
import pytest

from blind_search_ik.core.collision.checker import CollisionChecker
from blind_search_ik.core.collision.compiled import clearance_batch
from blind_search_ik.core.collision.geometry import load_geometry
from blind_search_ik.core.collision.kernels import pack
from blind_search_ik.core.collision.scene import load_obstacles
from collision_helpers import ARM4_SCENE, PROBE, arm4_checker, mesh_cube_checker, \
    urdf_with_mesh, write_binary_stl

MARGIN = 0.01
SCENE = {"ball": {"type": "sphere", "radius": 0.2, "xyz": [0.5, 0, 0]},
         "crate": {"type": "box", "size": [0.4, 0.4, 0.4], "xyz": [0, 1, 0],
                   "rpy": [0, 0, 0.3]},
         "drum": {"type": "cylinder", "radius": 0.1, "length": 0.6, "xyz": [0.5, 1.5, 0],
                  "rpy": [np.pi / 2, 0, 0]},
         "floor": {"type": "plane", "xyz": [0, 0, -0.6]}}


@pytest.fixture(scope="module")
def probe():
    g = load_geometry(PROBE)
    chain = g.model.chain("base", "probe")
    return CollisionChecker(g, chain, MARGIN, load_obstacles(SCENE)), chain


def _closed_form(p):
    """Distances of the probe sphere (r 0.05 at p) to the pillar and each obstacle."""
    c, s = np.cos(-0.3), np.sin(-0.3)
    local = np.array([[c, -s, 0], [s, c, 0], [0, 0, 1]]) @ (p - [0, 1, 0])
    d = np.abs(local) - 0.2
    box = np.linalg.norm(np.maximum(d, 0)) + min(d.max(), 0)
    axial, radial = p[1] - 1.5, np.hypot(p[0] - 0.5, p[2])
    dc = np.array([radial - 0.1, abs(axial) - 0.3])
    drum = np.linalg.norm(np.maximum(dc, 0)) + min(dc.max(), 0)
    return {"pillar": np.linalg.norm(p - [-0.5, 0, 0]) - 0.15,
            "ball": np.linalg.norm(p - [0.5, 0, 0]) - 0.25, "crate": box - 0.05,
            "drum": drum - 0.05, "floor": p[2] + 0.6 - 0.05}


def test_the_pillar_probe_pair_is_the_one_checked_pair(probe):
    checker, _ = probe
    assert checker.pairs.checked == [("pillar", "probe")]
    assert checker.pairs.disabled == {}


def test_clearance_matches_the_closed_forms(probe):
    checker, _ = probe
    q = np.random.default_rng(0).uniform([-1, -1, -1], [1, 2, 1], (300, 3))
    expected = np.array([min(_closed_form(p).values()) for p in q]) - MARGIN
    np.testing.assert_allclose(checker.clearance(q), expected, atol=1e-12)
    # by hand: above the pillar; off the crate's turned face, outside and inside
    np.testing.assert_allclose(checker.clearance(np.array([[-0.5, 0.0, 0.3]])),
                               [0.3 - 0.15 - MARGIN], atol=1e-12)
    face = np.array([-np.sin(0.3), np.cos(0.3), 0.0])
    np.testing.assert_allclose(checker.clearance(np.array([[0, 1, 0] + 0.4 * face])),
                               [0.2 - 0.05 - MARGIN], atol=1e-12)
    np.testing.assert_allclose(checker.clearance(np.array([[0, 1, 0] + 0.05 * face])),
                               [-0.15 - 0.05 - MARGIN], atol=1e-12)


def test_the_exact_check_matches_the_closed_forms_and_names_the_pair(probe):
    checker, _ = probe
    for p in np.random.default_rng(1).uniform([-1, -1, -1], [1, 2, 1], (60, 3)):
        forms = _closed_form(p)
        name = min(forms, key=forms.get)
        verdict = checker.verify(p)
        assert verdict.distance == pytest.approx(forms[name], abs=1e-6)
        assert {verdict.body_a, verdict.body_b} == {"probe", name}
        assert verdict.ok == (forms[name] >= MARGIN)
    bad = checker.verify(np.array([0, 1, 0]) + 0.05 * np.array([-np.sin(0.3), np.cos(0.3), 0]))
    assert not bad.ok and bad.reason == ("collision: probe and crate at -0.2000 m "
                                         "(collision_margin 0.0100 m)")


def test_the_numba_form_equals_the_numpy_form(probe):
    checker, chain = probe
    q = np.random.default_rng(2).uniform([-1, -1, -1], [1, 2, 1], (200, 3))
    np.testing.assert_allclose(clearance_batch(chain.fk_links(q), pack(checker.proxy, chain)),
                               checker.clearance(q), atol=1e-12)


@pytest.fixture(scope="module")
def arm():
    return arm4_checker(MARGIN, ARM4_SCENE)


def test_arm_proxies_are_never_above_the_exact_distance(arm):
    checker, chain = arm
    q = np.random.default_rng(4).uniform(chain.lower, chain.upper, (150, chain.n))
    proxy = checker.clearance(q) + MARGIN
    exact = np.array([checker.verify(x).distance for x in q])
    clear = exact > 0
    assert clear.sum() >= 30 and (~clear).sum() >= 10
    assert np.all(proxy[clear] <= exact[clear] + 1e-9)
    assert np.all(proxy[~clear] <= 1e-9)  # every exact contact is a proxy contact
    np.testing.assert_allclose(clearance_batch(chain.fk_links(q), pack(checker.proxy, chain)),
                               checker.clearance(q), atol=1e-12)


def test_a_mesh_link_is_checked_exactly_against_a_box(tmp_path):
    checker, chain = mesh_cube_checker(tmp_path, [0.5, 0, 0.5], 0.0)
    # the mesh cube (edge 0.2) at (0, 0, 0.5) turning about z; face to face 0.3 at q = 0,
    # its edge toward the wall at 45 degrees: 0.4 - 0.1 * sqrt(2)
    assert checker.verify(np.array([0.0])).distance == pytest.approx(0.3, abs=1e-6)  # float32 STL
    assert checker.verify(np.array([np.pi / 4])).distance == \
        pytest.approx(0.4 - 0.1 * np.sqrt(2), abs=1e-6)
    assert checker.clearance(np.array([[0.0], [np.pi / 4]]))[0] <= 0.3


def test_the_exact_violation_on_the_proxies_near_pairs_is_coals_over_all_pairs(arm):
    checker, chain = arm
    q = np.random.default_rng(6).uniform(chain.lower, chain.upper, (120, chain.n))
    got = np.array([checker.exact_violation(x) for x in q])
    full = np.array([max(0.0, MARGIN - checker.verify(x).distance) for x in q])
    assert (full > 0).sum() >= 10 and (full == 0).sum() >= 10
    np.testing.assert_allclose(got, full, atol=1e-12)
    for margin in (0.0, 0.05):
        np.testing.assert_allclose(
            [checker.exact_violation(x, margin) for x in q[:40]],
            [max(0.0, margin - checker.verify(x).distance) for x in q[:40]], atol=1e-12)


CUBE_SLIDER = """<robot name="cube_slider">
  <link name="base"/>
  <link name="cube"><collision><geometry><box size="0.1 0.1 0.1"/></geometry></collision>
  </link>
  <joint name="x" type="prismatic"><parent link="base"/><child link="cube"/>
    <axis xyz="1 0 0"/><limit lower="-1" upper="1" effort="1" velocity="1"/></joint>
</robot>"""


def _calls(exact):
    return exact.tests, exact.distances, exact.bounds, exact.kept_hits


def test_coal_measures_only_the_pairs_it_cannot_prove_beyond_the_margin():
    g = load_geometry(CUBE_SLIDER)
    chain = g.model.chain("base", "cube")
    wall = load_obstacles({"wall": {"type": "box", "size": [0.1, 0.1, 0.1],
                                    "xyz": [0.2, 0, 0]}})
    checker = CollisionChecker(g, chain, MARGIN, wall)
    exact = checker.exact
    # the cube at x, the wall's face at 0.15: exactly 0.1 - x apart; the cube's proxy is
    # one sphere of radius sqrt(3) * 0.05 at x, 0.15 - x - 0.0866 from the wall. Calls:
    # (collision tests, distances, primitive or hull distances, kept distances used)
    for x, violation, calls in ((-0.2, 0.0, (0, 0, 0, 0)),    # the proxies clear it
                                (0.06, 0.0, (0, 0, 1, 0)),    # 0.04 apart: kept
                                (0.095, 0.005, (0, 0, 1, 0)),  # 0.005: 0.035 from the kept
                                (0.065, 0.0, (0, 0, 0, 1))):  # 0.005 from the kept: apart
        before = _calls(exact)
        assert checker.exact_violation(np.array([x])) == pytest.approx(violation, abs=1e-9)
        assert tuple(np.subtract(_calls(exact), before)) == calls
        assert checker.verify(np.array([x])).distance == pytest.approx(0.1 - x, abs=1e-9)


def test_a_mesh_is_tested_on_its_convex_hull_before_its_triangles(tmp_path):
    checker, chain = mesh_cube_checker(tmp_path, [0.33, 0, 0.5], MARGIN)
    exact = checker.exact
    # the mesh cube (edge 0.2) at (0, 0, 0.5) turning about z, the wall's face at x = 0.23:
    # 0.13 apart face to face, its edge 0.23 - 0.1 * sqrt(2) = 0.0886 away at 45 degrees
    for q, distance in ((0.0, 0.13), (np.pi / 4, 0.23 - 0.1 * np.sqrt(2))):
        assert checker.proxy.near_pairs(np.array([q]), 0.2) == ([], [("arm", 0)])
        before = _calls(exact)  # within 0.2: the hull, the triangles' test, their distance
        assert exact.closest(np.array([q]), [], [("arm", 0)], below=0.2)[0] == \
            pytest.approx(distance, abs=1e-6)
        assert tuple(np.subtract(_calls(exact), before)) == (1, 1, 1, 0)
        before = _calls(exact)  # beyond 0.05: the hull's distance decides, and is kept
        assert exact.closest(np.array([q]), [], [("arm", 0)], below=0.05)[0] == np.inf
        assert tuple(np.subtract(_calls(exact), before)) == (0, 0, 1, 0)
    # 0.01 rad on: no point of the cube (radius 0.173) moves 2 mm, the kept 0.0886 holds
    before = _calls(exact)
    assert exact.closest(np.array([np.pi / 4 + 0.01]), [], [("arm", 0)], below=0.05)[0] == \
        np.inf
    assert tuple(np.subtract(_calls(exact), before)) == (0, 0, 0, 1)


def test_the_check_within_the_margin_gives_the_full_checks_verdict(arm):
    checker, chain = arm
    exact = checker.exact
    q = np.random.default_rng(13).uniform(chain.lower, chain.upper, (150, chain.n))
    counts = [exact.distances]
    full = [checker.verify(x) for x in q]
    counts.append(exact.distances)
    within = [checker.verify_within(x) for x in q]
    counts.append(exact.distances)
    assert counts[2] - counts[1] < 0.5 * (counts[1] - counts[0])  # under half the distances
    assert sum(not v.ok for v in full) >= 10 and sum(v.ok for v in full) >= 10
    for f, w in zip(full, within):
        assert w.ok == f.ok
        if not f.ok:  # too close: the same pair and distance
            assert (w.body_a, w.body_b) == (f.body_a, f.body_b)
            assert w.distance == pytest.approx(f.distance, abs=1e-9)
        else:
            assert w.distance == np.inf or w.distance >= MARGIN
    wide = [checker.verify_within(x, 0.05) for x in q]
    for f, w in zip(full, wide):
        assert (w.distance == pytest.approx(f.distance, abs=1e-9)) if f.distance < 0.05 \
            else w.distance >= 0.05
    with pytest.raises(ValueError, match="at least collision_margin"):
        checker.verify_within(q[0], 0.5 * MARGIN)


def test_a_flat_mesh_without_a_hull_is_checked_on_its_triangles(tmp_path):
    triangle = np.array([[-0.1, -0.1, 0.0], [0.1, -0.1, 0.0], [0.0, 0.1, 0.0]])
    write_binary_stl(tmp_path / "flat.stl", triangle, np.array([[0, 1, 2]]))
    g = load_geometry(urdf_with_mesh("flat.stl"), mesh_path=[tmp_path], ament_prefix_path="")
    chain = g.model.chain("base", "arm")
    # the triangle at z = 0.5 turning about z; the box's top face 0.005 below it
    box = load_obstacles({"box": {"type": "box", "size": [0.4, 0.4, 0.2],
                                  "xyz": [0.0, 0.0, 0.395]}})
    checker = CollisionChecker(g, chain, MARGIN, box)
    for q in (0.0, 0.7):
        full, within = checker.verify(np.array([q])), checker.verify_within(np.array([q]))
        assert full.distance == pytest.approx(0.005, abs=1e-6)  # float32 STL
        assert (within.ok, within.distance) == (full.ok, pytest.approx(full.distance))
        assert not within.ok and (within.body_a, within.body_b) == ("arm", "box")
