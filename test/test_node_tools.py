"""The ROS tools: ``blind-search-ik echo`` and ``blind-search-ik demo``."""

import os
import subprocess
import sys
import time

import numpy as np
import pytest
from sensor_msgs.msg import JointState

from blind_search_ik.tools import echo
from blind_search_ik.core.kinematics import make_transform

REPO = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
from blind_search_ik.core.robots import TOOL_DOWN  # noqa: E402


def tool(args, domain_id, **kwargs):
    """Start ``python -m blind_search_ik.tools.cli ARGS`` on the given domain (this tree's code)."""
    env = dict(os.environ, ROS_DOMAIN_ID=str(domain_id), PYTHONPATH=REPO)
    return subprocess.Popen([sys.executable, "-m", "blind_search_ik.tools.cli"] + args, cwd=REPO,
                            env=env, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
                            **kwargs)


def test_echo_prints_joint_setpoints(rig, ros):
    """echo looks up the type of joint_setpoints and prints --count 2 messages as YAML."""
    r = rig()
    proc = tool(["echo", f"{r.ns}/joint_setpoints", "--count", "2", "--timeout", "25"],
                ros.domain_id)
    try:
        deadline = time.monotonic() + 30.0
        i = 0
        while proc.poll() is None and time.monotonic() < deadline:  # keep targets coming
            r.solve(make_transform(TOOL_DOWN, [0.45, 0.1 + 0.01 * (i % 5), 0.35]))
            ros.spin_until(lambda: proc.poll() is not None, timeout=0.5)
            i += 1
        out, err = proc.communicate(timeout=10)
    finally:
        if proc.poll() is None:
            proc.kill()
    assert proc.returncode == 0, err
    assert out.count("---") == 2
    assert "name:\n- shoulder_pan_joint" in out and "position:\n- " in out
    assert "stamp:\n    sec: " in out


def test_echo_times_out_on_a_silent_topic(ros):
    """echo exits 1 with a message when no publisher appears within --timeout."""
    proc = tool(["echo", "/nobody_publishes_this", "--once", "--timeout", "1"], ros.domain_id)
    out, err = proc.communicate(timeout=30)
    assert proc.returncode == 1 and "no publisher" in err


def test_echo_formats_messages_and_rejects_bad_types():
    """to_yaml/to_plain render nested fields and arrays; a bad --type is refused."""
    msg = JointState(name=["a", "b"], position=[1.0, 2.5])
    msg.header.frame_id = "base"
    text = "\n".join(echo.to_yaml(echo.to_plain(msg)))
    assert "header:\n  stamp:\n    sec: 0\n    nanosec: 0\n  frame_id: base" in text
    assert "name:\n- a\n- b\nposition:\n- 1.0\n- 2.5\nvelocity: []" in text
    assert echo.message_class("sensor_msgs/msg/JointState") is JointState
    assert echo.message_class("sensor_msgs/JointState") is JointState
    for bad in ("JointState", "sensor_msgs/msg/NoSuchMessage", "no_such_pkg/msg/X"):
        with pytest.raises(ValueError):
            echo.message_class(bad)
    assert echo.main(["/x", "--type", "nope"]) == 2


def test_demo_runs_and_reports(ros):
    """The demo solves the reachable circle, flags the far point, prints a summary and exits 0."""
    proc = tool(["demo", "--quiet", "--domain-id", str(ros.domain_id)], ros.domain_id)
    out, err = proc.communicate(timeout=120)
    assert proc.returncode == 0, out + err
    assert "summary: 18 targets sent, 17 solved of 17 reachable, 1 out of reach" in out
    assert "time from a target to its flag: p50" in out and "demo: OK" in out
    assert "-> error flag: out of reach" in out


def test_spin_thread_stops_and_joins_before_the_context_goes(ros):
    """SpinThread spins on a non-daemon thread; close() ends and joins it, then destroys the
    node and shuts the context down, so no thread is inside the executor at exit."""
    import threading

    import rclpy
    from rclpy.context import Context
    from rclpy.executors import SingleThreadedExecutor
    from rclpy.node import Node

    from blind_search_ik.ros.spinning import SpinThread, close

    ctx = Context()
    rclpy.init(context=ctx, domain_id=ros.domain_id)
    executor = SingleThreadedExecutor(context=ctx)
    node = Node("spin_thread_test", context=ctx)
    executor.add_node(node)
    ticks = []
    node.create_timer(0.01, lambda: ticks.append(threading.current_thread().name))
    spinner = SpinThread(executor).start()
    deadline = time.monotonic() + 10.0
    while len(ticks) < 3 and time.monotonic() < deadline:
        time.sleep(0.01)
    assert len(ticks) >= 3 and set(ticks) == {"ros-spin"}
    thread = next(t for t in threading.enumerate() if t.name == "ros-spin")
    assert thread.daemon is False and thread.is_alive()
    close([node], ctx, spinner=spinner)
    assert not thread.is_alive() and not ctx.ok() and spinner.error is None
