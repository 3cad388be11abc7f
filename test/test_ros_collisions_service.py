"""compute_ik's ``avoid_collisions`` on a node that checks collisions: true (the default, and
what a request that leaves it unset gets) keeps the margin or answers GOAL_IN_COLLISION naming
the pair and its distance; false answers collision-blind. Every answer is checked with an
independent exact check (coal, built here), not the node's checker."""

import re

import numpy as np
import pytest

from blind_search_ik.app import outcomes as oc
from core_helpers import ETOL
from ros_collision_helpers import (IN_TABLE, MARGIN, POINT, SCENE,  # noqa: F401
                                   _clearance_kernels_compiled, _interfaces, coal_check,
                                   position_term, tip_of)


def test_the_field_defaults_to_true():
    from blind_search_ik_interfaces.srv import ComputeIK

    assert ComputeIK.Request().avoid_collisions is True


def test_false_is_collision_blind_and_true_keeps_the_margin(rig, coal_check):
    """Over the table, from the same seed: false gives the collision-blind answer, which puts
    link3 in the table (the same answer as a node with check_collisions false); true, and the
    field left unset, give an answer that keeps the margin."""
    r = rig(**SCENE)
    terms = [position_term(POINT)]
    blind = r.ask(terms=terms, avoid_collisions=False)
    assert blind.error_code == oc.SUCCESS, blind.message
    q_blind = np.array(blind.solution.position)
    verdict = coal_check(q_blind)
    assert not verdict.ok and (verdict.body_a, verdict.body_b) == ("link3", "table")
    assert np.linalg.norm(tip_of(q_blind) - POINT) <= ETOL

    off = rig(**dict(SCENE, check_collisions="false")).ask(terms=terms)
    np.testing.assert_allclose(off.solution.position, q_blind, atol=1e-12)

    for answer in (r.ask(terms=terms, avoid_collisions=True), r.ask(terms=terms)):
        assert answer.error_code == oc.SUCCESS, answer.message
        q = np.array(answer.solution.position)
        verdict = coal_check(q)
        assert verdict.ok and verdict.distance >= MARGIN
        assert np.linalg.norm(tip_of(q) - POINT) <= ETOL


def test_no_clear_answer_is_goal_in_collision_naming_the_pair_and_distance(rig, coal_check):
    """A point inside the table: true answers GOAL_IN_COLLISION, the reason naming the two
    bodies and their distance (that of the joints it returns, by coal); false answers it."""
    r = rig(**SCENE)
    terms = [position_term(IN_TABLE)]
    refused = r.ask(terms=terms)
    assert refused.error_code == oc.GOAL_IN_COLLISION == -12
    match = re.search(r"the closest pair (\w+) and (\w+) at (-?\d+\.\d{4}) m "
                      r"\(collision_margin 0\.0200 m\)", refused.message)
    assert match, refused.message
    verdict = coal_check(refused.solution.position)
    assert (match[1], match[2]) == (verdict.body_a, verdict.body_b)
    assert float(match[3]) == round(verdict.distance, 4) and verdict.distance < MARGIN
    assert r.commands_sent == 0  # compute_ik moves nothing

    blind = r.ask(terms=terms, avoid_collisions=False)
    assert blind.error_code == oc.SUCCESS, blind.message
    assert np.linalg.norm(tip_of(blind.solution.position) - IN_TABLE) <= ETOL
    assert not coal_check(blind.solution.position).ok


def test_the_ik_command_line_sets_the_field():
    """``blind-search-ik ik``: true unless --no-avoid-collisions; an interface package without
    the field refuses --no-avoid-collisions rather than dropping it."""
    from types import SimpleNamespace

    from blind_search_ik_interfaces.srv import ComputeIK

    from blind_search_ik.tools.ik_client import _parser, _request

    base = ["--xyz", "0.4", "0", "0.3", "--rpy", "0", "0", "0"]
    assert _request(_parser().parse_args(base), ComputeIK).avoid_collisions is True
    args = _parser().parse_args(base + ["--no-avoid-collisions"])
    assert _request(args, ComputeIK).avoid_collisions is False

    class OldRequest(SimpleNamespace):
        def __init__(self):
            super().__init__(target=ComputeIK.Request().target,
                             seed=ComputeIK.Request().seed, timeout=0.0)

    old = SimpleNamespace(Request=OldRequest)
    assert not hasattr(_request(_parser().parse_args(base), old), "avoid_collisions")
    with pytest.raises(ValueError, match="--no-avoid-collisions: the installed "
                       "blind_search_ik_interfaces has no avoid_collisions field"):
        _request(args, old)
