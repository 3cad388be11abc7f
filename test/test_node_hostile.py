"""Hostile input at the ROS boundary (the 13 cases of issue 12), in process.

Each case runs while a servo run is in progress. The input must be refused (or, for
numbers that are merely extreme, answered) with a clear reason in the node's log,
found within REJECT_BOUND of sending it, while that run is still going; the run
must then end solved on its target, the robot must be the same, and the process'
RSS must not have grown by more than RSS_BOUND. The node's log is read back from
/rosout (the harness' ``wait_for_log``), so every "it was refused" is positive
evidence, never a silence.
"""

import gc
import math
import os
import stat
import threading
import time

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from geometry_msgs.msg import PoseStamped
from rcl_interfaces.msg import ParameterType
from sensor_msgs.msg import JointState
from std_msgs.msg import String

from blind_search_ik.core.kinematics import make_transform
from blind_search_ik.core.robots import TOOL_DOWN, robot_urdf
from blind_search_ik.core.urdf import MAX_LINKS, MAX_URDF_CHARS
from setpoint_checks import assert_reaches
from ros_harness import pose_msg

HOME = [0.0, -1.57, 1.57, -1.57, -1.57, 0.0]
UR5 = ("shoulder_pan_joint", "shoulder_lift_joint", "elbow_joint", "wrist_1_joint",
       "wrist_2_joint", "wrist_3_joint")
REJECT_BOUND = 1.0  # [s] from sending the input to the node's log line about it
RSS_BOUND = 50 * 1024  # [KiB]
ETOL, OTOL = 2e-5, 1e-4


def rss_kib() -> int:
    with open("/proc/self/status", encoding="ascii") as f:
        return next(int(line.split()[1]) for line in f if line.startswith("VmRSS:"))


class RunInProgress:
    """A servo run of about 2 s toward a target, started before the hostile input."""

    def __init__(self, rig, ros, **params):
        # The robot comes from the robot_description topic, so that hostile descriptions on
        # that topic reach the node (a robot named by a parameter closes the topic).
        self.r = rig(mode="servo", servo_linear_speed=0.05, initial_positions=HOME, robot="",
                     **params)
        self.r.description_pub.publish(String(data=robot_urdf("ur5")))
        assert self.r.spin_until(lambda: self.r.node.ik.setup is not None), "no robot"
        self.chain = self.r.node.ik.setup.chain  # the topic's ur5, cut where the URDF branches
        assert self.chain.joint_names == UR5
        start = self.chain.fk(np.array(HOME))  # the tip's pose at HOME, moved 0.1 m along -y
        self.T = make_transform(start[:3, :3], start[:3, 3] + [0.0, -0.1, 0.0])
        self.label = self.r.node.ik.setup.label
        if params.get("use_joint_states"):  # targets wait for the first complete joint_states
            assert self.r.spin_until(lambda: self.r.joint_pub.get_subscription_count() > 0)
            self.r.joint_pub.publish(JointState(name=list(UR5), position=list(HOME)))
            assert self.r.spin_until(lambda: self.r.node.ik.measured is not None)
        self.stamp = self.r.send(self.T)
        assert self.r.spin_until(lambda: len(self.r.setpoints) >= 3), "the run did not start"
        gc.collect()
        self.rss0 = rss_kib()

    def running(self) -> bool:
        return self.stamp not in self.r.diags

    def refused(self, send, *words) -> str:
        """``send()`` the input (made beforehand); the node's log line holding ``words`` (a
        positive barrier) is stamped within REJECT_BOUND of the message being handed over,
        while the run is still going. The clock starts when ``publish`` has returned (in
        process the middleware has then delivered it; the publisher's own conversion and
        serialization, 50 MB of it in one case, are not the node's time) and stops at the
        log line's own stamp (the node's clock, the system clock, when it logged), so this
        client's delay in reading /rosout does not count either."""
        start = len(self.r.logs)
        send()
        t0 = time.time()
        _, line, stamp = self.r.wait_for_log_entry(*words, start=start)
        took = stamp - t0
        print(f"refused {took:.3f} s after it was handed over: {line[:100]}")
        assert took <= REJECT_BOUND, f"refused {took:.2f} s after it was handed over"
        assert self.running(), "the run ended before the input was refused: make it longer"
        return line

    def survived(self) -> None:
        """The run ends solved on its target, on the same robot, and RSS stayed bounded."""
        r = self.r
        assert r.spin_until(lambda: not self.running()), "the run did not end"
        d = r.diags[self.stamp]
        assert d["outcome"] == "solved", d
        # the outcome is seen in process at once; its last command comes over the topic
        assert r.spin_until(lambda: _reaches(self.chain, r.setpoints[-1].position, self.T))
        assert r.node.ik.setup.label == self.label
        assert_reaches(self.chain, r.setpoints[-1].position, self.T, ETOL, OTOL)
        gc.collect()
        grew = rss_kib() - self.rss0
        assert grew <= RSS_BOUND, f"RSS grew by {grew / 1024:.0f} MB"


def _reaches(chain, q, T) -> bool:
    try:
        assert_reaches(chain, q, T, ETOL, OTOL)
    except AssertionError:
        return False
    return True


# ---------------------------------------------------------------------- robot_description
def urdf(joints=None, links=("a", "b", "c"), head=""):
    """A 2-joint arm (or the given joints) as URDF text."""
    lim = '<limit lower="-1" upper="1" effort="1" velocity="1"/>'
    if joints is None:
        joints = [("j1", "a", "b", '<origin xyz="0 0 0.1"/><axis xyz="0 0 1"/>' + lim),
                  ("j2", "b", "c", '<origin xyz="0 0 0.2"/><axis xyz="0 1 0"/>' + lim)]
    return (f'{head}<robot name="r">' + "".join(f'<link name="{n}"/>' for n in links)
            + "".join(f'<joint name="{n}" type="revolute"><parent link="{p}"/>'
                      f'<child link="{c}"/>{body}</joint>' for n, p, c, body in joints)
            + "</robot>")


def billion_laughs():
    decl = '<!ENTITY a "aaaaaaaaaa">' + "".join(
        f'<!ENTITY {chr(98 + i)} "{("&" + chr(97 + i) + ";") * 10}">' for i in range(9))
    return urdf(head=f'<?xml version="1.0"?><!DOCTYPE robot [{decl}]>').replace(
        '<robot name="r">', '<robot name="&j;">')


def ten_thousand_links():
    n = 10_000
    lim = '<axis xyz="0 0 1"/><limit lower="-1" upper="1" effort="1" velocity="1"/>'
    return urdf([(f"j{i}", f"l{i}", f"l{i + 1}", lim) for i in range(n - 1)],
                [f"l{i}" for i in range(n)])


def with_limits(lower, upper, origin='<origin xyz="0 0 0.1"/>'):
    body = (f'{origin}<axis xyz="0 0 1"/><limit lower="{lower}" upper="{upper}" effort="1" '
            'velocity="1"/>')
    lim = '<axis xyz="0 1 0"/><limit lower="-1" upper="1" effort="1" velocity="1"/>'
    return urdf([("j1", "a", "b", body), ("j2", "b", "c", lim)])


# 50 MB as 50,000,000 characters. The middleware (Fast DDS) keeps one buffer of the largest
# message it has carried, once per process (measured: the first 50 MB message adds its size to
# the RSS, and later ones add nothing), so a message of this size uses most of RSS_BOUND by
# itself; test_repeated_huge_description_does_not_grow_rss checks that nothing accumulates.
FIFTY_MB = 50_000_000
# the topic's ur5 is cut from its root to where its tree branches (default_tip)
KEPT = "robot_description message ignored, keeping robot ur5 (base_link -> wrist_3_link): "
DESCRIPTIONS = {
    "billion-laughs": (billion_laughs, "entity declarations are not accepted"),
    "50MB-string": (lambda: urdf().replace("<robot name=\"r\">", "<robot name=\"r\"><!--"
                                           + "x" * FIFTY_MB + "-->"),
                    f"at most {MAX_URDF_CHARS} are accepted"),
    "10000-links": (ten_thousand_links, f"URDF has 10000 links; at most {MAX_LINKS}"),
    "cycle": (lambda: urdf([("j1", "a", "b", ""), ("j2", "b", "c", ""), ("j3", "c", "a", "")]),
              "exactly one root link, found []"),
    "nan-origin": (lambda: with_limits(-1, 1, '<origin xyz="nan 0 0.1"/>'),
                   "joint 'j1' has a NaN or inf in its <origin>"),
    "inf-origin": (lambda: with_limits(-1, 1, '<origin rpy="0 inf 0"/>'),
                   "joint 'j1' has a NaN or inf in its <origin>"),
    "nan-limit": (lambda: with_limits("nan", 1), "limits must be finite, got lower nan"),
    "inf-limits": (lambda: with_limits("-inf", "inf"), "limits must be finite, got lower -inf"),
    "lower-above-upper": (lambda: with_limits(1, -1),
                          "joint 'j1': lower limit 1.0 is above upper limit -1.0"),
    "duplicate-joint-names": (lambda: urdf().replace('name="j2"', 'name="j1"'),
                              "duplicate joint names ['j1']"),
}


@pytest.mark.parametrize("case", list(DESCRIPTIONS))
def test_hostile_robot_description_is_refused(rig, ros, case):
    """Cases 1 and 3-8: an entity bomb, a 50 MB string, 10,000 links, a cycle, NaN/inf
    origins and limits, lower > upper, duplicate joint names on the robot_description topic
    are refused with their reason; the robot and the run in progress survive."""
    run = RunInProgress(rig, ros)
    make, reason = DESCRIPTIONS[case]
    msg = String(data=make())
    line = run.refused(lambda: run.r.description_pub.publish(msg), KEPT, reason)
    assert len(line) < 1000, line[:300]
    del msg
    # Replace the latched sample (the 50 MB one would stay in the publisher's history) by a
    # small one that is refused too.
    run.refused(lambda: run.r.description_pub.publish(String(data="<robot name='x'/>")), KEPT,
                "URDF has no links")
    run.survived()


def test_repeated_huge_description_does_not_grow_rss(rig, ros):
    """Case 3, repeated: after one 50 MB description, three more add (almost) nothing.

    Each is followed by a small refused one, as in the single case: two 50 MB samples back
    to back make the latched publisher hold two buffers at once (its depth-1 history plus
    the new sample), so the middleware then keeps two; that is bounded too, not measured
    here."""
    run = RunInProgress(rig, ros)
    pub = run.r.description_pub

    msg = String(data="<robot name='r'><!--" + "x" * FIFTY_MB + "--></robot>")

    def huge():
        pub.publish(msg)

    def small():
        run.refused(lambda: pub.publish(String(data="<robot name='x'/>")), KEPT,
                    "URDF has no links")
    run.refused(huge, KEPT, f"at most {MAX_URDF_CHARS} are accepted")
    small()
    gc.collect()
    after_first = rss_kib()
    for _ in range(3):
        run.refused(huge, KEPT, f"at most {MAX_URDF_CHARS} are accepted")
        small()
    gc.collect()
    del msg
    gc.collect()
    grew = rss_kib() - after_first
    assert grew <= 5 * 1024, f"three more 50 MB messages grew RSS by {grew / 1024:.0f} MB"
    run.survived()


def test_external_entity_reads_nothing_outside_the_xml(rig, ros, tmp_path):
    """Case 2: an external entity naming a local file is refused, and the file is never
    opened: it is a FIFO, and a watcher thread that opens its write end without blocking
    would succeed (and record it) the moment anything opened it for reading."""
    fifo = tmp_path / "secret"
    os.mkfifo(fifo)
    assert stat.S_ISFIFO(os.stat(fifo).st_mode)
    opened, stop = [], threading.Event()

    def watch():  # ENXIO while nobody reads; success means somebody opened it to read
        while not stop.is_set():
            try:
                fd = os.open(fifo, os.O_WRONLY | os.O_NONBLOCK)
            except OSError:
                time.sleep(0.002)
                continue
            opened.append(time.monotonic())
            os.write(fd, b"SECRET")
            os.close(fd)
    watcher = threading.Thread(target=watch, daemon=True)
    watcher.start()
    try:
        run = RunInProgress(rig, ros)
        xml = urdf(head=f'<?xml version="1.0"?><!DOCTYPE robot [<!ENTITY s SYSTEM '
                        f'"file://{fifo}">]>').replace('<link name="a"/>',
                                                       '<link name="a"><!-- &s; --></link>')
        xml = xml.replace('name="r"', 'name="&s;"')
        run.refused(lambda: run.r.description_pub.publish(String(data=xml)), KEPT,
                    "entity declarations are not accepted")
        run.survived()
    finally:
        stop.set()
        watcher.join(timeout=5)
    assert opened == [], "the parser opened the file named by the external entity"
    assert "SECRET" not in "".join(text for _, text, _ in run.r.logs)


# ---------------------------------------------------------------------- target_pose
def test_megabyte_frame_id_is_refused_and_cut_in_the_log(rig, ros):
    """Case 9: a target with a 1 MB frame_id is flagged as an unknown frame; the log line and
    the diagnostics hold the name cut to 80 characters with its length."""
    run = RunInProgress(rig, ros)
    r, frame = run.r, "f" * 2 ** 20
    n_flags = len(r.flags)
    stamp = {}

    def send():
        stamp["s"] = r.send(make_transform(TOOL_DOWN, [0.4, 0.1, 0.3]), frame_id=frame)
    line = run.refused(send, "invalid target: unknown frame", "(1048576 characters)")
    assert len(line) < 2000 and "f" * 81 not in line, len(line)
    assert r.spin_until(lambda: stamp["s"] in r.diags and len(r.flags) > n_flags)
    d = r.diags[stamp["s"]]
    assert r.flags[n_flags] is True and d["outcome"] == "rejected"
    assert d["frame_id"] == "f" * 80 + "... (1048576 characters)"
    assert len(d["reason"]) < 2000
    run.survived()


def pose(x, y, z, q=(1.0, 0.0, 0.0, 0.0)):
    return pose_msg(x, y, z, q)


@pytest.mark.parametrize("x, outcome, words", [
    (1e308, "failed", "out of reach"), (-1e308, "failed", "out of reach"),
    (5e-324, "solved", "converged"), (-0.0, "solved", "converged")],
    ids=["1e308", "-1e308", "subnormal", "minus-zero"])
def test_extreme_coordinates_are_answered(rig, ros, x, outcome, words):
    """Case 10: +-1e308 is out of reach (flag raised, no setpoint); a subnormal or -0.0
    coordinate is a plain number near 0 and is solved. The node goes on solving."""
    r = rig()
    chain = ros.chains[UR5]
    msg = pose(x, 0.3, 0.3)  # tool down (x axis flipped): reachable for x ~ 0
    out = r.solve(msg=msg)
    assert out.diag["outcome"] == outcome and words in out.diag["reason"], out.diag
    assert out.flag is (outcome != "solved")
    if outcome == "solved":
        assert out.setpoints  # capped steps toward it (the harness checks every pair)
        assert_reaches(chain, out.setpoints[-1].position, make_transform(
            np.diag([1.0, -1.0, -1.0]), [x, 0.3, 0.3]), ETOL, OTOL)
    T = make_transform(TOOL_DOWN, [0.45, 0.1, 0.35])
    out = r.solve(T)
    assert out.flag is False and out.setpoints  # its flag follows every earlier one
    assert_reaches(chain, out.setpoints[-1].position, T, ETOL, OTOL)


def test_huge_orientation_component_is_rejected(rig, ros):
    """Case 10, in the quaternion: a component of 1e308 (its norm overflows) is refused."""
    run = RunInProgress(rig, ros)
    run.refused(lambda: run.r.send(msg=pose(0.4, 0.1, 0.3, (0.0, 0.0, 1e308, 1.0))),
                "invalid target: the orientation quaternion has norm inf")
    run.survived()


def test_burst_of_ten_thousand_targets(rig, ros):
    """Case 13: 10,000 targets within about a second. Every target the node took is answered
    by one flag or counted as dropped (exactly), the newest is answered, and the node then
    solves the next target; RSS stays bounded."""
    r = rig()
    chain = ros.chains[UR5]
    assert r.solve(make_transform(TOOL_DOWN, [0.4, 0.0, 0.3])).flag is False  # kernels loaded
    gc.collect()
    rss0 = rss_kib()
    msgs = []
    for i in range(10_000):
        a = 2 * math.pi * i / 10_000
        msgs.append(pose(0.45 + 0.1 * math.cos(a), 0.1 + 0.1 * math.sin(a), 0.35,
                         (1.0, 0.0, 0.0, 0.0)))
    t0 = time.monotonic()
    stamps = []
    for i, msg in enumerate(msgs):
        stamps.append(r.send(msg=msg))
        if i % 50 == 0:
            ros.executor.spin_once(timeout_sec=0.0)
    took = time.monotonic() - t0
    assert r.spin_until(lambda: stamps[-1] in r.diags), "the newest target was not answered"
    last = r.diags[stamps[-1]]
    assert last["outcome"] == "solved"
    barrier = make_transform(TOOL_DOWN, [0.4, 0.0, 0.3])
    out = r.solve(barrier)  # its flag comes after every earlier flag (one topic)
    assert out.flag is False and out.setpoints
    received, dropped = int(out.diag["targets_received"]), int(out.diag["targets_dropped"])
    assert 1 <= received - 1 <= len(msgs)
    assert len(r.flags) + dropped == received
    assert r.flags == [False] * len(r.flags)
    assert int(out.diag["targets_solved"]) == len(r.flags)
    assert_reaches(chain, out.setpoints[-1].position, barrier, ETOL, OTOL)
    del msgs
    gc.collect()
    grew = rss_kib() - rss0
    assert grew <= RSS_BOUND, f"RSS grew by {grew / 1024:.0f} MB"
    print(f"burst: 10000 targets sent in {took:.2f} s, {received - 1} taken by the node, "
          f"{dropped} dropped, {len(r.flags) - 1} answered")


# ---------------------------------------------------------------------- joint_states
def test_joint_states_with_100000_names(rig, ros):
    """Case 11: 100,000 names without the chain's joints are refused (the log line cut);
    100,000 names with them are read, and only the robot's own joints are kept."""
    run = RunInProgress(rig, ros, use_joint_states=True, joint_states_timeout=0.0)
    r = run.r
    measured = dict(r.node.ik.measured)
    assert r.spin_until(lambda: r.joint_pub.get_subscription_count() > 0)
    names = [f"extra_{i}" for i in range(100_000)]
    msg = JointState(name=names, position=[0.0] * len(names))
    line = run.refused(lambda: r.joint_pub.publish(msg), "joint_states message ignored: "
                       "missing joints", "... (100000 in all)")
    assert len(line) < 3000, len(line)
    assert r.node.ik.measured == measured  # the last good message still seeds
    q_now = list(r.setpoints[-1].position)
    good = JointState(name=names + list(UR5), position=[0.0] * len(names) + q_now)
    r.joint_pub.publish(good)
    assert r.spin_until(lambda: [r.node.ik.measured[n] for n in UR5] == q_now)
    assert sorted(r.node.ik.measured) == sorted(UR5)
    del msg, good
    run.survived()


# ---------------------------------------------------------------------- parameters
def numeric_parameters(node):
    """(name, type, lower, upper) of every declared double or integer parameter."""
    out = []
    for name in sorted(node.list_parameters([], 0).names):  # every declared parameter
        d = node.describe_parameter(name)
        if d.type == ParameterType.PARAMETER_DOUBLE and d.floating_point_range:
            rng = d.floating_point_range[0]
            out.append((name, float, rng.from_value, rng.to_value))
        elif d.type == ParameterType.PARAMETER_INTEGER and d.integer_range:
            rng = d.integer_range[0]
            out.append((name, int, rng.from_value, rng.to_value))
    return out


def test_every_numeric_parameter_refuses_nan_inf_and_out_of_range(rig, ros):
    """Case 12: every numeric parameter set to NaN, +inf, -inf (doubles), and just outside
    its range is refused with a reason; the values stay, the run in progress survives."""
    run = RunInProgress(rig, ros)
    r = run.r
    numeric = numeric_parameters(r.node)
    assert len(numeric) >= 20, numeric
    before = {name: r.node.get_parameter(name).value for name, *_ in numeric}
    tried = 0
    for k in range(5):  # one service call per kind of bad value, every parameter in it
        bad = {}
        for name, kind, lo, hi in numeric:
            span = max(hi - lo, 1.0)
            values = ([math.nan, math.inf, -math.inf, lo - span, hi + span] if kind is float
                      else [lo - 1, hi + 1])
            if k < len(values):
                bad[name] = values[k]
        results = r.set_params(**bad)
        assert len(results) == len(bad)
        for (name, value), res in zip(bad.items(), results):
            assert not res.successful and res.reason, (name, value, res)
            tried += 1
    for name in before:
        assert r.node.get_parameter(name).value == before[name], name
    assert run.running(), "the run ended during the parameter attempts: make it longer"
    run.survived()
    print(f"{tried} refused parameter values over {len(numeric)} parameters")


# ---------------------------------------------------------------------- fuzz
any_float = st.one_of(st.floats(allow_nan=True, allow_infinity=True),
                      st.floats(-1.0, 1.0), st.sampled_from([0.0, -0.0, 5e-324, 1e308, -1e308]))
names = st.one_of(st.text(max_size=40), st.sampled_from(UR5 + ("", "base_link", "tool0",
                                                                "/base_link", "wrist_3_link")))


@st.composite
def poses(draw):
    """A PoseStamped with any field values: wild, or a reachable pose in a known frame."""
    msg = PoseStamped()
    pick = draw(st.integers(0, 9))  # mostly known frames and sane numbers, so solves happen
    msg.header.frame_id = draw(
        st.sampled_from(["", "base_link", "/base_link", "base", "tool0", "wrist_3_link"])
        if pick < 6 else names if pick < 8 else st.text(min_size=100, max_size=3000))
    p, o = msg.pose.position, msg.pose.orientation
    if draw(st.integers(0, 3)) > 0:
        p.x, p.y, p.z = (draw(st.floats(-0.5, 0.5)) for _ in range(3))
        q = np.array([draw(st.floats(-1, 1)) for _ in range(4)])
        q = q / np.linalg.norm(q) if np.linalg.norm(q) > 1e-3 else np.array([1.0, 0, 0, 0])
        o.x, o.y, o.z, o.w = (float(v) for v in q)
    else:
        p.x, p.y, p.z = (draw(any_float) for _ in range(3))
        o.x, o.y, o.z, o.w = (draw(any_float) for _ in range(4))
    return msg


@st.composite
def joint_states(draw):
    """A JointState with any names and any (possibly mismatched) arrays."""
    n = draw(st.integers(0, 10))
    msg = JointState()
    msg.name = draw(st.lists(names, min_size=0, max_size=n))
    for field in ("position", "velocity", "effort"):
        setattr(msg, field, draw(st.lists(any_float, max_size=n)))
    if draw(st.booleans()):  # the chain's joints, well formed but at any values
        msg.name, msg.position = list(UR5), [draw(any_float) for _ in UR5]
        msg.velocity, msg.effort = [], []
    return msg


@settings(max_examples=60, deadline=None, derandomize=True, database=None,
          suppress_health_check=[HealthCheck.function_scoped_fixture, HealthCheck.too_slow])
@given(pose=poses(), js=st.one_of(st.none(), joint_states()))
def test_fuzzed_targets_and_joint_states(rig, ros, pose, js):
    """Hypothesis over every field of PoseStamped and JointState, sent to one node: it never
    dies, every setpoint it publishes passes the checks (the harness checks each one), and
    every target it finishes is answered with exactly one flag, False only when solved."""
    global FUZZ_RIG
    if FUZZ_RIG is None or FUZZ_RIG[0] is not rig:  # one node for all examples of this test
        FUZZ_RIG = (rig, rig(use_joint_states=True, joint_states_timeout=0.0,
                             max_iterations=3000))
    r = FUZZ_RIG[1]
    if js is not None:
        r.joint_pub.publish(js)
    n_flags = len(r.flags)
    stamp = r.send(msg=pose)
    assert r.spin_until(lambda: stamp in r.diags and len(r.flags) > n_flags), "no answer"
    d = r.diags[stamp]
    assert d["outcome"] in ("solved", "failed", "rejected"), d
    assert r.spin_until(lambda: len(r.flags) == n_flags + 1)
    assert r.flags[-1] is (d["outcome"] != "solved"), d
    assert r.node.context.ok()
    r.assert_setpoints_ok()


FUZZ_RIG = None


# ---------------------------------------------------------------------- robot changes
ROBOT_CHANGES = 1000  # issue 12: 1,000 changes, alternating two robots


def test_alternating_robot_descriptions_do_not_grow_rss(rig, ros):
    """ROBOT_CHANGES robot_description messages alternating two robots (ur5, panda) each
    replace the robot (the barrier: the chain is the new one before the next is sent); after
    a warm-up of 20 changes the RSS grows by at most 20 MB, and the last robot solves."""
    from blind_search_ik.core.robots import robot_urdf

    r = rig(robot="")  # no robot parameter: the robot_description topic is the source
    xmls = [robot_urdf("panda"), robot_urdf("ur5")]
    firsts = ["panda_joint1", "shoulder_pan_joint"]
    rss_warm = None
    for i in range(ROBOT_CHANGES):
        # The same text twice is ignored (no change): a trailing comment makes each one new.
        r.description_pub.publish(String(data=xmls[i % 2] + f"<!-- {i} -->"))
        assert r.spin_until(lambda: r.node.ik.setup is not None
                            and r.node.ik.setup.chain.joint_names[0] == firsts[i % 2]
                            and r.node.ik.setup.model.urdf_xml.endswith(f"<!-- {i} -->")), i
        if i == 19:
            gc.collect()
            rss_warm = rss_kib()
    gc.collect()
    grew = rss_kib() - rss_warm
    assert grew <= 20 * 1024, f"RSS grew by {grew / 1024:.1f} MB over {ROBOT_CHANGES} changes"
    print(f"{ROBOT_CHANGES} robot changes: RSS {rss_warm / 1024:.0f} MB after 20, "
          f"{grew / 1024:+.1f} MB at the end")
    chain = r.node.ik.setup.chain  # the topic's ur5: its chain ends where the URDF branches
    T = chain.fk(chain.mid + 0.1)
    out = r.solve(T)
    assert out.flag is False and out.setpoints
    assert_reaches(chain, out.setpoints[-1].position, T, ETOL, OTOL)
