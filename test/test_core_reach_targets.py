"""Reach targets: tool frames from surface normals, mesh sampling, grids, their checks."""

import numpy as np
import pytest
import trimesh

from blind_search_ik.core import kinematics as kin
from blind_search_ik.core.reach import Targets, from_grid, from_mesh, tool_frames
from blind_search_ik.core.reach.chunks import spatial_order


@pytest.mark.parametrize("tool_axis", [(0, 0, 1), (1, 0, 0), (0.3, -0.5, 0.8)])
def test_tool_axis_opposes_each_normal_in_a_proper_frame(tool_axis):
    """R_base_tip @ tool_axis == -normal, R orthonormal with det 1, origin on the point,
    for random normals and the two degenerate ones (+z and -z)."""
    rng = np.random.default_rng(3)
    N = np.vstack([rng.normal(size=(50, 3)), [[0, 0, 1], [0, 0, -1]]])
    P = rng.uniform(-1, 1, (52, 3))
    T = tool_frames(P, N * 2.5, tool_axis)
    a = np.asarray(tool_axis, float) / np.linalg.norm(tool_axis)
    n = N / np.linalg.norm(N, axis=1, keepdims=True)
    np.testing.assert_allclose(T[:, :3, :3] @ a, -n, atol=1e-12)
    np.testing.assert_allclose(T[:, :3, :3] @ np.swapaxes(T[:, :3, :3], 1, 2),
                               np.tile(np.eye(3), (52, 1, 1)), atol=1e-12)
    np.testing.assert_allclose(np.linalg.det(T[:, :3, :3]), 1.0, atol=1e-12)
    np.testing.assert_array_equal(T[:, :3, 3], P)


def test_tool_down_for_an_upward_normal_and_spin_about_the_tool_axis():
    """A +z normal gives the tool-down frame (a half turn about y); spin turns the frame
    about its own tool axis by that angle."""
    T0 = tool_frames([[0.1, 0.2, 0.3]], [[0, 0, 1]])[0]
    np.testing.assert_allclose(T0[:3, :3], kin.rotvec_to_matrix([0, np.pi, 0]), atol=1e-12)
    T1 = tool_frames([[0.1, 0.2, 0.3]], [[0, 0, 1]], spin=0.7)[0]
    np.testing.assert_allclose(T0[:3, :3].T @ T1[:3, :3], kin.rot_z(0.7)[:3, :3], atol=1e-12)


def test_mesh_targets_lie_on_the_faces_of_a_box_with_its_normals(tmp_path):
    """Points sampled on a 0.2 x 0.4 x 0.6 box (a tiny STL written here) lie on its faces,
    each normal is the outward axis of its face, and the workpiece pose moves both (the tool
    axis, z, against the moved normal)."""
    path = str(tmp_path / "box.stl")
    trimesh.creation.box(extents=(0.2, 0.4, 0.6)).export(path)
    W = kin.make_transform(kin.rot_z(0.5), [0.5, -0.1, 0.2])
    local = from_mesh(path, 200, seed=4)
    moved = from_mesh(path, 200, W, seed=4)
    half = np.array([0.1, 0.2, 0.3])
    P, N = local.points, local.normal
    on_face = np.isclose(np.abs(P), half, atol=1e-9)
    assert on_face.any(axis=1).all() and len(P) == 200
    axis = np.argmax(np.abs(N), axis=1)
    assert np.all(on_face[np.arange(200), axis])
    np.testing.assert_allclose(N[np.arange(200), axis], np.sign(P[np.arange(200), axis]))
    np.testing.assert_allclose(moved.points, P @ W[:3, :3].T + W[:3, 3], atol=1e-12)
    np.testing.assert_allclose(moved.normal, N @ W[:3, :3].T, atol=1e-12)
    np.testing.assert_allclose(moved.T_base_target[:, :3, 2], -moved.normal, atol=1e-12)
    assert local.kind == "free_axis"
    np.testing.assert_array_equal(from_mesh(path, 200, seed=4).points, P)  # seeded


def test_grid_targets_position_major_with_every_rotation():
    """counts (3, 2, 1) and two rotations: 12 targets, each position twice in a row."""
    R = [np.eye(3), kin.rot_x(np.pi)[:3, :3]]
    t = from_grid([0, 0, 0.2], [0.2, 0.1, 0.4], [3, 2, 1], R)
    assert len(t) == 12 and t.kind == "pose"
    np.testing.assert_allclose(t.points[::2], [[x, y, 0.3] for x in (0, 0.1, 0.2)
                                               for y in (0, 0.1)])
    np.testing.assert_array_equal(t.points[0::2], t.points[1::2])
    np.testing.assert_allclose(t.T_base_target[1, :3, :3], R[1])


def test_bad_target_inputs_name_the_field():
    with pytest.raises(ValueError, match="normals: row 1"):
        tool_frames(np.zeros((2, 3)), [[0, 0, 1], [0, 0, 0]])
    with pytest.raises(ValueError, match="tool_axis"):
        tool_frames(np.zeros((1, 3)), [[0, 0, 1]], (0, 0, 0))
    with pytest.raises(ValueError, match=r"kind: expected one of \('pose', 'free_axis'\)"):
        Targets(np.tile(np.eye(4), (2, 1, 1)), "axis")
    T = np.tile(np.eye(4), (3, 1, 1))
    T[1, 0, 3] = np.nan
    with pytest.raises(ValueError, match=r"T_base_target: row 1 contains NaN or inf \(1 rows\)"):
        Targets(T)
    with pytest.raises(ValueError, match="counts"):
        from_grid([0, 0, 0], [1, 1, 1], [2, 0, 1], [np.eye(3)])
    with pytest.raises(ValueError, match="lower, upper"):
        from_grid([0, 2, 0], [1, 1, 1], [2, 2, 1], [np.eye(3)])


def test_spatial_order_walks_a_line_in_order():
    """Shuffled points on a line come back sorted along it (cells of one point each)."""
    x = np.random.default_rng(0).permutation(27) * 0.01
    P = np.stack([x, np.zeros(27), np.zeros(27)], 1)
    order = spatial_order(P, cells=26)
    np.testing.assert_array_equal(x[order], np.arange(27) * 0.01)
