"""URDF collision shapes against the fixture's hand-written values; link poses against
yourdfpy's forward kinematics; sphere proxies cover their shapes."""

import numpy as np
import pytest
import yourdfpy

from blind_search_ik.core.collision.bodies import Bodies, adjacent_pairs
from blind_search_ik.core.collision.geometry import load_geometry
from blind_search_ik.core.collision.shapes import Shape
from blind_search_ik.core.collision.spheres import shape_spheres
from collision_helpers import ARM4, ARM4_POSITIONS, CUBE_FACES, CUBE_VERTICES, \
    urdf_with_mesh, write_binary_stl


def _T(xyz):
    T = np.eye(4)
    T[:3, 3] = xyz
    return T


def test_primitives_are_read_with_their_sizes_and_origins():
    g = load_geometry(ARM4)
    expected = {"base_link": ("box", [0.2, 0.2, 0.1], [0, 0, 0.05]),
                "sensor_mount": ("sphere", [0.03], [0, 0, 0]),
                "post": ("box", [0.1, 0.1, 0.8], [0, 0, 0.4]),
                "camera": ("box", [0.1, 0.05, 0.05], [0.1, 0, 0]),
                "link1": ("cylinder", [0.05, 0.3], [0, 0, 0.15]),
                "link2": ("box", [0.06, 0.06, 0.3], [0, 0, 0.2]),
                "cable": ("sphere", [0.04], [0, 0, 0]),
                "link3": ("cylinder", [0.03, 0.2], [0, 0, 0.14]),
                "link4": ("sphere", [0.035], [0, 0, 0.04]),
                "tool": ("box", [0.02, 0.02, 0.06], [0, 0, 0.03])}
    assert sorted(g.shapes) == sorted(expected)
    for link, (kind, size, xyz) in expected.items():
        (shape,) = g.shapes[link]
        assert shape.kind == kind
        np.testing.assert_allclose(shape.size, size)
        np.testing.assert_allclose(shape.T_frame_shape, _T(xyz))
    assert g.warnings == []


def test_the_robot_description_string_gives_the_same_shapes():
    with open(ARM4, encoding="utf-8") as f:
        text = f.read()
    a, b = load_geometry(ARM4), load_geometry(text)
    assert sorted(a.shapes) == sorted(b.shapes)
    for link in a.shapes:
        np.testing.assert_array_equal(a.shapes[link][0].size, b.shapes[link][0].size)


def test_a_mesh_is_read_scaled_from_mesh_path(tmp_path):
    write_binary_stl(tmp_path / "cube.stl", CUBE_VERTICES, CUBE_FACES)
    g = load_geometry(urdf_with_mesh("cube.stl", scale="0.1 0.2 0.3"), mesh_path=[tmp_path],
                      ament_prefix_path="")
    (shape,) = g.shapes["arm"]
    assert shape.kind == "mesh" and shape.faces.shape == (12, 3)
    np.testing.assert_allclose(shape.vertices.min(0), [-0.05, -0.1, -0.15], atol=1e-7)
    np.testing.assert_allclose(shape.vertices.max(0), [0.05, 0.1, 0.15], atol=1e-7)
    np.testing.assert_allclose(shape.T_frame_shape, _T([0, 0, 0.5]))


def test_link_poses_match_yourdfpy_forward_kinematics():
    g = load_geometry(ARM4)
    chain = g.model.chain("base_link", "tool")
    bodies = Bodies(g.model, chain, sorted(g.shapes), ARM4_POSITIONS)
    robot = yourdfpy.URDF.load(ARM4, load_meshes=False, build_collision_scene_graph=False)
    q = np.random.default_rng(3).uniform(chain.lower, chain.upper, (5, chain.n))
    T = bodies.poses(q)
    for k in range(len(q)):
        robot.update_cfg(dict(zip(chain.joint_names, q[k]), **ARM4_POSITIONS))
        T_world_base = robot.get_transform("base_link", "world")
        for i, link in enumerate(bodies.links):
            ref = np.linalg.inv(T_world_base) @ robot.get_transform(link, "world")
            np.testing.assert_allclose(T[k, i], ref, atol=1e-12)
    assert [bodies.links[i] for i in np.flatnonzero(bodies.moving)] == \
        ["cable", "link1", "link2", "link3", "link4", "tool"]


def test_adjacent_pairs_skip_links_without_geometry():
    g = load_geometry(ARM4)
    pairs = {tuple(sorted(p)) for p in adjacent_pairs(g.model, g.shapes)}
    assert pairs == {("base_link", "sensor_mount"), ("base_link", "link1"), ("link1", "link2"),
                     ("cable", "link2"), ("link2", "link3"), ("link3", "link4"),
                     ("link4", "tool"), ("base_link", "post"), ("base_link", "camera")}


@pytest.mark.parametrize("shape", [
    Shape("box", [0.3, 0.1, 0.05]), Shape("cylinder", [0.04, 0.5]),
    Shape("sphere", [0.2], _T([0.1, 0, 0])),
    Shape("mesh", [1, 1, 1], _T([0, 0.2, 0]), CUBE_VERTICES * [0.1, 0.4, 0.2], CUBE_FACES)])
def test_sphere_proxies_cover_their_shape(shape):
    """Points sampled inside the shape all lie inside the union of its spheres."""
    rng = np.random.default_rng(1)
    u = rng.uniform(-1, 1, (4000, 3))
    if shape.kind == "box":
        p = u * 0.5 * shape.size
    elif shape.kind == "cylinder":
        u = u[np.hypot(u[:, 0], u[:, 1]) <= 1]
        p = u * [shape.size[0], shape.size[0], 0.5 * shape.size[1]]
    elif shape.kind == "sphere":
        p = u[np.linalg.norm(u, axis=1) <= 1] * shape.size[0]
    else:  # the cube mesh: its box
        p = u * 0.5 * (shape.vertices.max(0) - shape.vertices.min(0))
    corners = shape.local_points() if shape.kind in ("box", "mesh") else np.zeros((0, 3))
    p = np.concatenate([p, corners]) @ shape.T_frame_shape[:3, :3].T + shape.T_frame_shape[:3, 3]
    centers, radii = shape_spheres(shape)
    inside = (np.linalg.norm(p[:, None] - centers[None], axis=-1) <= radii + 1e-12).any(1)
    assert inside.all()


def test_link_poses_from_the_chains_link_frames_are_those_from_the_joints():
    g = load_geometry(ARM4)
    chain = g.model.chain("base_link", "tool")
    bodies = Bodies(g.model, chain, sorted(g.shapes), ARM4_POSITIONS)
    assert 0 < bodies.moving.sum() < len(bodies.links)  # moving and fixed links both
    for q in np.random.default_rng(3).uniform(chain.lower, chain.upper, (20, chain.n)):
        np.testing.assert_allclose(bodies.poses_from_links(chain.fk_links(q[None])[0]),
                                   bodies.poses(q[None])[0], atol=1e-12)
