"""``blind-search-ik batch``: poses from .npy or CSV, joints to .npz, equal to solve_batch."""

import re

import numpy as np
import pytest

from blind_search_ik import BlindSearchSolver, SearchConfig
from blind_search_ik.core.kinematics import matrix_to_quat_xyzw
from blind_search_ik.tools.cli import main, poses_to_transforms
from core_helpers import robot, sample_q


def _poses(k=5):
    chain = robot("ur5")
    T = chain.fk_batch(sample_q(chain, np.random.default_rng(11), k))
    rows = np.array([np.concatenate([t[:3, 3], matrix_to_quat_xyzw(t[:3, :3])]) for t in T])
    return chain, T, rows


def test_csv_rows_and_npy_transforms_give_the_same_npz(tmp_path, capsys):
    chain, T, rows = _poses()
    rows[2] = [5.0, 0.0, 0.0, 0.0, 0.0, 0.0, 1.0]  # out of reach: exit 1, still written
    np.savetxt(tmp_path / "poses.csv", rows, delimiter=",")
    T_file = poses_to_transforms(rows)
    np.save(tmp_path / "poses.npy", T_file)
    assert main(["batch", "--robot", "ur5", "--poses", str(tmp_path / "poses.csv"),
                 "--threads", "2", "--out", str(tmp_path / "a.npz")]) == 1
    captured = capsys.readouterr()
    assert "# 4 of 5 poses solved" in captured.out
    assert "pose 2: out of reach" in captured.err
    assert main(["batch", "--robot", "ur5", "--poses", str(tmp_path / "poses.npy"),
                 "--threads", "1", "--out", str(tmp_path / "b.npz")]) == 1
    a, b = np.load(tmp_path / "a.npz"), np.load(tmp_path / "b.npz")
    expected = BlindSearchSolver(chain, SearchConfig()).solve_batch(T_file, None, threads=1)
    for f in (a, b):
        assert list(f["joint_names"]) == list(chain.joint_names)
        np.testing.assert_array_equal(f["success"], [True, True, False, True, True])
        np.testing.assert_array_equal(f["q"], expected.q)
        np.testing.assert_array_equal(f["iterations"], expected.iterations)
        assert list(f["reason"]) == list(expected.reason)
        assert np.all(f["position_error"][f["success"]] <= 2e-5)


def test_all_solved_exits_0_and_one_seed_for_all(tmp_path, capsys):
    chain, T, rows = _poses(3)
    np.save(tmp_path / "poses.npy", T)
    np.savetxt(tmp_path / "seed.csv", (chain.mid + 0.1)[None], delimiter=",")
    assert main(["batch", "--robot", "ur5", "--poses", str(tmp_path / "poses.npy"),
                 "--seeds", str(tmp_path / "seed.csv"), "--out", str(tmp_path / "o.npz")]) == 0
    out = np.load(tmp_path / "o.npz")
    expected = BlindSearchSolver(chain, SearchConfig()).solve_batch(T, chain.mid + 0.1)
    np.testing.assert_array_equal(out["q"], expected.q)
    assert "# 3 of 3 poses solved" in capsys.readouterr().out


@pytest.mark.parametrize("content,match", [
    (np.zeros((3, 6)), r"poses: expected \(k, 4, 4\) or \(k, 7\)"),
    (np.zeros((2, 3, 3)), r"poses: expected \(k, 4, 4\) or \(k, 7\)"),
])
def test_bad_pose_files_exit_2(tmp_path, capsys, content, match):
    np.save(tmp_path / "p.npy", content)
    assert main(["batch", "--robot", "ur5", "--poses", str(tmp_path / "p.npy"),
                 "--out", str(tmp_path / "o.npz")]) == 2
    assert re.search(match, capsys.readouterr().err)
    assert not (tmp_path / "o.npz").exists()


def test_missing_pose_file_exits_2(tmp_path, capsys):
    assert main(["batch", "--robot", "ur5", "--poses", str(tmp_path / "none.csv"),
                 "--out", str(tmp_path / "o.npz")]) == 2
    assert "blind-search-ik: error:" in capsys.readouterr().err
