"""Hostile input at the ROS boundary (13 cases), in process.

Each case runs while a servo run is in progress. The input must be refused (or, for
numbers that are merely extreme, answered) with a clear reason in the node's log while
that run is still going; the run must then end solved on its target, the robot must be
the same, and the process' RSS must not have grown by more than RSS_BOUND. The node's log
is read back from /rosout (the harness' ``wait_for_log``), so every "it was refused" is
positive evidence, never a silence. The inputs and the run are in hostile_cases.py; how
soon each is refused (within 1 s) is a pass mark of bench/timing_marks.py, not a test.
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
from blind_search_ik.core.robots import TOOL_DOWN
from blind_search_ik.core.urdf import MAX_URDF_CHARS
from hostile_cases import (DESCRIPTIONS, ENTITIES, ETOL, FIFTY_MB, HUGE_QUATERNION,
                           HUGE_QUATERNION_WORDS, JOINT_STATES_PARAMS, KEPT, MANY_NAMES,
                           MANY_NAMES_WORDS, MEGABYTE_FRAME, MEGABYTE_FRAME_TARGET,
                           MEGABYTE_FRAME_WORDS, NO_LINKS, OTOL, RSS_BOUND, UR5, RunInProgress,
                           external_entity, pose, rss_kib)
from setpoint_checks import assert_reaches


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
    run.refused(lambda: run.r.description_pub.publish(String(data=NO_LINKS[0])), KEPT,
                NO_LINKS[1])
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
        run.refused(lambda: pub.publish(String(data=NO_LINKS[0])), KEPT, NO_LINKS[1])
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
        xml = external_entity(fifo)
        run.refused(lambda: run.r.description_pub.publish(String(data=xml)), KEPT, ENTITIES)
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
    r = run.r
    n_flags = len(r.flags)
    stamp = {}

    def send():
        stamp["s"] = r.send(MEGABYTE_FRAME_TARGET, frame_id=MEGABYTE_FRAME)
    line = run.refused(send, *MEGABYTE_FRAME_WORDS)
    assert len(line) < 2000 and "f" * 81 not in line, len(line)
    assert r.spin_until(lambda: stamp["s"] in r.diags and len(r.flags) > n_flags)
    d = r.diags[stamp["s"]]
    assert r.flags[n_flags] is True and d["outcome"] == "rejected"
    assert d["frame_id"] == "f" * 80 + "... (1048576 characters)"
    assert len(d["reason"]) < 2000
    run.survived()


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
    run.refused(lambda: run.r.send(msg=pose(0.4, 0.1, 0.3, HUGE_QUATERNION)),
                *HUGE_QUATERNION_WORDS)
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
    run = RunInProgress(rig, ros, **JOINT_STATES_PARAMS)
    r = run.r
    measured = dict(r.node.ik.measured)
    assert r.spin_until(lambda: r.joint_pub.get_subscription_count() > 0)
    names = MANY_NAMES
    msg = JointState(name=names, position=[0.0] * len(names))
    line = run.refused(lambda: r.joint_pub.publish(msg), *MANY_NAMES_WORDS)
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
ROBOT_CHANGES = 1000  # 1,000 changes, alternating two robots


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
