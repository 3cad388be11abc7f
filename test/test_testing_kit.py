"""The test kit (``blind_search_ik.testing``) as a user meets it: a pytest file outside this
repository, with nothing but the installed package, runs the node in process against a mock
controller through the ``ik_rig`` fixture."""

import os
import subprocess
import sys

USER_TEST = '''
from blind_search_ik.core.kinematics import make_transform
from blind_search_ik.core.robots import TOOL_DOWN


def test_my_arm_reaches_a_target(ik_rig):
    r = ik_rig(robot="ur5", controller="trajectory",
               initial_positions=[0.0, -1.57, 1.57, -1.57, -1.57, 0.0])
    T = make_transform(TOOL_DOWN, [0.5, 0.1, 0.35])
    out = r.solve(T)                 # waits for its ik_error (and ik_result)
    assert out.flag is False
    assert r.settle(T)               # the mock controller brought the tip there, at rest
    assert r.controller.rejections == []


def test_an_unreachable_target_raises_the_flag(ik_rig):
    r = ik_rig(robot="ur5")
    assert r.solve(make_transform(TOOL_DOWN, [2.0, 0.0, 0.3])).flag is True
'''


def test_a_users_pytest_outside_the_repository_runs_the_node(tmp_path):
    """Two user tests in a temporary folder (no conftest, no sys.path change) pass through the
    plugin's fixtures, from the installed package; a broken one fails (the kit can fail)."""
    (tmp_path / "test_user_arm.py").write_text(USER_TEST)
    env = {k: v for k, v in os.environ.items() if k != "PYTHONPATH"}
    env["ROS_DOMAIN_ID"] = str(90 + os.getpid() % 9)
    run = subprocess.run([sys.executable, "-m", "pytest", "-q", "-p", "no:cacheprovider",
                          str(tmp_path)], cwd=tmp_path, env=env, capture_output=True, text=True,
                         timeout=600)
    assert run.returncode == 0, run.stdout + run.stderr
    assert "2 passed" in run.stdout
    (tmp_path / "test_user_arm.py").write_text(USER_TEST.replace("[0.5, 0.1, 0.35]",
                                                                 "[2.5, 0.1, 0.35]"))
    run = subprocess.run([sys.executable, "-m", "pytest", "-q", "-p", "no:cacheprovider",
                          str(tmp_path)], cwd=tmp_path, env=env, capture_output=True, text=True,
                         timeout=600)
    assert run.returncode == 1 and "1 failed, 1 passed" in run.stdout, run.stdout
