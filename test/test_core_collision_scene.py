"""Static obstacles from a spec (dict, YAML text, YAML file), their validation; live
obstacles from markers (add, move, delete, delete all)."""

import numpy as np
import pytest
import yaml

from blind_search_ik.app.obstacles import ADD, CUBE, CYLINDER, DELETE, DELETEALL, SPHERE, \
    LiveObstacles, MarkerSpec
from blind_search_ik.core.collision.checker import CollisionChecker
from blind_search_ik.core.collision.geometry import load_geometry
from blind_search_ik.core.collision.scene import load_obstacles
from collision_helpers import PROBE

YAML = """obstacles:
  table: {type: box, size: [1.0, 0.8, 0.04], xyz: [0.5, 0.0, -0.02]}
  wall: {type: box, size: [0.04, 1.0, 1.0], xyz: [-0.3, 0.0, 0.5], rpy: [0, 0, 0.5]}
  pole: {type: cylinder, radius: 0.05, length: 1.0, xyz: [0.3, 0.4, 0.5], frame: mount}
  floor: {type: plane, xyz: [0, 0, -0.7], normal: [0, 0, 2]}
"""


def _mount(frame):
    if frame != "mount":
        raise ValueError(f"frame {frame!r}: known frames: mount")
    T = np.eye(4)
    T[:3, 3] = [0.0, 0.0, 0.1]
    return T


def test_a_yaml_scene_gives_the_obstacles_in_the_base_frame(tmp_path):
    path = tmp_path / "scene.yaml"
    path.write_text(YAML)
    for spec in (YAML, str(path), yaml.safe_load(YAML)):
        obstacles = {o.name: o.shape for o in load_obstacles(spec, _mount)}
        assert list(obstacles) == ["table", "wall", "pole", "floor"]
        np.testing.assert_allclose(obstacles["table"].size, [1.0, 0.8, 0.04])
        np.testing.assert_allclose(obstacles["table"].T_frame_shape[:3, 3], [0.5, 0, -0.02])
        c, s = np.cos(0.5), np.sin(0.5)
        np.testing.assert_allclose(obstacles["wall"].T_frame_shape[:3, :3],
                                   [[c, -s, 0], [s, c, 0], [0, 0, 1]], atol=1e-15)
        np.testing.assert_allclose(obstacles["pole"].size, [0.05, 1.0])
        np.testing.assert_allclose(obstacles["pole"].T_frame_shape[:3, 3], [0.3, 0.4, 0.6])
        np.testing.assert_allclose(obstacles["floor"].T_frame_shape[:3, 2], [0, 0, 1])
        np.testing.assert_allclose(obstacles["floor"].T_frame_shape[:3, 3], [0, 0, -0.7])


@pytest.mark.parametrize("fields, message", [
    ({"type": "cone"}, "obstacle 'x' field 'type': 'cone'; expected one of box, sphere, "
                       "cylinder, plane"),
    ({"type": "box", "size": [1, 1]}, "obstacle 'x' field 'size': expected 3 finite numbers"),
    ({"type": "box", "size": [1, 1, -1]}, "every value must be finite and > 0"),
    ({"type": "sphere", "radius": float("nan")}, "field 'radius': expected 1 finite number"),
    ({"type": "sphere", "radius": 0.1, "size": [1, 1, 1]},
     r"unknown fields \['size'\]; allowed: frame, radius, rpy, type, xyz"),
    ({"type": "plane", "normal": [0, 0, 0]}, "field 'normal': zero vector"),
    ({"type": "box", "size": [1, 1, 1], "frame": "elsewhere"}, "known frames: mount"),
])
def test_bad_obstacles_are_refused_naming_the_field(fields, message):
    with pytest.raises(ValueError, match=message):
        load_obstacles({"x": fields}, _mount)


def _marker(action=ADD, type=CUBE, id=0, scale=(0.2, 0.2, 0.2), xyz=(0.0, 0.0, 0.0),
            frame="mount"):
    T = np.eye(4)
    T[:3, 3] = xyz
    return MarkerSpec("scene", id, type, action, scale, T, frame)


def test_markers_add_move_and_delete_obstacles_and_the_clearance_follows():
    g = load_geometry(PROBE)
    checker = CollisionChecker(g, g.model.chain("base", "probe"), 0.0)
    live = LiveObstacles(_mount)
    q = np.array([[0.5, 0.0, 0.1]])  # the probe sphere (r 0.05) at the mount height
    assert live.apply([_marker(xyz=(0.8, 0, 0))]) == []
    checker.set_live_obstacles(live.obstacles())
    np.testing.assert_allclose(checker.clearance(q), [0.3 - 0.1 - 0.05], atol=1e-12)
    live.apply([_marker(xyz=(0.7, 0, 0))])  # moved
    checker.set_live_obstacles(live.obstacles())
    np.testing.assert_allclose(checker.clearance(q), [0.2 - 0.1 - 0.05], atol=1e-12)
    assert checker.verify(q[0]).body_b == "scene/0"
    live.apply([_marker(id=1, type=SPHERE, scale=(0.1, 0.3, 0.1), xyz=(0.5, 0.5, 0)),
                _marker(id=2, type=CYLINDER, scale=(0.1, 0.1, 1.0), xyz=(0.5, -0.6, 0))])
    assert [o.name for o in live.obstacles()] == ["scene/0", "scene/1", "scene/2"]
    assert live.obstacles()[1].shape.size[0] == 0.15  # the ellipsoid's larger radius
    live.apply([_marker(action=DELETE, id=0)])
    checker.set_live_obstacles(live.obstacles())
    np.testing.assert_allclose(checker.clearance(q), [0.5 - 0.15 - 0.05], atol=1e-12)
    live.apply([_marker(action=DELETEALL, id=9)])
    assert live.obstacles() == []


def test_bad_markers_are_refused_with_the_reason_and_the_others_apply():
    live = LiveObstacles(_mount)
    refused = live.apply([_marker(type=4), _marker(id=1, scale=(0.1, 0, 0.1)),
                          _marker(id=2, frame="odom"), _marker(id=3, action=1),
                          _marker(id=4)])
    assert refused == [
        "marker scene/0: type 4 is not an obstacle; accepted: CUBE (1), SPHERE (2), "
        "CYLINDER (3)",
        "marker scene/1: scale [0.1, 0.0, 0.1]: expected 3 finite sizes > 0 [m]",
        "marker scene/2: frame 'odom': known frames: mount",
        "marker scene/3: action 1; accepted: ADD (0), DELETE (2), DELETEALL (3)"]
    assert [o.name for o in live.obstacles()] == ["scene/4"]


def test_obstacle_frames_are_links_the_chain_does_not_move():
    from collision_helpers import ARM4, ARM4_POSITIONS

    g = load_geometry(ARM4)
    checker = CollisionChecker(g, g.model.chain("base_link", "tool"), 0.0,
                               positions=ARM4_POSITIONS)
    (cup,) = load_obstacles({"cup": {"type": "sphere", "radius": 0.03, "xyz": [0.1, 0, 0],
                                     "frame": "pan"}}, checker.T_base_frame)
    c, s = np.cos(0.5), np.sin(0.5)  # pan_joint at 0.5 rad, 0.4 m along y, 0.2 m up
    np.testing.assert_allclose(cup.shape.T_frame_shape[:3, 3], [0.1 * c, 0.4 + 0.1 * s, 0.2],
                               atol=1e-15)
    with pytest.raises(ValueError, match="frame 'link2': expected the base frame or a link "
                       "the chain does not move \\(world, base_link, sensor_mount, post, pan, "
                       "camera\\)"):
        checker.T_base_frame("link2")


def test_links_outside_the_chain_follow_measured_positions():
    from collision_helpers import ARM4, ARM4_POSITIONS

    g = load_geometry(ARM4)
    chain = g.model.chain("base_link", "tool")
    checker = CollisionChecker(g, chain, 0.0, positions=ARM4_POSITIONS)
    camera = checker.bodies.links.index("camera")
    q = np.zeros((1, chain.n))
    for pan in (0.5, -1.2):
        checker.set_positions({"pan_joint": pan})
        T = g.model.T_link_link("base_link", "camera", {"pan_joint": pan})
        np.testing.assert_allclose(checker.bodies.poses(q)[0, camera], T, atol=1e-15)
        (shape,) = g.shapes["camera"]
        T_shape = T @ shape.T_frame_shape  # the camera's box as the moving links see it
        ks = [i for i, name in enumerate(checker.proxy.o_name) if name == "camera"]
        assert len(ks) == 3  # against link3, link4 and tool (the checked camera pairs)
        for k in ks:
            np.testing.assert_allclose(checker.proxy.o_inv[k], np.linalg.inv(T_shape),
                                       atol=1e-12)
    assert checker.pairs.checked == CollisionChecker(g, chain, 0.0,
                                                     positions=ARM4_POSITIONS).pairs.checked
