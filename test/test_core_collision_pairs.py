"""Pair selection on the 4-joint fixture: adjacent, always and never pairs (MoveIt Setup
Assistant's rules), the SRDF's pairs, and the cache per model."""

import itertools

import numpy as np
import pytest

from blind_search_ik.core.collision import pairs as pairs_module
from blind_search_ik.core.collision.bodies import Bodies
from blind_search_ik.core.collision.exact import ExactChecker
from blind_search_ik.core.collision.geometry import load_geometry
from blind_search_ik.core.collision.pairs import parse_srdf_disabled, select_pairs
from collision_helpers import ARM4, ARM4_POSITIONS

ADJACENT = {("base_link", "sensor_mount"), ("base_link", "link1"), ("link1", "link2"),
            ("cable", "link2"), ("link2", "link3"), ("link3", "link4"), ("link4", "tool"),
            ("base_link", "post"), ("base_link", "camera")}
ALWAYS = {("cable", "link1"), ("link1", "sensor_mount")}
SRDF = """<?xml version="1.0"?>
<robot name="arm4_collision">
  <disable_collisions link1="post" link2="link2" reason="User"/>
  <disable_collisions link1="link1" link2="link4" reason="Never"/>
</robot>"""


@pytest.fixture(scope="module")
def arm():
    g = load_geometry(ARM4)
    return g, g.model.chain("base_link", "tool")


def _by_reason(selection, reason):
    return {p for p, r in selection.disabled.items() if r == reason}


def test_adjacent_always_and_never_pairs(arm):
    g, chain = arm
    sel = select_pairs(g, chain, ARM4_POSITIONS, n_samples=4000)
    assert _by_reason(sel, "adjacent") == ADJACENT
    assert _by_reason(sel, "always") == ALWAYS
    every = set(itertools.combinations(sorted(g.shapes), 2))
    assert len(every) == 45
    assert set(sel.checked) | set(sel.disabled) == every
    assert not set(sel.checked) & set(sel.disabled)
    assert sel.checked == sorted(sel.checked)
    assert sel.reasons() == {"adjacent": 9, "always": 2, "never": 45 - 11 - len(sel.checked)}
    # the static links never move against each other: never
    assert {("camera", "post"), ("post", "sensor_mount"), ("camera", "sensor_mount")} <= \
        _by_reason(sel, "never")
    assert ("link3", "post") in sel.checked and ("link4", "post") in sel.checked


def test_sampled_pairs_hold_on_a_fresh_sample_with_the_exact_check(arm):
    g, chain = arm
    sel = select_pairs(g, chain, ARM4_POSITIONS, n_samples=4000)
    bodies = Bodies(g.model, chain, sorted(g.shapes), ARM4_POSITIONS)
    exact = ExactChecker(bodies, g.shapes, [])
    never, always = sorted(_by_reason(sel, "never")), sorted(ALWAYS)
    q = np.random.default_rng(99).uniform(chain.lower, chain.upper, (150, chain.n))
    for qk in q:
        assert exact.colliding_pairs(qk, *zip(*never)) == []
        assert exact.colliding_pairs(qk, *zip(*always)) == always


def test_srdf_pairs_replace_the_sampled_ones(arm, tmp_path):
    g, chain = arm
    path = tmp_path / "arm4.srdf"
    path.write_text(SRDF)
    for srdf in (SRDF, str(path)):
        sel = select_pairs(g, chain, ARM4_POSITIONS, srdf=srdf, n_samples=100)
        assert _by_reason(sel, "srdf") == {("link2", "post"), ("link1", "link4")}
        assert sel.reasons() == {"adjacent": 9, "srdf": 2}
        assert len(sel.checked) == 45 - 11


def test_an_srdf_naming_an_unknown_link_is_refused(arm):
    g, _ = arm
    bad = SRDF.replace('link1="post"', 'link1="gripper"')
    with pytest.raises(ValueError, match="SRDF disable_collisions link1='gripper': not a link"):
        parse_srdf_disabled(bad, g.model.links)
    with pytest.raises(ValueError, match="malformed SRDF XML"):
        parse_srdf_disabled("<robot><disable_collisions", g.model.links)


def test_the_selection_is_cached_per_model_in_memory_and_on_disk(arm, tmp_path, monkeypatch):
    g, chain = arm
    first = select_pairs(g, chain, ARM4_POSITIONS, n_samples=300, seed=7, cache_dir=tmp_path)
    files = list(tmp_path.glob("collision_pairs_*.json"))
    assert len(files) == 1

    def refuse(*args):
        raise AssertionError("sampled again")

    monkeypatch.setattr(pairs_module, "_select", refuse)
    again = select_pairs(g, chain, ARM4_POSITIONS, n_samples=300, seed=7, cache_dir=tmp_path)
    assert again.checked == first.checked and again.disabled == first.disabled
    monkeypatch.setattr(pairs_module, "_CACHE", {})
    loaded = select_pairs(g, chain, ARM4_POSITIONS, n_samples=300, seed=7, cache_dir=tmp_path)
    assert loaded.checked == first.checked and loaded.disabled == first.disabled
    with pytest.raises(AssertionError, match="sampled again"):  # another model: sampled
        other = load_geometry(open(ARM4, encoding="utf-8").read().replace('radius="0.04"',
                                                                         'radius="0.045"'))
        select_pairs(other, other.model.chain("base_link", "tool"), ARM4_POSITIONS,
                     n_samples=300, seed=7, cache_dir=tmp_path)
