"""The blind-search-ik solve command: output and exit status 0 / 1 / 2."""

import json

import numpy as np

from blind_search_ik import load_robot
from blind_search_ik.tools.cli import main
from blind_search_ik.core.kinematics import matrix_to_quat_xyzw


def test_solve_prints_joints_and_exits_0(capsys):
    """A reachable pose prints every joint with its value and exits 0."""
    chain, _ = load_robot("ur5")
    T = chain.fk(chain.mid + 0.2)
    quat = matrix_to_quat_xyzw(T[:3, :3])
    argv = ["solve", "--robot", "ur5", "--xyz", *map(str, T[:3, 3]), "--quat", *map(str, quat),
            "--json"]
    assert main(argv) == 0
    out = json.loads(capsys.readouterr().out)
    assert out["joint_names"] == list(chain.joint_names) and out["success"]
    assert np.allclose(chain.fk(np.array(out["positions"]))[:3, 3], T[:3, 3], atol=2e-5)


def test_unreachable_pose_exits_1_with_the_reason(capsys):
    """An out-of-reach pose exits 1 and gives the error flag's reason on stderr."""
    assert main(["solve", "--robot", "ur5", "--xyz", "5", "0", "0", "--rpy", "0", "0", "0"]) == 1
    assert "out of reach" in capsys.readouterr().err


def test_seed_outside_the_limits_is_reported_on_stderr(capsys):
    """A --seed outside the joint limits is clamped (the solve goes on) and stderr says so,
    naming the joints; a seed within the limits says nothing of the kind."""
    chain, _ = load_robot("ur5")
    T = chain.fk(chain.mid + 0.2)
    quat = matrix_to_quat_xyzw(T[:3, :3])
    pose = ["--xyz", *map(str, T[:3, 3]), "--quat", *map(str, quat)]
    seed = [9.0] + [float(v) for v in chain.mid[1:]]
    assert main(["solve", "--robot", "ur5", *pose, "--seed", *map(str, seed)]) == 0
    err = capsys.readouterr().err
    assert "outside the joint limits and was clamped" in err
    assert f"{chain.joint_names[0]} 9 to " in err and chain.joint_names[1] not in err
    assert main(["solve", "--robot", "ur5", *pose, "--seed", *map(str, chain.mid)]) == 0
    assert "clamped" not in capsys.readouterr().err


def test_bad_input_exits_2(capsys, tmp_path):
    """Unknown robots, missing files, unknown links and missing orientation exit 2."""
    assert main(["solve", "--robot", "nope", "--xyz", "0", "0", "0", "--position-only"]) == 2
    assert "bundled: " in capsys.readouterr().err
    assert main(["solve", "--urdf", str(tmp_path / "x.urdf"), "--base", "a", "--tip", "b",
                 "--xyz", "0", "0", "0", "--position-only"]) == 2
    assert "not found" in capsys.readouterr().err
    assert main(["solve", "--robot", "ur5", "--tip", "hand", "--xyz", "0", "0", "0",
                 "--position-only"]) == 2
    assert "unknown link 'hand'" in capsys.readouterr().err
    assert main(["solve", "--robot", "ur5", "--xyz", "0.3", "0", "0.3"]) == 2
    assert "--quat or --rpy" in capsys.readouterr().err
    assert main(["solve", "--robot", "ur5", "--xyz", "0.3", "0", "0.3", "--quat", "0", "0", "0",
                 "0"]) == 2
    assert "zero length" in capsys.readouterr().err
