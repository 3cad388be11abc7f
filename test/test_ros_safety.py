"""Safe defaults and fitting in: no robot until one is named, the braking and latched ~/stop,
the 1 Hz status on /diagnostics, best-effort target publishers through QoS overrides, alias
pairs set to different values, the open-loop warning."""

import numpy as np
from geometry_msgs.msg import PoseStamped
from rcl_interfaces.msg import Log
from rclpy.parameter import Parameter
from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy
from std_msgs.msg import String

from blind_search_ik.app.outcomes import NO_JOINT_STATES
from blind_search_ik.core.kinematics import make_transform
from blind_search_ik.core.robots import TOOL_DOWN, robot_urdf
from blind_search_ik.ros.conversions import pose_stamped
from blind_search_ik.ros.node import BlindSearchIkNode
from setpoint_checks import assert_reaches
from core_helpers import ETOL, OTOL, UR5_HOME, UR5_JOINTS

UR5 = UR5_JOINTS
HOME = list(UR5_HOME)
STOPPED_MOVING = ("stopped the motion in progress and the arm (braking to rest); targets are "
                  "refused until ~/start")
OK, WARN, ERROR = b"\x00", b"\x01", b"\x02"


def tool_down(xyz):
    return make_transform(TOOL_DOWN, xyz)


def next_status(r):
    """Spin until the node's next 1 Hz status arrives; return it."""
    n = len(r.statuses)
    assert r.spin_until(lambda: len(r.statuses) > n), "no status on /diagnostics"
    return r.statuses[n]


def assert_braked_then_nothing_sent(r, n_at_stop: int) -> None:
    """After ~/stop the commands brake to rest (each step no larger than the one before), and
    from the first status that counts the stop once the brake is done, to the next one a
    second later, no command arrives (50 would at 50 Hz)."""
    assert r.spin_until(lambda: r.node.ik.motion is None and any(
        st["targets_stopped"] == "1" for st in r.statuses))
    qs = [np.array(c.position) for c in r.setpoints[max(n_at_stop - 1, 0):]]
    steps = [float(np.max(np.abs(b - a))) for a, b in zip(qs, qs[1:])]
    assert all(later <= earlier + 1e-12 for earlier, later in zip(steps, steps[1:])), steps
    n = len(r.setpoints)
    later = next_status(r)
    assert later["targets_stopped"] == "1" and len(r.setpoints) == n


def test_no_robot_until_one_is_named(rig, ros):
    """With no robot configured, a target is refused with the flag raised and the reason
    "no robot model yet" (counted as rejected, status ERROR); once robot_description arrives,
    targets are solved."""
    r = rig(robot="")
    assert r.node.ik.setup is None
    out = r.solve(tool_down([0.45, 0.1, 0.35]))
    assert out.flag is True and out.setpoints == []
    assert out.diag["reason"] == "no robot model yet" and out.diag["outcome"] == "rejected"
    status = next_status(r)
    assert status["level"] == ERROR and "no robot model yet" in status["message"]
    assert status["hardware_id"] == "" and status["targets_rejected"] == "1"
    r.description_pub.publish(String(data=robot_urdf("ur5")))
    assert r.spin_until(lambda: r.node.ik.setup is not None)
    chain = r.node.ik.setup.chain  # the URDF's root to its last link before a branch
    assert chain.tip_link == "wrist_3_link"
    T = chain.fk(np.array(HOME))
    out = r.solve(T)
    assert out.flag is False
    assert_reaches(chain, out.setpoints[-1].position, T, ETOL, OTOL)


def test_stop_during_servo_motion_brakes_and_holds(rig, ros):
    """~/stop during a servo run ends it at once: the target's flag is raised with "stopped",
    the commands brake to rest and then stop (a later status proves it); after ~/start the
    next target starts from the held command."""
    r = rig(mode="servo", velocity_limit_scale=0.1, initial_positions=HOME)
    chain = ros.chains[UR5]
    start = chain.fk(np.array(HOME))
    stamp = r.send(make_transform(TOOL_DOWN, start[:3, 3] + [0.0, -0.2, 0.0]))
    n_flags = len(r.flags)
    assert r.spin_until(lambda: len(r.setpoints) >= 5)
    n = len(r.setpoints)
    assert r.stop() == STOPPED_MOVING
    assert r.spin_until(lambda: len(r.flags) > n_flags)
    assert r.flags[n_flags:] == [True] and r.diags[stamp]["reason"] == "stopped"
    assert_braked_then_nothing_sent(r, n)
    assert r.start_targets() == "targets are taken again"
    held = np.array(r.setpoints[-1].position)
    T = make_transform(TOOL_DOWN, chain.fk(held)[:3, 3] + [0.0, 0.0, -0.02])
    assert r.solve(T).flag is False  # ready; the harness checks the step from the held command
    assert r.spin_until(lambda: np.linalg.norm(
        chain.fk(np.array(r.setpoints[-1].position))[:3, 3] - T[:3, 3]) <= ETOL)


def test_stop_during_a_direct_move_drops_the_target(rig, ros):
    """~/stop while a direct solution is still going out in capped steps brakes them to rest,
    raises the flag with "stopped", and after ~/start the node is ready."""
    r = rig(velocity_limit_scale=0.05)  # from mid-limits: hundreds of steps at 50 Hz
    stamp = r.send(tool_down([0.45, 0.1, 0.35]))
    assert r.spin_until(lambda: len(r.setpoints) >= 3)
    assert r.flags == []
    n = len(r.setpoints)
    assert r.stop() == STOPPED_MOVING
    assert r.spin_until(lambda: len(r.flags) == 1)
    assert r.flags == [True] and r.diags[stamp]["reason"] == "stopped"
    assert_braked_then_nothing_sent(r, n)
    assert r.start_targets() == "targets are taken again"
    assert r.set_params(velocity_limit_scale=1.0)[0].successful
    T = tool_down([0.4, 0.1, 0.35])
    out = r.solve(T)
    assert out.flag is False
    assert_reaches(ros.chains[UR5], out.setpoints[-1].position, T, ETOL, OTOL)


def test_stop_with_nothing_to_stop(rig, ros):
    """~/stop with no target in progress says so and raises no flag, but latches all the same:
    the next target is refused ("stopped"), the one after ~/start solved."""
    r = rig()
    assert r.stop() == "nothing to stop; targets are refused until ~/start"
    out = r.solve(tool_down([0.45, 0.1, 0.35]))
    assert out.flag is True and out.diag["reason"].startswith("stopped") and r.flags == [True]
    assert r.start_targets() == "targets are taken again"
    assert r.solve(tool_down([0.45, 0.1, 0.35])).flag is False


def test_status_once_a_second_with_counters_and_window(rig, ros):
    """/diagnostics carries one status per second named '<node>: inverse kinematics' with
    hardware_id the robot's name: OK when idle, WARN for a window with a failed target, the
    counters since start, and the window's solve-time percentiles and success rate."""
    r = rig()
    status = next_status(r)
    assert status["hardware_id"] == "ur5" and status["level"] == OK
    assert status["window_targets"] == "0" and status["window_solve_time_p50_ms"] == "n/a"
    n = len(r.statuses)
    assert r.solve(tool_down([0.45, 0.1, 0.35])).flag is False
    assert r.solve(tool_down([2.0, 0.0, 0.0])).flag is True
    assert r.spin_until(lambda: any(st["targets_failed"] == "1" for st in r.statuses[n:]))
    status = next(st for st in r.statuses[n:] if st["targets_failed"] == "1")  # its window
    assert status["level"] == WARN and "raised the flag" in status["message"]
    assert status["targets_received"] == "2" and status["targets_solved"] == "1"
    assert float(status["window_success_rate"]) in (0.0, 0.5)
    assert float(status["window_solve_time_p99_ms"]) >= float(status["window_solve_time_p50_ms"])
    index = r.statuses.index(status)
    assert r.spin_until(lambda: len(r.statuses) > index + 1)
    later = r.statuses[index + 1]
    assert later["level"] == OK and later["window_targets"] == "0"
    assert later["targets_received"] == "2" and "target_stamp" not in later


def test_best_effort_targets_take_the_standard_qos_override(rig, ros):
    """target_pose is reliable (no target is lost unseen), so a best-effort publisher does not
    match it; with rclpy's QoS override of the subscription to best effort it does, and its
    target is solved."""
    qos = QoSProfile(depth=1, reliability=ReliabilityPolicy.BEST_EFFORT)
    plain = rig()
    pub = plain.client.create_publisher(PoseStamped, "target_pose", qos)
    ns = ros.namespace()
    r = rig(namespace=ns, **{f"qos_overrides.{ns}/target_pose.subscription.reliability":
                             "best_effort"})
    pub_ok = r.client.create_publisher(PoseStamped, "target_pose", qos)
    assert r.spin_until(lambda: pub_ok.get_subscription_count() > 0)
    assert pub.get_subscription_count() == 0  # the default, reliable, never matched it
    T = tool_down([0.45, 0.1, 0.35])
    pub_ok.publish(pose_stamped(T, "", r.client.get_clock().now().to_msg()))
    assert r.spin_until(lambda: len(r.flags) == 1)
    assert r.flags == [False]
    assert_reaches(ros.chains[UR5], r.setpoints[-1].position, T, ETOL, OTOL)


def test_alias_pair_set_to_different_values_warns(ros):
    """Setting timeout and kinematics_solver_timeout to different values logs a warning naming
    both; timeout wins and both names end equal."""
    listener = ros.plain_node("rosout_listener", ros.namespace())
    logs = []
    latched = QoSProfile(depth=1000, durability=DurabilityPolicy.TRANSIENT_LOCAL,
                         reliability=ReliabilityPolicy.RELIABLE)
    listener.create_subscription(Log, "/rosout", logs.append, latched)
    ns = ros.namespace()
    node = BlindSearchIkNode(context=ros.context, namespace=ns, parameter_overrides=[
        Parameter("robot", value="ur5"), Parameter("timeout", value=0.5),
        Parameter("kinematics_solver_timeout", value=0.7)])
    ros.executor.add_node(node)
    try:
        name = f"{ns.strip('/')}.blind_search_ik"
        assert ros.spin_until(lambda: any(m.name == name and "kinematics_solver_timeout" in m.msg
                                          for m in logs))
        text = next(m.msg for m in logs if m.name == name and "kinematics_solver_timeout" in m.msg)
        assert "timeout (0.5)" in text and "(0.7)" in text and "using timeout" in text
        assert node.get_parameter("timeout").value == 0.5
        assert node.get_parameter("kinematics_solver_timeout").value == 0.5
    finally:
        ros.executor.remove_node(node)
        node.destroy_node()


def test_use_joint_states_refuses_targets_before_the_first_joint_states(rig, ros):
    """With use_joint_states, a target before any complete joint_states is refused with the
    reason (status ERROR); after one arrives the same target is solved from the measured
    joints."""
    r = rig(use_joint_states=True, joint_states_timeout=0.0)
    chain = ros.chains[UR5]
    T = chain.fk(np.array(HOME))
    out = r.solve(T)
    assert out.flag is True and out.setpoints == []
    assert out.diag["reason"] == NO_JOINT_STATES
    status = next_status(r)
    assert status["level"] == ERROR and "no joint_states yet" in status["message"]
    r.publish_joints(UR5, HOME)
    assert r.spin_until(lambda: r.node.ik.measured is not None)
    out = r.solve(T)
    assert out.flag is False and len(out.setpoints) == 1
    assert np.allclose(out.setpoints[0].position, HOME, atol=1e-3)


def _open_loop_warnings(logs, name) -> int:
    from blind_search_ik.ros.node_params import OPEN_LOOP_WARNING
    return sum(1 for m in logs if m.name == name and m.msg == OPEN_LOOP_WARNING
               and m.level == Log.WARN)


def test_open_loop_warns_at_start_and_when_set(ros):
    """use_joint_states false (the measured joints never read) is accepted with a WARN at
    start-up and again each time it is set at run time; a node started with the default
    (auto) warns only then."""
    listener = ros.plain_node("rosout_listener", ros.namespace())
    logs = []
    latched = QoSProfile(depth=1000, durability=DurabilityPolicy.TRANSIENT_LOCAL,
                         reliability=ReliabilityPolicy.RELIABLE)
    listener.create_subscription(Log, "/rosout", logs.append, latched)
    nodes = []
    try:
        for use in ("false", "auto"):
            ns = ros.namespace()
            node = BlindSearchIkNode(context=ros.context, namespace=ns, parameter_overrides=[
                Parameter("robot", value="ur5"), Parameter("use_joint_states", value=use)])
            nodes.append(node)
            ros.executor.add_node(node)
            name = f"{ns.strip('/')}.blind_search_ik"
            # start-up (warns when false), then auto (no warning), false and false (one each)
            for value in ("auto", "false", "false"):
                ok = node.set_parameters([Parameter("use_joint_states", value=value)])
                assert ok[0].successful
            want = 3 if use == "false" else 2
            assert ros.spin_until(lambda: _open_loop_warnings(logs, name) >= want), (
                use, [m.msg for m in logs if m.name == name])
            ros.spin_briefly()
            assert _open_loop_warnings(logs, name) == want
    finally:
        for node in nodes:
            ros.executor.remove_node(node)
            node.destroy_node()
