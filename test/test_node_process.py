"""The installed console script blind_search_ik_node, in its own process, with the YAML file."""

import os
import signal
import subprocess
import sys
import time

import numpy as np
import pytest
from geometry_msgs.msg import PoseStamped
from sensor_msgs.msg import JointState
from std_msgs.msg import Bool

from blind_search_ik.ros.conversions import pose_stamped
from blind_search_ik.core.kinematics import make_transform
from setpoint_checks import assert_reaches, setpoint_problems

REPO = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
SCRIPT = os.path.join(os.path.dirname(sys.executable), "blind_search_ik_node")
from blind_search_ik.core.robots import TOOL_DOWN  # noqa: E402


@pytest.fixture
def node_process(ros):
    """blind_search_ik_node --ros-args --params-file config/blind_search_ik.yaml -p robot:=ur5
    on the module's domain."""
    if not os.path.exists(SCRIPT):
        message = (f"console script {SCRIPT} is missing; install the package first: "
                   f"{sys.executable} -m pip install {REPO}")
        if os.path.realpath(sys.prefix) == os.path.realpath(os.path.join(REPO, ".venv")):
            pytest.fail("scripts/setup.sh made this venv, so the script must be there: " + message)
        pytest.skip(message)
    env = dict(os.environ, ROS_DOMAIN_ID=str(ros.domain_id),
               PYTHONPATH=os.pathsep.join([REPO] + [p for p in [os.environ.get("PYTHONPATH")]
                                                   if p]))  # run this tree's code
    proc = subprocess.Popen([SCRIPT, "--ros-args", "--params-file",
                             os.path.join(REPO, "config", "blind_search_ik.yaml"),
                             "-p", "robot:=ur5"],
                            env=env, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    yield proc
    if proc.poll() is None:
        proc.kill()
        proc.communicate(timeout=10)


def test_console_script_solves_a_target_from_another_process(ros, node_process):
    """The console script started with the YAML answers a target from this process, and stops
    cleanly on SIGINT."""
    client = ros.plain_node("cross_process_client", "/")
    setpoints, flags = [], []
    pub = client.create_publisher(PoseStamped, "/target_pose", 10)
    subs = [client.create_subscription(JointState, "/joint_setpoints", setpoints.append, 10),
            client.create_subscription(Bool, "/ik_error", flags.append, 10)]
    connected = ros.spin_until(lambda: node_process.poll() is not None or (
        pub.get_subscription_count() > 0 and all(s.get_publisher_count() for s in subs)),
        timeout=20.0)
    assert node_process.poll() is None, node_process.communicate()[1]
    assert connected, "no discovery of the node process within 20 s"
    T = make_transform(TOOL_DOWN, [0.45, 0.1, 0.35])
    deadline = time.monotonic() + 15.0
    while not setpoints and time.monotonic() < deadline:
        pub.publish(pose_stamped(T, "base_link", client.get_clock().now().to_msg()))
        ros.spin_until(lambda: bool(setpoints), timeout=2.0)
    assert setpoints, "no setpoint from the node process within 15 s"
    assert ros.spin_until(lambda: bool(flags))
    chain = ros.chains[tuple(setpoints[-1].name)]
    for msg in setpoints:
        assert setpoint_problems(chain, msg.position) == []
    assert_reaches(chain, setpoints[-1].position, T, 2e-5, 1e-4)
    assert flags[0].data is False
    node_process.send_signal(signal.SIGINT)
    out, err = node_process.communicate(timeout=15)
    assert node_process.returncode == 0, err
    assert "Traceback" not in err
    client.destroy_node()
