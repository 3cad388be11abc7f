"""``blind-search-ik ik`` against the console script blind_search_ik_node, each in its own
process: exit 0 on SUCCESS, 1 on a failure code, 2 on bad input or no service."""

import json
import os
import subprocess
import sys

import numpy as np
import pytest

from blind_search_ik.core.kinematics import make_transform, rpy_to_matrix
from setpoint_checks import assert_reaches, setpoint_problems
from core_helpers import IMPORT_ROOT, package_env, require_interfaces, run_side_by_side, skip_or_fail

BIN = os.path.dirname(sys.executable)
NODE = os.path.join(BIN, "blind_search_ik_node")
NS = "/cli_arm"


def _env(ros):
    return package_env(ROS_DOMAIN_ID=str(ros.domain_id))  # the imported package's code


@pytest.fixture(scope="module")
def node_process(ros):
    """blind_search_ik_node (robot:=ur5: the node has no default robot) in namespace
    /cli_arm on the module's domain."""
    if not os.path.exists(NODE):
        message = f"console script {NODE} is missing; install the package first"
        skip_or_fail("the script must be there", message)
    require_interfaces()
    proc = subprocess.Popen([NODE, "--ros-args", "-r", f"__ns:={NS}", "-p", "robot:=ur5", "-p",
                             "timeout:=0.5"],
                            env=_env(ros), stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                            text=True)
    yield proc
    if proc.poll() is None:
        proc.kill()
    proc.communicate(timeout=10)


def _ik_command(args, wait):
    cmd = [sys.executable, "-m", "blind_search_ik.tools.cli", "ik", *map(str, args)]
    return cmd + ["--wait", wait] if wait is not None else cmd


def ik(ros, *args, wait="20"):
    """Run ``python -m blind_search_ik.tools.cli ik ARGS`` (the imported package) and return it done."""
    return subprocess.run(_ik_command(args, wait), env=_env(ros), cwd=IMPORT_ROOT,
                          capture_output=True, text=True, timeout=120)


def ik_all(ros, calls, wait="20"):
    """Run one ``ik`` client per argument list of ``calls``, all at once (each its own
    process: their start-up and discovery overlap; the node answers them one by one), and
    return them done, in the order of ``calls``."""
    return run_side_by_side([_ik_command(args, wait) for args in calls], _env(ros))


def test_ik_client_success_prints_the_joints(ros, node_process):
    """A reachable pose: exit 0, JSON with the chain's joints that reach it, SUCCESS."""
    chain = ros.chains[("shoulder_pan_joint", "shoulder_lift_joint", "elbow_joint",
                        "wrist_1_joint", "wrist_2_joint", "wrist_3_joint")]
    proc = ik(ros, "--xyz", 0.45, 0.1, 0.35, "--rpy", np.pi, 0, 0, "--frame", "base_link",
              "--service", f"{NS}/blind_search_ik/compute_ik", "--json")
    assert node_process.poll() is None, node_process.communicate()[1]
    assert proc.returncode == 0, proc.stderr
    out = json.loads(proc.stdout)
    assert out["error_code"] == 1 and out["error_name"] == "SUCCESS"
    assert out["joint_names"] == list(chain.joint_names)
    assert setpoint_problems(chain, out["positions"]) == []
    T = make_transform(rpy_to_matrix([np.pi, 0.0, 0.0]), [0.45, 0.1, 0.35])
    assert_reaches(chain, out["positions"], T, 2e-5, 1e-4)
    assert out["position_error"] <= 2e-5


def test_ik_client_text_output_and_seed(ros, node_process):
    """Without --json: one line per joint and a summary; a seed by name is used."""
    names = ["shoulder_pan_joint", "shoulder_lift_joint", "elbow_joint", "wrist_1_joint",
             "wrist_2_joint", "wrist_3_joint"]
    seed = [f"{n}={v}" for n, v in zip(names[::-1], [0.2, -1.5, -1.6, 1.4, -1.2, 0.3])]
    proc = ik(ros, "--xyz", 0.35, -0.2, 0.3, "--rpy", np.pi, 0, 0, "--seed", *seed,
              "--service", f"{NS}/blind_search_ik/compute_ik")
    assert proc.returncode == 0, proc.stderr
    lines = proc.stdout.splitlines()
    assert [line.split(":")[0] for line in lines[:6]] == names
    assert lines[6].startswith("# SUCCESS: converged; position error ")


def test_ik_client_failure_code_exits_1(ros, node_process):
    """Out of reach: exit 1 with NO_IK_SOLUTION and the reason; a short --timeout on an
    unreachable pose: TIMED_OUT; a bad seed: INVALID_ROBOT_STATE."""
    service = ["--service", f"{NS}/blind_search_ik/compute_ik"]
    far, short, bad_seed = ik_all(ros, [
        ["--xyz", 2.0, 0, 0, "--rpy", 0, 0, 0, "--json", *service],
        ["--xyz", 0, 0, 0, "--rpy", np.pi, 0, 0, "--timeout", 0.1, "--json", *service],
        ["--xyz", 0.4, 0, 0.3, "--rpy", np.pi, 0, 0, "--seed", "elbow_joint=0", *service]])
    assert far.returncode == 1, far.stderr
    assert json.loads(far.stdout)["error_name"] == "NO_IK_SOLUTION"
    assert "NO_IK_SOLUTION: out of reach" in far.stderr
    assert short.returncode == 1 and json.loads(short.stdout)["error_name"] == "TIMED_OUT"
    # TIMED_OUT says the budget ended the solve; at least the budget was spent (no upper
    # bound: that is a wall-clock limit, which a loaded machine breaks)
    assert json.loads(short.stdout)["solve_time"] >= 0.1
    assert bad_seed.returncode == 1 and "INVALID_ROBOT_STATE: invalid seed" in bad_seed.stderr


def test_ik_client_failure_prints_no_joints(ros, node_process):
    """A failed call prints no joints on stdout (nothing at all without --json; --json's
    object has none), the code and message on stderr, exit 1: out of reach, a zero
    quaternion, an unknown frame and a bad seed; the bad seed (INVALID_ROBOT_STATE) reports
    no errors of the unsolved pose either."""
    service = ["--service", f"{NS}/blind_search_ik/compute_ik"]
    cases = [(["--xyz", 2.0, 0, 0, "--rpy", 0, 0, 0], "NO_IK_SOLUTION"),
             (["--xyz", 0.4, 0, 0.3, "--quat", 0, 0, 0, 0], "INVALID_GOAL_CONSTRAINTS"),
             (["--xyz", 0.4, 0, 0.3, "--rpy", np.pi, 0, 0, "--frame", "world"],
              "FRAME_TRANSFORM_FAILURE"),
             (["--xyz", 0.4, 0, 0.3, "--rpy", np.pi, 0, 0, "--seed", "elbow_joint=0"],
              "INVALID_ROBOT_STATE")]
    runs = ik_all(ros, [call for args, _ in cases
                        for call in ([*args, *service], [*args, *service, "--json"])])
    for k, (args, code) in enumerate(cases):
        proc = runs[2 * k]
        assert proc.returncode == 1 and proc.stdout == "", (code, proc.stdout, proc.stderr)
        assert f"ik: {code}: " in proc.stderr, (code, proc.stderr)
        assert ("position error" in proc.stderr) == (code == "NO_IK_SOLUTION"), proc.stderr
        proc = runs[2 * k + 1]
        out = json.loads(proc.stdout)
        assert proc.returncode == 1 and out["error_name"] == code, proc.stderr
        assert out["joint_names"] == [] and out["positions"] == [], out
        if code == "INVALID_ROBOT_STATE":
            assert out["position_error"] is None and out["orientation_error"] is None, out


def test_ik_client_bad_input_or_no_service_exits_2(ros, node_process):
    """Bad input exits 2 before any ROS traffic; no service within --wait exits 2."""
    bad = (["--xyz", 0.4, 0, "--rpy", 0, 0, 0],  # two values
           ["--xyz", 0.4, 0, 0.3],  # no orientation
           ["--xyz", 0.4, 0, "nan", "--rpy", 0, 0, 0],
           ["--xyz", 0.4, 0, 0.3, "--rpy", 0, 0, 0, "--seed", "elbow_joint"],
           ["--xyz", 0.4, 0, 0.3, "--rpy", 0, 0, 0, "--timeout", -1])
    for args, proc in zip(bad, ik_all(ros, bad)):
        assert proc.returncode == 2, (args, proc.stdout, proc.stderr)
        assert proc.stderr
    proc = ik(ros, "--xyz", 0.4, 0, 0.3, "--rpy", 0, 0, 0, "--service", "/nobody/compute_ik",
              wait="1")
    assert proc.returncode == 2 and "no service /nobody/compute_ik within 1 s" in proc.stderr


UR5_NAMES = ("shoulder_pan_joint", "shoulder_lift_joint", "elbow_joint", "wrist_1_joint",
             "wrist_2_joint", "wrist_3_joint")


def test_ik_client_goal_options_are_sent_as_terms(ros, node_process):
    """solve's goal options on ik: a free axis, a look-at and a link on a plane, each met
    (checked here by FK), with the node's term errors; a bad field exits 2 naming it."""
    chain = ros.chains[UR5_NAMES]
    service = ["--service", f"{NS}/blind_search_ik/compute_ik", "--json"]

    def solved(terms, *args):
        """The joints of a solved answer to ``ik *args``, whose term errors are ``terms``."""
        proc = ik(ros, *args, *service)
        assert proc.returncode == 0, proc.stderr
        out = json.loads(proc.stdout)
        assert sorted(out["term_errors"]) == terms
        return np.array(out["positions"])

    def tool_down_at(q, point):
        T = chain.fk(q)
        assert np.linalg.norm(T[:3, 3] - point) <= 2e-5
        assert np.arccos(np.clip(T[:3, 2] @ [0, 0, -1], -1, 1)) <= 1e-4 + 1e-12

    # the tool z down at a point; the rotation about z is free, so any turn of the target
    # about it is met (here 1 rad)
    tool_down_at(solved(["free_axis.orientation", "free_axis.position"], "--xyz", 0.4, 0.2,
                        0.3, "--rpy", np.pi, 0, 1.0, "--free-axis", 0, 0, 1), [0.4, 0.2, 0.3])
    # the tool at the point, its z through (0.4, 0.2, 0): straight down
    tool_down_at(solved(["look_at", "position"], "--xyz", 0.4, 0.2, 0.3, "--rpy", 0, 0, 0,
                        "--look-at", 0.4, 0.2, 0), [0.4, 0.2, 0.3])
    # the tip at a point, the forearm link's origin on the plane z = 0.45
    q = solved(["plane", "position"], "--xyz", 0.55, 0.355, 0.464, "--rpy", 0, 0, 0,
               "--position-only", "--plane", 0, 0, 0.45, 0, 0, 1, "--plane-link", "forearm_link")
    assert np.linalg.norm(chain.fk(q)[:3, 3] - [0.55, 0.355, 0.464]) <= 2e-5
    forearm = chain.fk_links(q[None])[0, chain.link_names.index("forearm_link"), :3, 3]
    assert abs(forearm[2] - 0.45) <= 2e-5
    proc = ik(ros, "--xyz", 0.4, 0.2, 0.3, "--rpy", 0, 0, 0, "--free-axis", 0, 0, 0, *service)
    assert proc.returncode == 2 and "free_axis.axis: zero vector" in proc.stderr, proc.stderr
