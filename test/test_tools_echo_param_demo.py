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

from core_helpers import IMPORT_ROOT, package_env, run_side_by_side  # noqa: E402
from blind_search_ik.core.robots import TOOL_DOWN  # noqa: E402


def tool(args, domain_id, **kwargs):
    """Start ``python -m blind_search_ik.tools.cli ARGS`` on the given domain (this tree's code)."""
    env = package_env(ROS_DOMAIN_ID=str(domain_id))
    return subprocess.Popen([sys.executable, "-m", "blind_search_ik.tools.cli"] + args, cwd=IMPORT_ROOT,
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


def _param_command(args):
    return [sys.executable, "-m", "blind_search_ik.tools.cli", "param", *map(str, args)]


def param_tools(domain_id, *calls):
    """Run one ``param`` tool per argument list of ``calls``, all at once (their start-up and
    discovery overlap), and return them done, in order; give them calls whose order does not
    matter (different parameters, or gets)."""
    return run_side_by_side([_param_command(args) for args in calls],
                            package_env(ROS_DOMAIN_ID=str(domain_id)))


def test_param_get_and_set_from_another_process(rig, ros):
    """param get prints a running node's value; param set changes it (an integer for a
    double, a string, a list), a refused value exits 1 with the node's reason and leaves the
    value, an undeclared name exits 1, a node not found within --wait exits 2. Calls whose
    order does not matter run side by side; each round follows the one before."""
    r = rig(threaded=True)
    node = f"{r.ns}/blind_search_ik"
    value = lambda name: r.node.get_parameter(name).value  # noqa: E731
    got, unknown, nobody = param_tools(
        ros.domain_id, ["get", node, "velocity_limit_scale", "--wait", 20],
        ["get", node, "no_such_parameter", "--wait", 20],
        ["get", "/nobody/blind_search_ik", "mode", "--wait", 1])
    assert got.returncode == 0 and got.stdout.strip() == "1.0", got.stderr
    assert unknown.returncode == 1 and "has no parameter 'no_such_parameter'" in unknown.stderr
    assert nobody.returncode == 2 and "no node /nobody/blind_search_ik within 1 s" in nobody.stderr
    rounds = [[("velocity_limit_scale", "0.5", 0.5), ("mode", "servo", "servo"),
               ("initial_positions", "[0, -1.57, 1.57, -1.57, -1.57, 0]",
                [0.0, -1.57, 1.57, -1.57, -1.57, 0.0])],
              [("velocity_limit_scale", "1", 1.0)]]  # an integer for a double, after 0.5
    for sets in rounds:
        procs = param_tools(ros.domain_id, *[["set", node, name, text, "--wait", 20]
                                             for name, text, _ in sets])
        for (name, text, expected), proc in zip(sets, procs):
            assert proc.returncode == 0, (name, text, proc.stderr)
            assert value(name) == expected or list(value(name)) == expected, (name, value(name))
    mode, positions, refused = param_tools(
        ros.domain_id, ["get", node, "mode", "--wait", 20],
        ["get", node, "initial_positions", "--wait", 20],
        ["set", node, "velocity_limit_scale", "1.5", "--wait", 20])
    assert mode.returncode == 0 and mode.stdout.strip() == "servo", mode.stderr
    assert positions.returncode == 0, positions.stderr
    assert positions.stdout.strip() == "[0.0, -1.57, 1.57, -1.57, -1.57, 0.0]"
    assert refused.returncode == 1 and "refused velocity_limit_scale=1.5" in refused.stderr
    assert "velocity_limit_scale" in refused.stderr.split("refused velocity_limit_scale=1.5")[1]
    assert value("velocity_limit_scale") == 1.0


def test_param_values_fit_the_declared_type():
    """A VALUE is read as YAML and fitted to the declared type: int -> double, int list ->
    double list, [] -> the declared array type, anything -> a string parameter's text."""
    from rcl_interfaces.msg import ParameterType as T
    from rclpy.parameter import parameter_value_to_python
    from blind_search_ik.tools.param import fit_value

    cases = [("1", T.PARAMETER_DOUBLE, T.PARAMETER_DOUBLE, 1.0),
             ("3", T.PARAMETER_INTEGER, T.PARAMETER_INTEGER, 3),
             ("true", T.PARAMETER_BOOL, T.PARAMETER_BOOL, True),
             ("1.5", T.PARAMETER_STRING, T.PARAMETER_STRING, "1.5"),
             ("ur5", T.PARAMETER_STRING, T.PARAMETER_STRING, "ur5"),
             ("[0, 1.5]", T.PARAMETER_DOUBLE_ARRAY, T.PARAMETER_DOUBLE_ARRAY, [0.0, 1.5]),
             ("[0, 1]", T.PARAMETER_DOUBLE_ARRAY, T.PARAMETER_DOUBLE_ARRAY, [0.0, 1.0]),
             ("[]", T.PARAMETER_STRING_ARRAY, T.PARAMETER_STRING_ARRAY, []),
             ("[a, b]", T.PARAMETER_STRING_ARRAY, T.PARAMETER_STRING_ARRAY, ["a", "b"]),
             ("abc", T.PARAMETER_DOUBLE, T.PARAMETER_STRING, "abc"),  # the node refuses it
             ("[0, 1", T.PARAMETER_DOUBLE_ARRAY, T.PARAMETER_STRING, "[0, 1")]  # so this
    for text, declared, want_type, want in cases:
        value = fit_value(text, declared)
        assert value.type == want_type and parameter_value_to_python(value) == want, text
