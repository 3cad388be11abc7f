"""``blind-search-ik reach``: the command line over a mesh (a tiny STL made here), a file
of poses, a grid, and ``--optimise-base``; its files, summary and bad-input errors."""

import subprocess
import sys

import numpy as np
import pytest

from blind_search_ik import dh_to_urdf, load_chain
from blind_search_ik.core.reach import ReachResult
from blind_search_ik.core.reach.workpieces import PANEL, curved_panel
from blind_search_ik.tools.cli import main

from core_helpers import IMPORT_ROOT, package_env, robot
from reach_helpers import L1, L2


def test_the_shipped_panel_is_the_one_curved_panel_makes():
    import trimesh

    shipped, made = trimesh.load(PANEL), curved_panel()
    np.testing.assert_allclose(np.sort(shipped.vertices, axis=0),
                               np.sort(made.vertices, axis=0), atol=1e-6)
    assert len(shipped.faces) == len(made.faces) == 192
    assert made.face_normals[:, 2].min() > 0.9  # facing up, curved


def test_mesh_study_writes_results_heat_map_and_summary(tmp_path, capsys):
    """A panel STL in front of the ur5: 40 targets; every reached answer puts the tool axis
    (tip z) against its normal and the tip on its point (FK here); the PNG is an image."""
    stl, out, png = tmp_path / "panel.stl", tmp_path / "r.npz", tmp_path / "r.png"
    curved_panel(0.2, 0.15).export(str(stl))
    code = main(["reach", "--robot", "ur5", "--mesh", str(stl), "--points", "40",
                 "--workpiece", "0.45", "0.1", "0.15", "0", "0", "0", "--out", str(out),
                 "--heatmap", str(png), "--workers", "1"])
    text = capsys.readouterr().out
    assert code == 0
    result = ReachResult.load(str(out))
    k = int(result.reached.sum())
    assert len(result) == 40 and result.kind == "free_axis" and k == 40  # all in reach
    assert text.splitlines()[0] == f"reached {k} of 40 targets ({100 * k / 40:.1f} %)"
    chain = robot("ur5")
    tip = chain.fk_batch(result.q[result.reached])
    T = result.T_base_target[result.reached]
    np.testing.assert_allclose(tip[:, :3, 3], T[:, :3, 3], atol=2e-5)
    assert np.all(np.einsum("ki,ki->k", tip[:, :3, 2], T[:, :3, 2]) > np.cos(1e-4))
    assert abs(T[:, 2, 3].max() - 0.15) < 0.01  # the panel's top, moved up 0.15
    assert png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    import matplotlib.image

    assert matplotlib.image.imread(str(png)).shape[:2] == (550, 1210)


def test_pose_file_and_grid_studies(tmp_path, capsys):
    """Ten poses of random ur5 joints (.npy): all reached. A grid of 2 x 2 x 1 positions
    with two orientations: 8 targets, in that order."""
    chain = robot("ur5")
    q = np.random.default_rng(5).uniform(-2.0, 2.0, (10, 6))
    np.save(tmp_path / "poses.npy", chain.fk_batch(q))
    assert main(["reach", "--robot", "ur5", "--poses", str(tmp_path / "poses.npy"),
                 "--out", str(tmp_path / "p.npz"), "--workers", "1"]) == 0
    assert ReachResult.load(str(tmp_path / "p.npz")).reached.tolist() == [True] * 10
    assert main(["reach", "--robot", "ur5", "--grid", "0.3", "-0.1", "0.2", "0.5", "0.1", "0.2",
                 "2", "2", "1", "--rpy", "3.14159", "0", "0", "--rpy", "3.14159", "0", "1.5",
                 "--out", str(tmp_path / "g.npz"), "--workers", "1"]) == 0
    g = ReachResult.load(str(tmp_path / "g.npz"))
    assert len(g) == 8 and g.kind == "pose"
    np.testing.assert_allclose(g.points[::2, :2], [[0.3, -0.1], [0.3, 0.1], [0.5, -0.1],
                                                  [0.5, 0.1]])
    assert "reached" in capsys.readouterr().out


def test_optimise_base_on_the_command_line(tmp_path, capsys):
    """The 2R arm as a URDF and 8 poses on a ring of radius 0.45 about (0.35, 0.4): the best
    placement printed is that centre, all reached."""
    rows = [{"type": "rotary", "a": a, "alpha": 0.0, "d": 0.0, "theta": 0.0,
             "lower": -np.pi, "upper": np.pi} for a in (L1, L2)]
    urdf = tmp_path / "arm.urdf"
    urdf.write_text(dh_to_urdf(rows, "arm"))
    a = 0.1 + 2 * np.pi * np.arange(8) / 8
    poses = np.zeros((8, 7))
    poses[:, 0], poses[:, 1], poses[:, 6] = 0.35 + 0.45 * np.cos(a), 0.4 + 0.45 * np.sin(a), 1
    np.save(tmp_path / "ring.npy", poses)
    code = main(["reach", "--urdf", str(urdf), "--base", "base", "--tip", "tip", "--poses",
                 str(tmp_path / "ring.npy"), "--position-only", "--weights", "reached=1",
                 "--optimise-base", "--base-bounds", "-0.9", "1.1", "-0.6", "1.4", "0", "0",
                 "--base-grid", "5", "5", "1", "--out", str(tmp_path / "b.npz"),
                 "--heatmap", str(tmp_path / "b.png"), "--workers", "1"])
    text = capsys.readouterr().out
    assert code == 0
    assert text.splitlines()[0].startswith("# best base placement x +0.3500 m, y +0.4000 m, "
                                           "yaw +0.0000 rad: mean score 1.0000, reached 100.0 %")
    result = ReachResult.load(str(tmp_path / "b.npz"))
    np.testing.assert_allclose(result.T_world_base[:2, 3], [0.35, 0.4], atol=1e-12)
    assert (tmp_path / "b.png").stat().st_size > 10000
    assert load_chain(str(urdf), "base", "tip").n == 2


@pytest.mark.parametrize("args,message", [
    (["--weights", "manipulability"], "--weights: expected NAME=NUMBER, got 'manipulability'"),
    (["--weights", "speed=1"], "unknown evaluator 'speed'"),
    (["--optimise-base"], "--optimise-base needs --base-bounds"),
    (["--spins", "0"], "spins: expected an integer >= 1"),
    (["--tool-axis", "0", "0", "0"], "tool_axis: expected a finite non-zero"),
])
def test_bad_input_exits_2_naming_the_option(tmp_path, capsys, args, message):
    code = main(["reach", "--robot", "ur5", "--mesh", PANEL, "--points", "5", "--out",
                 str(tmp_path / "x.npz")] + args)
    assert code == 2 and message in capsys.readouterr().err
    assert not (tmp_path / "x.npz").exists()


def test_console_script_help_lists_reach():
    proc = subprocess.run([sys.executable, "-m", "blind_search_ik.tools.cli", "--help"],
                          capture_output=True, text=True, cwd=IMPORT_ROOT, env=package_env(),
                          timeout=120)
    assert proc.returncode == 0 and "reach" in proc.stdout and "reach-markers" in proc.stdout


def test_clearance_on_the_command_line(tmp_path, capsys):
    """The probe (a sphere of radius 0.05 centred on q) at 3 positions near a ball obstacle
    (radius 0.2 at (0.6, 0, 0)): the results file holds the closed-form distances; the one
    inside the ball scores 0. The non-terminal progress is one line per chunk, exactly."""
    from collision_helpers import PROBE

    poses, scene, out = tmp_path / "p.csv", tmp_path / "scene.yaml", tmp_path / "c.npz"
    p = np.array([[0.0, 0.0, 0.0], [0.3, 0.0, 0.0], [0.5, 0.0, 0.0]])
    np.savetxt(poses, np.hstack([p, np.tile([0, 0, 0, 1.0], (3, 1))]), delimiter=",")
    scene.write_text("ball: {type: sphere, radius: 0.2, xyz: [0.6, 0, 0]}\n")
    code = main(["reach", "--urdf", PROBE, "--base", "base", "--tip", "probe", "--poses",
                 str(poses), "--position-only", "--clearance", "--obstacles", str(scene),
                 "--collision-margin", "0.01", "--chunk-size", "2", "--workers", "1",
                 "--out", str(out)])
    captured = capsys.readouterr()
    assert code == 0 and captured.err == "# chunk 1 of 2\n# chunk 2 of 2\n"
    r = ReachResult.load(str(out))
    ball = np.linalg.norm(r.q - [0.6, 0, 0], axis=1) - 0.25
    pillar = np.linalg.norm(r.q - [-0.5, 0, 0], axis=1) - 0.15
    np.testing.assert_allclose(r.scores["clearance"], np.minimum(ball, pillar), atol=1e-6)
    np.testing.assert_allclose(r.scores["clearance_score"],
                               np.clip((np.minimum(ball, pillar) - 0.01) / 0.05, 0, 1),
                               atol=1e-4)
    assert r.reached.tolist() == [True] * 3 and r.score[2] == 0.0 and r.score[0] > 0.5


@pytest.mark.parametrize("args,message", [
    (["--clearance"], "--clearance: clearance: no link that the chain base_link -> tool0"),
    (["--obstacles", "scene.yaml"], "--obstacles needs --clearance"),
    (["--collision-margin", "0.02"], "--collision-margin needs --clearance"),
])
def test_clearance_errors_exit_2(tmp_path, capsys, args, message):
    code = main(["reach", "--robot", "ur5", "--mesh", PANEL, "--points", "5", "--out",
                 str(tmp_path / "x.npz")] + args)
    assert code == 2 and message in capsys.readouterr().err


class _Terminal:
    """A stream that says it is a terminal and keeps what is written."""

    def __init__(self):
        self.text = ""

    def isatty(self):
        return True

    def write(self, s):
        self.text += s

    def flush(self):
        pass


def test_progress_is_a_bar_on_a_terminal_and_lines_otherwise():
    import io

    from blind_search_ik.tools.reach import progress_printer

    term, log = _Terminal(), io.StringIO()
    for stream in (term, log):
        bar = progress_printer(stream, width=4)
        for done in (1, 2, 3):
            bar(done, 3)
    assert term.text == "\r[#...] 1/3 chunks\r[##..] 2/3 chunks\r[####] 3/3 chunks\n"
    assert log.getvalue() == "# chunk 1 of 3\n# chunk 2 of 3\n# chunk 3 of 3\n"
