"""Mesh URIs resolve only inside the share directories and mesh_path; mesh size is bounded."""

import os

import numpy as np
import pytest

from blind_search_ik.core.collision.geometry import CollisionGeometryWarning, load_geometry
from blind_search_ik.core.collision.uris import MAX_MESH_BYTES, MeshRefused, allowed_roots, \
    load_mesh, resolve_mesh_uri
from collision_helpers import CUBE_FACES, CUBE_VERTICES, urdf_with_mesh, write_binary_stl


@pytest.fixture
def share(tmp_path):
    """A prefix with share/my_robot/meshes/cube.stl, and a mesh_path root elsewhere."""
    meshes = tmp_path / "prefix" / "share" / "my_robot" / "meshes"
    meshes.mkdir(parents=True)
    write_binary_stl(meshes / "cube.stl", CUBE_VERTICES, CUBE_FACES)
    extra = tmp_path / "extra"
    extra.mkdir()
    write_binary_stl(extra / "other.stl", CUBE_VERTICES * 2.0, CUBE_FACES)
    return tmp_path


def test_package_and_file_uris_resolve_inside_the_roots(share):
    roots = allowed_roots([share / "extra"], str(share / "prefix"))
    assert roots == [str(share / "prefix" / "share"), str(share / "extra")]
    cube = str(share / "prefix" / "share" / "my_robot" / "meshes" / "cube.stl")
    assert resolve_mesh_uri("package://my_robot/meshes/cube.stl", roots) == cube
    assert resolve_mesh_uri("file://" + cube, roots) == cube
    assert resolve_mesh_uri("other.stl", roots) == str(share / "extra" / "other.stl")


@pytest.mark.parametrize("uri, reason", [
    ("file:///etc/passwd", "outside the allowed roots"),
    ("/etc/passwd", "outside the allowed roots"),
    ("package://my_robot/../../../../etc/passwd", "'..' path components"),
    ("file:///tmp/../etc/passwd", "'..' path components"),
    ("http://example.com/cube.stl", "scheme 'http' is not accepted"),
    ("package://my_robot/meshes/missing.stl", "not found"),
])
def test_uris_outside_the_roots_are_refused_with_the_reason(share, uri, reason):
    roots = allowed_roots([], str(share / "prefix"))
    with pytest.raises(MeshRefused, match=reason.replace("(", r"\(").replace(".", r"\.")):
        resolve_mesh_uri(uri, roots)


def test_a_symbolic_link_out_of_a_root_is_refused(share):
    link = share / "prefix" / "share" / "my_robot" / "meshes" / "passwd.stl"
    os.symlink("/etc/passwd", link)
    roots = allowed_roots([], str(share / "prefix"))
    with pytest.raises(MeshRefused, match="resolves to '/etc/passwd', outside"):
        resolve_mesh_uri("package://my_robot/meshes/passwd.stl", roots)


def test_etc_passwd_in_a_robot_description_drops_the_link_geometry_with_a_warning(share):
    with pytest.warns(CollisionGeometryWarning, match="link 'arm' collision 0 dropped: mesh "
                      "URI 'file:///etc/passwd' resolves to '/etc/passwd', outside"):
        geometry = load_geometry(urdf_with_mesh("file:///etc/passwd"),
                                 ament_prefix_path=str(share / "prefix"))
    assert geometry.shapes == {}
    assert len(geometry.warnings) == 1


def test_a_missing_mesh_is_a_warning_naming_the_link(share):
    with pytest.warns(CollisionGeometryWarning, match="link 'arm' collision 0 dropped: .*"
                      "not found"):
        geometry = load_geometry(urdf_with_mesh("package://my_robot/meshes/gone.stl"),
                                 ament_prefix_path=str(share / "prefix"))
    assert "arm" not in geometry.shapes


def test_a_mesh_bomb_by_size_is_refused_before_it_is_read(tmp_path):
    bomb = tmp_path / "bomb.stl"
    with open(bomb, "wb") as f:  # sparse: a 1 GB file that takes no disk
        f.truncate(1_000_000_000)
    with pytest.raises(MeshRefused, match=f"is 1000000000 bytes; at most {MAX_MESH_BYTES}"):
        load_mesh(str(bomb))


def test_a_mesh_bomb_by_triangle_count_is_refused(tmp_path):
    header_bomb = tmp_path / "header.stl"
    header_bomb.write_bytes(b"\0" * 80 + (4_000_000_000).to_bytes(4, "little"))
    with pytest.raises(MeshRefused, match="header declares 4000000000 triangles; at most "
                       "200000"):
        load_mesh(str(header_bomb))
    many = tmp_path / "many.stl"
    rng = np.random.default_rng(0)
    faces = np.arange(3 * 1200).reshape(-1, 3)
    write_binary_stl(many, rng.normal(size=(3 * 1200, 3)), faces)
    with pytest.raises(MeshRefused, match="declares 1200 triangles; at most 1000"):
        load_mesh(str(many), max_triangles=1000)
    obj = tmp_path / "many.obj"
    obj.write_text("v 0 0 0\nv 1 0 0\nv 0 1 0\n" + "f 1 2 3\n" * 1200)
    with pytest.raises(MeshRefused, match="has 1200 triangles; at most 1000"):
        load_mesh(str(obj), max_triangles=1000)


def test_an_unknown_mesh_format_is_refused(tmp_path):
    path = tmp_path / "arm.dae"
    path.write_text("<COLLADA/>")
    with pytest.raises(MeshRefused, match=r"format \.dae is not accepted; accepted: \.stl"):
        load_mesh(str(path))
