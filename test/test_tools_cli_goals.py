"""The goal options of blind-search-ik solve and batch."""

import json

import numpy as np
import pytest

from blind_search_ik import load_robot
from blind_search_ik.core.kinematics import matrix_to_quat_xyzw
from blind_search_ik.tools.cli import main


@pytest.fixture(scope="module")
def ur5():
    return load_robot("ur5")[0]


def pose_args(T):
    return ["--xyz", *map(str, T[:3, 3]), "--quat", *map(str, matrix_to_quat_xyzw(T[:3, :3]))]


def solve_json(capsys, argv):
    code = main(["solve", "--robot", "ur5", *argv, "--json"])
    return code, json.loads(capsys.readouterr().out)


def test_free_axis_meets_the_axis_and_the_position(capsys, ur5):
    T = ur5.fk(np.array([0.3, -1.2, 1.1, -0.4, 0.6, 0.2]))
    code, out = solve_json(capsys, pose_args(T) + ["--free-axis", "0", "0", "1"])
    assert code == 0 and out["success"]
    T_got = ur5.fk(np.array(out["positions"]))
    assert np.linalg.norm(T_got[:3, 3] - T[:3, 3]) <= 2e-5
    assert np.arccos(min(1.0, T_got[:3, 2] @ T[:3, 2])) <= 1e-4
    assert set(out["term_errors"]) == {"free_axis.position", "free_axis.orientation"}


def test_look_at_points_the_tool_axis_at_the_point(capsys, ur5):
    code, out = solve_json(capsys, ["--xyz", "0.4", "0.2", "0.3", "--look-at", "0.4", "0.2", "0"])
    assert code == 0
    T_got = ur5.fk(np.array(out["positions"]))
    ray = np.array([0.4, 0.2, 0.0]) - T_got[:3, 3]
    assert np.linalg.norm(T_got[:3, 3] - [0.4, 0.2, 0.3]) <= 2e-5
    assert np.arccos(min(1.0, T_got[:3, 2] @ ray / np.linalg.norm(ray))) <= 1e-4


def test_rotation_bounds_and_a_plane_on_a_link(capsys, ur5):
    T = ur5.fk(np.array([0.3, -1.2, 1.1, -0.4, 0.6, 0.2]))
    code, out = solve_json(capsys, pose_args(T) + ["--rotation-bounds", "0", "0", "inf"])
    assert code == 0 and "axis_bounds.orientation" in out["term_errors"]
    code, out = solve_json(capsys, ["--xyz", *map(str, T[:3, 3]), "--position-only", "--plane",
                                    "0", "0", "0.2", "0", "0", "1", "--plane-link",
                                    "forearm_link"])
    assert code == 0, out["reason"]
    q = np.array(out["positions"])
    elbow = ur5.fk_links(q[None])[0, ur5.link_names.index("forearm_link")]
    assert abs(elbow[2, 3] - 0.2) <= 2e-5
    assert np.linalg.norm(ur5.fk(q)[:3, 3] - T[:3, 3]) <= 2e-5


def test_an_unmet_goal_exits_1_naming_the_term(capsys):
    code = main(["solve", "--robot", "ur5", "--xyz", "0.3", "0", "0.3", "--position-only",
                 "--plane", "0", "0", "5", "0", "0", "1"])
    assert code == 1
    err = capsys.readouterr().err
    assert "; unmet: " in err and "plane (3.9" in err and " m > 2e-05 m)" in err


@pytest.mark.parametrize("extra, message", [
    (["--plane", "0", "0", "0", "0", "0", "0"], "plane.normal: zero vector"),
    (["--free-axis", "0", "0", "0"], "free_axis.axis: zero vector"),
    (["--plane", "0", "0", "0", "0", "0", "1", "--plane-link", "elbow"],
     "plane.link: unknown link 'elbow'"),
    (["--rotation-bounds", "0", "-1", "0"], "axis_bounds.rotation_bounds"),
])
def test_bad_goal_options_exit_2_naming_the_field(capsys, extra, message):
    code = main(["solve", "--robot", "ur5", "--xyz", "0.3", "0", "0.3", "--rpy", "0", "0", "0",
                 *extra])
    assert code == 2
    assert message in capsys.readouterr().err


def test_batch_takes_the_goal_options(capsys, tmp_path, ur5):
    rng = np.random.default_rng(1)
    qs = rng.uniform(-1.5, 1.5, (3, 6))
    poses = []
    for q in qs:
        T = ur5.fk(q)
        poses.append(np.concatenate([T[:3, 3], matrix_to_quat_xyzw(T[:3, :3])]))
    np.save(tmp_path / "poses.npy", np.array(poses))
    out = tmp_path / "out.npz"
    assert main(["batch", "--robot", "ur5", "--poses", str(tmp_path / "poses.npy"), "--out",
                 str(out), "--free-axis", "0", "0", "1"]) == 0
    got = np.load(out)
    assert got["success"].tolist() == [True, True, True]
    for q, row in zip(qs, got["q"]):
        T, T_got = ur5.fk(q), ur5.fk(row)
        assert np.linalg.norm(T_got[:3, 3] - T[:3, 3]) <= 2e-5
        assert np.arccos(min(1.0, T_got[:3, 2] @ T[:3, 2])) <= 1e-4
