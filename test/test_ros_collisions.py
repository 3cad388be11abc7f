"""Collision checking on the node: a table-top scene from parameters, live MarkerArray
obstacles, GOAL_IN_COLLISION with nothing commanded, bad obstacle parameters refused.

Every answer is checked with an independent exact check (coal, through a
CollisionChecker built here from the same URDF and scene), not the node's own checker.
"""

import numpy as np
import pytest
from visualization_msgs.msg import Marker, MarkerArray

from blind_search_ik.app import outcomes as oc
from core_helpers import ETOL
from ros_collision_helpers import (IN_TABLE, MARGIN, POINT, SCENE, SEED, TABLE_YAML,  # noqa: F401
                                   _clearance_kernels_compiled, _interfaces, arm_chain,
                                   coal_check, marker, point_msg, position_term, tip_of)


def test_table_top_scene_from_parameters_keeps_the_margin(rig, coal_check):
    """Collision-blind, the answer to a point over the table puts link3 in it; with the
    table in collision_obstacles the answer reaches the point and keeps the margin."""
    blind = rig(check_collisions="false", **SCENE)
    assert blind.node.ik.checker is None
    out = blind.solve(msg=point_msg(POINT))
    assert out.flag is False, out.diag["message"]
    verdict = coal_check(blind.results[-1].solution.position)
    assert not verdict.ok and (verdict.body_a, verdict.body_b) == ("link3", "table")

    r = rig(**SCENE)
    assert r.node.ik.checker is not None and len(r.node.ik.checker.static) == 1
    out = r.solve(msg=point_msg(POINT))
    assert out.flag is False, out.diag["message"]
    result = r.results[-1]
    assert result.error_code == oc.SUCCESS
    q = np.array(result.solution.position)
    verdict = coal_check(q)
    assert verdict.ok and verdict.distance >= MARGIN
    assert np.linalg.norm(tip_of(q) - POINT) <= ETOL
    np.testing.assert_array_equal(out.setpoints[-1].position, q)
    for sp in out.setpoints:  # every command on the way keeps half the margin at least
        assert coal_check(sp.position).distance >= 0.5 * MARGIN


def test_a_marker_obstacle_added_then_deleted_changes_the_answers(rig, coal_check):
    """compute_ik of one tip position: a sphere marker on the first answer's link3 gives an
    answer clear of it; deleting the marker gives the first answer again (same seed, same
    scene)."""
    r = rig(**SCENE)
    chain = arm_chain()
    terms = [position_term(chain.fk(np.array([0.3, 0.6, 0.5, 0.4]))[:3, 3])]
    first = r.ask(terms=terms)
    assert first.error_code == oc.SUCCESS, first.message
    q1 = np.array(first.solution.position)
    link3 = chain.fk_links(q1[None])[0, chain.link_names.index("link3")]
    centre = link3[:3, :3] @ [0.0, 0.0, 0.14] + link3[:3, 3]  # the middle of link3's cylinder
    pub = r.client.create_publisher(MarkerArray, "blind_search_ik/obstacles", 10)
    assert r.spin_until(lambda: pub.get_subscription_count() > 0)
    pub.publish(MarkerArray(markers=[marker(Marker.ADD, xyz=centre, radius=0.05)]))
    assert r.spin_until(lambda: len(r.node.ik.checker.live) == 1)
    second = r.ask(terms=terms)
    assert second.error_code == oc.SUCCESS, second.message
    q2 = np.array(second.solution.position)
    ball = f"ball: {{type: sphere, radius: 0.05, xyz: [{centre[0]}, {centre[1]}, {centre[2]}]}}"
    assert not coal_check(q1, ball).ok
    verdict = coal_check(q2, ball)
    assert verdict.ok and verdict.distance >= MARGIN
    assert np.max(np.abs(q2 - q1)) > 0.05
    pub.publish(MarkerArray(markers=[marker(Marker.DELETE)]))
    assert r.spin_until(lambda: len(r.node.ik.checker.live) == 0)
    third = r.ask(terms=terms)
    assert third.error_code == oc.SUCCESS
    np.testing.assert_allclose(third.solution.position, q1, atol=1e-12)


def test_a_point_reachable_only_in_collision_is_refused_and_nothing_moves(rig):
    """A point inside the table: GOAL_IN_COLLISION naming the bodies, flag raised, no
    command; a later target's commands do arrive (the pipeline was open)."""
    r = rig(**SCENE)
    sent = r.commands_sent
    out = r.solve(msg=point_msg(IN_TABLE))
    assert out.flag is True and out.setpoints == []
    result = r.results[-1]
    assert result.error_code == oc.GOAL_IN_COLLISION == -12
    assert result.message.startswith("answer refused: collision: ")
    assert "table" in result.message and "nothing moves" in result.message
    assert r.commands_sent == sent
    clear_point = tip_of(SEED) + [0.0, 0.0, 0.03]  # 3 cm above where the tip is
    later = r.solve(msg=point_msg(clear_point))
    assert later.flag is False, later.diag["message"]
    assert r.commands_sent > sent and len(later.setpoints) >= 1
    assert np.linalg.norm(tip_of(later.setpoints[-1].position) - clear_point) <= ETOL


def test_bad_obstacle_parameters_are_refused_naming_the_field(rig, ros):
    """At start: a configuration error; at run time: the change refused, the scene kept."""
    from rclpy.parameter import Parameter
    from blind_search_ik.ros.node import BlindSearchIkNode

    bad = "table: {type: box, size: [0.5, 1.2]}"
    overrides = [Parameter(k, value=v) for k, v in dict(SCENE, collision_obstacles=bad).items()]
    with pytest.raises(ValueError, match=r"collision_obstacles: .*table.*size"):
        BlindSearchIkNode(context=ros.context, namespace=ros.namespace(),
                          parameter_overrides=overrides)
    r = rig(**SCENE)
    (res,) = r.set_params(collision_obstacles="wall: {type: slab, size: [1, 1, 1]}")
    assert not res.successful
    assert "collision_obstacles" in res.reason and "wall" in res.reason and "type" in res.reason
    assert r.node.get_parameter("collision_obstacles").value == TABLE_YAML
    assert [o.name for o in r.node.ik.checker.static] == ["table"]
