"""MarkerArray messages onto the live obstacles: add, move, delete, delete all; bad poses
refused with the marker named."""

import numpy as np
from visualization_msgs.msg import Marker, MarkerArray

from blind_search_ik.app.obstacles import LiveObstacles
from blind_search_ik.ros.markers import marker_specs


def _base(frame):
    if frame != "base":
        raise ValueError(f"frame {frame!r}: known frames: base")
    return np.eye(4)


def _marker(action=Marker.ADD, type=Marker.CUBE, id=0, xyz=(0.0, 0.0, 0.0),
            quat=(0.0, 0.0, 0.0, 1.0), scale=(0.2, 0.3, 0.4)):
    m = Marker(ns="table_top", id=id, type=type, action=action)
    m.header.frame_id = "base"
    m.pose.position.x, m.pose.position.y, m.pose.position.z = xyz
    o = m.pose.orientation
    o.x, o.y, o.z, o.w = quat
    m.scale.x, m.scale.y, m.scale.z = scale
    return m


def _apply(live, *markers):
    specs, refused = marker_specs(MarkerArray(markers=list(markers)))
    return refused + live.apply(specs)


def test_add_move_and_delete():
    live = LiveObstacles(_base)
    assert _apply(live, _marker(xyz=(0.5, 0, 0)),
                  _marker(id=1, type=Marker.CYLINDER, scale=(0.1, 0.1, 0.5))) == []
    cube, drum = live.obstacles()
    assert (cube.name, cube.shape.kind, drum.name, drum.shape.kind) == \
        ("table_top/0", "box", "table_top/1", "cylinder")
    np.testing.assert_allclose(cube.shape.size, [0.2, 0.3, 0.4])
    np.testing.assert_allclose(drum.shape.size, [0.05, 0.5])
    s = np.sqrt(0.5)
    assert _apply(live, _marker(action=Marker.MODIFY, xyz=(0.6, 0, 0.1),
                                quat=(0, 0, s, s))) == []
    moved = live.obstacles()[0].shape.T_frame_shape
    np.testing.assert_allclose(moved[:3, 3], [0.6, 0, 0.1])
    np.testing.assert_allclose(moved[:3, 0], [0, 1, 0], atol=1e-12)
    assert _apply(live, _marker(action=Marker.DELETE, id=1)) == []
    assert [o.name for o in live.obstacles()] == ["table_top/0"]
    assert _apply(live, _marker(action=Marker.DELETEALL)) == []
    assert live.obstacles() == []


def test_bad_poses_and_types_are_refused_naming_the_marker():
    live = LiveObstacles(_base)
    refused = _apply(live, _marker(quat=(0, 0, 0, 0)), _marker(id=1, xyz=(float("nan"), 0, 0)),
                     _marker(id=2, type=Marker.ARROW), _marker(id=3))
    assert refused[0] == "marker table_top/0: the orientation is a zero quaternion " \
                         "(x = y = z = w = 0)"
    assert refused[1].startswith("marker table_top/1: ")
    assert refused[2] == "marker table_top/2: type 0 is not an obstacle; accepted: CUBE (1), " \
                         "SPHERE (2), CYLINDER (3)"
    assert len(refused) == 3
    assert [o.name for o in live.obstacles()] == ["table_top/3"]
