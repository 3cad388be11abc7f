"""The installed console script blind_search_ik_node, in its own process, with the YAML file."""

import itertools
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

SCRIPT = os.path.join(os.path.dirname(sys.executable), "blind_search_ik_node")
from blind_search_ik.core.robots import TOOL_DOWN  # noqa: E402
from core_helpers import REPO, package_env, skip_or_fail


def start_node(ros, *ros_args):
    """blind_search_ik_node --ros-args ROS_ARGS on the module's domain (the imported package's code)."""
    if not os.path.exists(SCRIPT):
        message = (f"console script {SCRIPT} is missing; install the package first: "
                   f"{sys.executable} -m pip install {REPO}")
        skip_or_fail("the script must be there", message)
    env = package_env(ROS_DOMAIN_ID=str(ros.domain_id),
                      PYTHONFAULTHANDLER="1")  # run the imported package's code
    return subprocess.Popen([SCRIPT, "--ros-args", *ros_args], env=env, stdout=subprocess.PIPE,
                            stderr=subprocess.PIPE, text=True)


@pytest.fixture
def node_process(ros):
    """blind_search_ik_node --ros-args --params-file config/blind_search_ik.yaml -p robot:=ur5
    (from its home pose, within max_joint_displacement of the test's target) on the module's
    domain."""
    proc = start_node(ros, "--params-file", os.path.join(REPO, "config", "blind_search_ik.yaml"),
                      "-p", "robot:=ur5", "-p",
                      "initial_positions:=[0.0, -1.57, 1.57, -1.57, -1.57, 0.0]")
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
    subs = [client.create_subscription(JointState, "/joint_setpoints", setpoints.append, 1000),
            client.create_subscription(Bool, "/ik_error", flags.append, 10)]
    connected = ros.spin_until(lambda: node_process.poll() is not None or (
        pub.get_subscription_count() > 0 and all(s.get_publisher_count() for s in subs)),
        timeout=60.0)  # the process' start (imports, numba) takes 20 s and more under load
    assert node_process.poll() is None, node_process.communicate()[1]
    assert connected, "no discovery of the node process within 60 s"
    T = make_transform(TOOL_DOWN, [0.45, 0.1, 0.35])
    deadline = time.monotonic() + 15.0
    while not setpoints and time.monotonic() < deadline:
        pub.publish(pose_stamped(T, "base_link", client.get_clock().now().to_msg()))
        ros.spin_until(lambda: bool(setpoints), timeout=2.0)
    assert setpoints, "no setpoint from the node process within 15 s"
    assert ros.spin_until(lambda: bool(flags))
    chain = ros.chains[tuple(setpoints[-1].name)]

    def arrived():  # the flag and the last capped step come on two topics, in either order
        q = np.asarray(setpoints[-1].position)
        return float(np.linalg.norm(chain.fk(q)[:3, 3] - T[:3, 3])) <= 2e-5 * (1 + 1e-6)
    assert ros.spin_until(arrived), "the setpoints did not reach the target"
    for msg in setpoints:
        assert setpoint_problems(chain, msg.position) == []
    assert_reaches(chain, setpoints[-1].position, T, 2e-5, 1e-4)
    assert flags[0].data is False
    node_process.send_signal(signal.SIGINT)
    out, err = node_process.communicate(timeout=15)
    assert node_process.returncode == 0, err
    assert "Traceback" not in err
    client.destroy_node()


# SIGTERM and SIGINT end the node cleanly (within 1 s: a pass mark of
# bench/timing_marks.py, which runs signal_under_a_stream below; no test asserts it). The
# console script skips the interpreter's finalisation once the node is shut down
# (``ros.node.run``).
HANG_BOUND = 10.0  # [s] after which a node still running is taken for hung (stacks dumped)


class Exited:
    """How a node process ended: its code, stderr, the setpoints it sent, and ``after``, the
    seconds from the signal to its exit (seen by a thread blocked in ``wait``)."""

    def __init__(self, returncode, err, setpoints, after):
        self.returncode, self.err, self.setpoints, self.after = returncode, err, setpoints, after


def signal_under_a_stream(ros, mode, sig) -> Exited:
    """Start the console script (robot ur5, ``mode``), stream targets to it (direct: a flood,
    so a solve is always running; servo: a run is always publishing), send ``sig`` once 20
    setpoints have come, and keep streaming until it exits; a node still running HANG_BOUND
    after the signal has its stacks dumped and fails."""
    import threading

    ns = f"/sig_{mode}_{sig.name.lower()}_{os.getpid()}_{next(_RUNS)}"
    proc = start_node(ros, "-r", f"__ns:={ns}", "-p", "robot:=ur5", "-p", f"mode:={mode}",
                      "-p", "initial_positions:=[0.0, -1.57, 1.57, -1.57, -1.57, 0.0]")
    client = None
    try:
        client = ros.plain_node("signal_client", ns)
        setpoints = []
        pub = client.create_publisher(PoseStamped, "target_pose", 10)
        sub = client.create_subscription(JointState, "joint_setpoints", setpoints.append, 100)
        assert ros.spin_until(lambda: proc.poll() is not None or (
            pub.get_subscription_count() > 0 and sub.get_publisher_count() > 0), timeout=60.0)
        assert proc.poll() is None, proc.communicate()[1]
        i, deadline = 0, time.monotonic() + 30.0

        def stream():  # new targets every cycle, 0.2 m apart in direct mode
            nonlocal i
            for _ in range(20 if mode == "direct" else 1):
                i += 1
                a = 2.0 * i if mode == "direct" else 0.3 * i
                T = make_transform(TOOL_DOWN, [0.45 + 0.1 * np.cos(a), 0.1 + 0.1 * np.sin(a),
                                               0.35])
                pub.publish(pose_stamped(T, "", client.get_clock().now().to_msg()))
            ros.spin_briefly(1)
        while len(setpoints) < 20 and time.monotonic() < deadline:
            stream()
        assert len(setpoints) >= 20, "the node did not stream setpoints within 30 s"
        exited = []
        waiter = threading.Thread(target=lambda: (proc.wait(), exited.append(time.monotonic())),
                                  daemon=True)
        waiter.start()
        proc.send_signal(sig)
        sent = time.monotonic()
        while not exited and time.monotonic() < sent + HANG_BOUND:
            stream()
        if not exited:
            proc.send_signal(signal.SIGQUIT)  # faulthandler is on: the stacks go to stderr
            time.sleep(1.0)  # (not a wait for an event: the dump's own time, then the kill)
            proc.kill()
            raise AssertionError(f"still running {HANG_BOUND} s after {sig.name}:\n"
                                 + proc.communicate(timeout=10)[1][-6000:])
        waiter.join(timeout=10)
        _, err = proc.communicate(timeout=10)
        return Exited(proc.returncode, err, setpoints, exited[0] - sent)
    finally:
        if client is not None:
            client.destroy_node()
        if proc.poll() is None:
            proc.kill()
            proc.communicate(timeout=10)


_RUNS = itertools.count()


@pytest.mark.parametrize("mode, sig", [("direct", signal.SIGTERM), ("servo", signal.SIGTERM),
                                       ("servo", signal.SIGINT)],
                         ids=["direct-SIGTERM", "servo-SIGTERM", "servo-SIGINT"])
def test_signal_under_a_stream_of_targets_ends_the_node_cleanly(ros, mode, sig):
    """SIGTERM or SIGINT while targets stream in ends the process with exit code 0 and no
    traceback (nothing is published on the dead context); every setpoint sent was safe."""
    out = signal_under_a_stream(ros, mode, sig)
    assert out.returncode == 0, out.err
    assert "Traceback" not in out.err and "context is invalid" not in out.err, out.err
    setpoints = out.setpoints
    chain = ros.chains[tuple(setpoints[-1].name)]
    for prev, msg in zip(setpoints, setpoints[1:]):
        if mode == "servo":  # velocity_limit_scale 1, control_rate 50 Hz
            caps = np.asarray(chain.velocity) / 50.0
            assert setpoint_problems(chain, msg.position, prev.position, caps) == []
        else:
            assert setpoint_problems(chain, msg.position) == []
