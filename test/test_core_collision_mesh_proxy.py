"""Mesh sphere proxies (slabs) cover every triangle; the compiled form's body table
bounds each link's spheres and its groups cover every pair."""

import numpy as np
import pytest
import trimesh

from blind_search_ik.core.collision.checker import CollisionChecker
from blind_search_ik.core.collision.geometry import load_geometry
from blind_search_ik.core.collision.kernels import BODY, HEADER, PRIMITIVE, SPHERE, group_keys, \
    pack
from blind_search_ik.core.collision.scene import load_obstacles
from blind_search_ik.core.collision.spheres import mesh_spheres
from collision_helpers import ARM4, ARM4_POSITIONS


def _surface_points(mesh, count=20000, seed=0):
    """Points on the triangles (uniform barycentric), and every vertex."""
    rng = np.random.default_rng(seed)
    tri = mesh.vertices[mesh.faces[rng.integers(0, len(mesh.faces), count)]]
    u, v = rng.random(count), rng.random(count)
    flip = u + v > 1
    u[flip], v[flip] = 1 - u[flip], 1 - v[flip]
    p = tri[:, 0] + u[:, None] * (tri[:, 1] - tri[:, 0]) + v[:, None] * (tri[:, 2] - tri[:, 0])
    return np.concatenate([p, mesh.vertices])


def _l_shape():
    a = trimesh.creation.box([0.3, 0.06, 0.06], trimesh.transformations.translation_matrix(
        [0.15, 0, 0]))
    b = trimesh.creation.box([0.06, 0.06, 0.25], trimesh.transformations.translation_matrix(
        [0.27, 0, 0.125]))
    return trimesh.util.concatenate([a, b])


@pytest.mark.parametrize("mesh", [
    trimesh.creation.cylinder(radius=0.04, height=0.4, sections=32),
    trimesh.creation.icosphere(subdivisions=2, radius=0.07),
    _l_shape()], ids=["cylinder", "sphere", "L"])
def test_mesh_spheres_cover_every_surface_point(mesh):
    T = trimesh.transformations.rotation_matrix(0.7, [1, 2, 3])
    T[:3, 3] = [0.1, -0.2, 0.3]
    mesh = mesh.copy().apply_transform(T)
    centers, radii = mesh_spheres(mesh.vertices, mesh.faces)
    p = _surface_points(mesh)
    gap = np.linalg.norm(p[:, None] - centers[None], axis=-1) - radii
    assert np.all(gap.min(1) <= 1e-12)


def test_a_long_cylinder_mesh_gets_ten_slab_spheres_of_its_slab_radius():
    # radius 0.04, length 0.4: 10 slabs 0.04 thick, each within sqrt(0.04^2 + 0.02^2)
    # of its centre (the polygon's vertices lie on the circle)
    mesh = trimesh.creation.cylinder(radius=0.04, height=0.4, sections=32)
    centers, radii = mesh_spheres(mesh.vertices, mesh.faces)
    assert len(radii) == 10
    assert np.all(radii <= np.hypot(0.04, 0.02) + 1e-9)
    assert np.all(radii >= 0.04 - 1e-9)
    np.testing.assert_allclose(np.sort(np.abs(centers[:, 2])),
                               np.repeat([0.02, 0.06, 0.10, 0.14, 0.18], 2), atol=1e-9)


def test_the_body_table_bounds_each_links_spheres_and_the_groups_cover_every_pair():
    g = load_geometry(ARM4)
    chain = g.model.chain("base_link", "tool")
    table = load_obstacles({"table": {"type": "box", "size": [0.6, 1.0, 0.04],
                                      "xyz": [0.55, 0, 0.3]}})
    checker = CollisionChecker(g, chain, 0.02, table, ARM4_POSITIONS)
    proxy = checker.proxy
    frame, centers = proxy.link_frame_centers(chain)
    p = pack(proxy, chain)
    S, NB, O, G, H, M = (int(x) for x in p[1:7])
    assert S == len(proxy.s_radius) and O == len(proxy.o_kind)
    bb = HEADER + SPHERE * S
    bodies = p[bb:bb + BODY * NB].reshape(NB, BODY)
    assert bodies[0, 1] == 0 and bodies[-1, 2] == S
    np.testing.assert_array_equal(bodies[1:, 1], bodies[:-1, 2])  # consecutive runs
    assert M == int(np.max(bodies[:, 2] - bodies[:, 1]))
    for row in bodies:
        spheres = np.arange(int(row[1]), int(row[2]))
        assert len(np.unique(proxy.s_body[spheres])) == 1
        assert np.all(frame[spheres] == row[0])
        reach = np.linalg.norm(centers[spheres] - row[3:6], axis=1) + proxy.s_radius[spheres]
        assert np.all(reach <= row[6] + 1e-12)
    gb = bb + BODY * NB + PRIMITIVE * O
    pairs = p[gb:gb + 2 * G].reshape(G, 2).astype(int)
    prims = p[gb + 2 * G:].reshape(H, 2).astype(int)
    link_of = [proxy.bodies.links[proxy.s_body[int(r[1])]] for r in bodies]
    keys = group_keys(proxy, chain)
    assert len(keys) == G + H
    # every sphere pair of the numpy form is in one link-pair group, and nothing else
    ss = {(int(a), int(b)) for a, b in zip(proxy.ia, proxy.ib)}
    grouped = {(i, j) for a, b in pairs for i in range(*bodies[a, 1:3].astype(int))
               for j in range(*bodies[b, 1:3].astype(int))}
    assert grouped == ss and G == len(set(proxy.ss_group.tolist()))
    assert keys[:G] == [("pair", proxy.link_pairs[k])
                                     for k in dict.fromkeys(proxy.ss_group.tolist())]
    for (a, b), (kind, key) in zip(pairs, keys[:G]):
        assert kind == "pair" and set(key) == {link_of[a], link_of[b]}
    so = {(int(s), int(o)) for s, o in zip(proxy.so_s, proxy.so_o)}
    grouped = {(i, o) for a, o in prims for i in range(*bodies[a, 1:3].astype(int))}
    assert grouped == so and H == len({(proxy.s_body[s], o) for s, o in so})
    first = len(proxy.o_kind) - 1  # the table, after the fixed links' shapes
    for (a, o), (kind, key) in zip(prims, keys[G:]):
        if o == first:
            assert (kind, key) == ("obstacle", (link_of[a], 0))
        else:
            assert kind == "pair" and link_of[a] in key


def test_a_cutoff_keeps_the_clearance_exact_below_it():
    from blind_search_ik.core.collision.compiled import clearance_of_links

    g = load_geometry(ARM4)
    chain = g.model.chain("base_link", "tool")
    checker = CollisionChecker(g, chain, 0.02, (), ARM4_POSITIONS)
    q = np.random.default_rng(3).uniform(chain.lower, chain.upper, (300, chain.n))
    T = chain.fk_links(q)
    p = pack(checker.proxy, chain)
    full = checker.clearance(q)
    cut = np.array([clearance_of_links(np.ascontiguousarray(T[k]), p, 0.06)
                    for k in range(len(q))])
    below = full + 0.02 < 0.06  # closest proxy distance under the cutoff
    assert 20 <= below.sum() <= 280
    np.testing.assert_allclose(cut[below], full[below], atol=1e-12)
    assert np.all(cut[~below] >= 0.04 - 1e-12)  # at least cutoff - margin
    assert np.all(cut >= full - 1e-12)
