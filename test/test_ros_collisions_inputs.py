"""What the node's collision checking takes from its inputs: the SRDF of the
robot_description_semantic topic, links outside the chain at their measured joints, the
MarkerArray topic (add, move, delete, deleteall) and a missing mesh.

Answers are checked with an independent exact check (coal, a CollisionChecker built here
from the same URDF, scene and joint positions), not the node's checker.
"""

import math

import numpy as np
from std_msgs.msg import String
from visualization_msgs.msg import Marker, MarkerArray

from blind_search_ik.app import outcomes as oc
from blind_search_ik.core.collision.checker import CollisionChecker
from blind_search_ik.core.collision.geometry import load_geometry
from blind_search_ik.testing.harness import LATCHED
from collision_helpers import ARM4
from core_helpers import ETOL
from ros_collision_helpers import (MARGIN, SCENE, SEED, _clearance_kernels_compiled,  # noqa: F401
                                   _interfaces, marker, position_term, tip_of)

JOINTS = ("j1", "j2", "j3", "j4")


def test_the_srdf_topic_disables_its_pairs_and_a_bad_one_is_ignored(rig):
    """With an SRDF its pairs are skipped instead of the sampled ones: camera-link3 (sampled
    as checked) is skipped, link2-post (sampled as never touching) is checked."""
    r = rig(**SCENE)
    before = r.node.ik.checker.pairs
    assert ("camera", "link3") in before.checked and before.disabled[("link2", "post")] == "never"
    pub = r.client.create_publisher(String, "robot_description_semantic", LATCHED)
    pub.publish(String(data='<robot name="arm4_collision"><disable_collisions link1="camera" '
                            'link2="link3" reason="User"/></robot>'))
    assert r.spin_until(lambda: "srdf" in r.node.ik.checker.pairs.reasons())
    pairs = r.node.ik.checker.pairs
    assert pairs.reasons() == {"adjacent": 9, "srdf": 1}
    assert pairs.disabled[("camera", "link3")] == "srdf"
    assert ("camera", "link3") not in pairs.checked and ("link2", "post") in pairs.checked
    assert len(r.node.ik.checker.static) == 1  # the scene is kept
    start = len(r.logs)
    pub.publish(String(data='<robot name="arm4_collision"><disable_collisions link1="link2" '
                            'link2="no_such_link"/></robot>'))
    text = r.wait_for_log("robot_description_semantic message ignored", start=start)
    assert "no_such_link" in text
    assert r.node.ik.checker.pairs is pairs


def test_links_outside_the_chain_are_obstacles_where_their_joints_are_measured(rig):
    """The camera rides on pan_joint, outside the chain, its box centred 0.1 m from the pan
    axis: a point at its centre for pan 0 is refused (GOAL_IN_COLLISION naming the camera)
    while pan is measured at 0, and answered clear once pan is measured at pi (the camera
    0.2 m away); the fixed post is an obstacle too."""
    r = rig(**SCENE)
    inside_camera = np.array([0.1, 0.4, 0.2])  # the camera's centre at pan 0

    def measure(pan):
        r.publish_joints(JOINTS + ("pan_joint",), list(SEED) + [pan])
        assert r.spin_until(lambda: r.node.ik.checker.positions.get("pan_joint") == pan)

    measure(0.0)
    refused = r.ask(terms=[position_term(inside_camera)])
    assert refused.error_code == oc.GOAL_IN_COLLISION, refused.message
    assert "camera" in refused.message
    measure(math.pi)
    answer = r.ask(terms=[position_term(inside_camera)])
    assert answer.error_code == oc.SUCCESS, answer.message
    q = np.array(answer.solution.position)
    assert np.linalg.norm(tip_of(q) - inside_camera) <= ETOL
    geometry = load_geometry(ARM4)
    chain = geometry.model.chain("base_link", "tool")
    verdict = CollisionChecker(geometry, chain, MARGIN, positions={"pan_joint": math.pi}
                               ).verify(q)
    assert verdict.ok and verdict.distance >= MARGIN
    at_zero = CollisionChecker(geometry, chain, MARGIN, positions={"pan_joint": 0.0}).verify(q)
    assert not at_zero.ok and "camera" in (at_zero.body_a, at_zero.body_b)
    in_post = r.ask(terms=[position_term([-0.45, 0.0, 0.5])])
    assert in_post.error_code == oc.GOAL_IN_COLLISION and "post" in in_post.message


def _centres(checker) -> dict:
    return {o.name: o.shape.T_frame_shape[:3, 3].round(6).tolist() for o in checker.live}


def test_markers_add_move_delete_and_deleteall(rig):
    r = rig(**SCENE)
    pub = r.client.create_publisher(MarkerArray, "blind_search_ik/obstacles", 10)
    assert r.spin_until(lambda: pub.get_subscription_count() > 0)
    checker = r.node.ik.checker
    bad = marker(Marker.ADD, id_=9, xyz=(0.0, 0.0, 2.0), radius=0.05)
    bad.pose.orientation.w = 0.0  # a zero quaternion: refused, the others take effect
    start = len(r.logs)
    pub.publish(MarkerArray(markers=[marker(Marker.ADD, id_=0, xyz=(0.0, -0.5, 0.5), radius=0.05),
                                     marker(Marker.ADD, id_=1, xyz=(0.0, 0.5, 0.5),
                                            size=(0.1, 0.1, 0.1)), bad]))
    assert r.spin_until(lambda: len(checker.live) == 2)
    assert _centres(checker) == {"live/0": [0.0, -0.5, 0.5], "live/1": [0.0, 0.5, 0.5]}
    assert [o.shape.kind for o in checker.live] == ["sphere", "box"]
    assert "live/9" in r.wait_for_log("obstacle marker ignored", start=start)
    pub.publish(MarkerArray(markers=[marker(Marker.ADD, id_=0, xyz=(0.3, -0.5, 0.6),
                                            radius=0.05)]))
    assert r.spin_until(lambda: _centres(checker).get("live/0") == [0.3, -0.5, 0.6])
    assert len(checker.live) == 2
    pub.publish(MarkerArray(markers=[marker(Marker.DELETE, id_=1)]))
    assert r.spin_until(lambda: list(_centres(checker)) == ["live/0"])
    pub.publish(MarkerArray(markers=[marker(Marker.ADD, ns="other", id_=0, xyz=(0, 0, 1.5),
                                            radius=0.05)]))
    assert r.spin_until(lambda: len(checker.live) == 2)
    pub.publish(MarkerArray(markers=[marker(Marker.DELETEALL)]))
    assert r.spin_until(lambda: checker.live == [])
    assert [o.name for o in checker.static] == ["table"]


MISSING_MESH = """<?xml version="1.0"?>
<robot name="two_links">
  <link name="base"/>
  <link name="upper">
    <collision><geometry><mesh filename="package://no_such_package/upper.stl"/></geometry>
    </collision>
  </link>
  <joint name="a" type="revolute"><parent link="base"/><child link="upper"/>
    <axis xyz="0 0 1"/><limit lower="-1" upper="1" effort="1" velocity="1"/></joint>
  <link name="lower">
    <collision><origin xyz="0.2 0 0"/><geometry><box size="0.4 0.05 0.05"/></geometry>
    </collision>
  </link>
  <joint name="b" type="revolute"><parent link="upper"/><child link="lower"/>
    <origin xyz="0 0 0.1"/><axis xyz="0 1 0"/><limit lower="-1" upper="1" effort="1"
    velocity="1"/></joint>
</robot>"""


def test_a_missing_mesh_is_a_warning_naming_the_link_which_then_has_no_geometry(rig):
    """The robot comes on robot_description (so that the warning is logged after the test
    listens): the link with the missing mesh has no geometry, the other link is checked."""
    r = rig(robot="", base_link="base", tip_link="lower")
    assert r.node.ik.setup is None
    r.description_pub.publish(String(data=MISSING_MESH))
    text = r.wait_for_log("collision geometry:", "upper")
    assert "no_such_package" in text and "dropped" in text
    assert r.spin_until(lambda: r.node.ik.checker is not None)
    checker = r.node.ik.checker
    assert sorted(checker.geometry.shapes) == ["lower"]
    assert [w for w in checker.geometry.warnings if "'upper'" in w] == checker.geometry.warnings
    assert len(checker.geometry.warnings) == 1
