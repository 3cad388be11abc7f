"""The node in direct mode: targets, the error flag, bad targets, frames, newest wins."""

import math

import numpy as np
import pytest

from blind_search_ik.core.kinematics import make_transform
from setpoint_checks import assert_reaches

UR5_JOINTS = ("shoulder_pan_joint", "shoulder_lift_joint", "elbow_joint", "wrist_1_joint",
              "wrist_2_joint", "wrist_3_joint")
from blind_search_ik.core.robots import TOOL_DOWN  # noqa: E402
from ros_harness import pose_msg
from core_helpers import ETOL, OTOL


def tool_down(xyz):
    """Tool-pointing-down target at ``xyz`` [m] in the ur5 base frame."""
    return make_transform(TOOL_DOWN, xyz)


def rot_z(a):
    c, s = math.cos(a), math.sin(a)
    return np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])


def ur5(ros):
    return ros.chains[UR5_JOINTS]


def test_target_gives_setpoint_within_tolerance(rig, ros):
    """A reachable target far from the start (mid-limits) goes out as JointStates for the
    chain's joints, capped steps at control_rate (the harness checks each), as many as the
    slowest joint needs ramping up and down, and the last one's FK meets the tolerances."""
    r = rig()
    T = tool_down([0.45, 0.1, 0.35])
    out = r.solve(T)
    assert out.flag is False
    sp = out.setpoints[-1]
    assert tuple(sp.msg.name) == UR5_JOINTS
    assert_reaches(ur5(ros), sp.position, T, ETOL, OTOL)
    chain = ur5(ros)
    steps = np.max(np.abs(np.array(sp.position) - chain.mid) / (chain.velocity / 50.0))
    # at least the periods the slowest joint needs at its cap, plus at most a ramp up and a
    # ramp down of acceleration_time (0.2 s = 10 periods) each
    assert steps > 2 and math.ceil(steps) < len(out.setpoints) <= math.ceil(steps) + 22
    d = out.diag
    assert d["outcome"] == "solved" and d["reason"] == "converged"
    for key in ("position_error", "orientation_error", "iterations", "solve_time"):
        assert math.isfinite(float(d[key])), key
    assert float(d["position_error"]) <= ETOL


def test_unreachable_target_flags_and_node_goes_on(rig, ros):
    """An out-of-reach target raises the flag with no setpoint; the next good target is solved."""
    r = rig()
    out = r.solve(tool_down([1.6, 0.0, 0.3]))
    assert out.flag is True and out.setpoints == []
    assert "out of reach" in out.diag["reason"]
    T = tool_down([0.4, -0.1, 0.3])
    out = r.solve(T)
    assert out.flag is False
    assert_reaches(ur5(ros), out.setpoints[-1].position, T, ETOL, OTOL)


def _pose(x=0.45, y=0.1, z=0.35, q=(0.0, 0.0, 0.0, 1.0)):
    return pose_msg(x, y, z, q)


@pytest.mark.parametrize("msg, why", [
    (_pose(x=float("nan")), "NaN"),
    (_pose(z=float("inf")), "NaN or inf"),
    (_pose(q=(0.0, float("nan"), 0.0, 1.0)), "NaN"),
    (_pose(q=(0.0, 0.0, 0.0, 0.0)), "zero quaternion"),
    (_pose(q=(0.0, 0.0, 0.0, 1.01)), "unit quaternion"),
    (_pose(q=(0.5, 0.5, 0.5, 0.4)), "unit quaternion"),
], ids=["nan-position", "inf-position", "nan-quaternion", "zero-quaternion", "norm-1.01",
        "norm-0.94"])
def test_invalid_target_flags_and_node_goes_on(rig, ros, msg, why):
    """An invalid PoseStamped raises the flag with its reason and no setpoint; the node then solves
    a good target."""
    r = rig()
    out = r.solve(msg=msg)
    assert out.flag is True and out.setpoints == []
    assert out.diag["outcome"] == "rejected" and why in out.diag["reason"]
    T = tool_down([0.45, 0.1, 0.35])
    out = r.solve(T)
    assert out.flag is False and out.setpoints  # capped steps; the harness checks each pair
    assert_reaches(ur5(ros), out.setpoints[-1].position, T, ETOL, OTOL)


def test_quaternion_within_documented_bound_is_normalised(rig, ros):
    """A quaternion whose norm is off by less than 1e-3 is accepted and treated as normalised."""
    r = rig()
    T = tool_down([0.45, 0.1, 0.35])
    msg = _pose(0.45, 0.1, 0.35)
    from blind_search_ik.core.kinematics import matrix_to_quat_xyzw
    q = matrix_to_quat_xyzw(TOOL_DOWN) * (1 + 5e-4)
    o = msg.pose.orientation
    o.x, o.y, o.z, o.w = (float(v) for v in q)
    out = r.solve(msg=msg)
    assert out.flag is False
    assert_reaches(ur5(ros), out.setpoints[-1].position, T, ETOL, OTOL)


def test_empty_and_base_frames_are_used_as_is(rig, ros):
    """frame_id "", "base_link" and "/base_link" all mean the chain's base frame."""
    r = rig()
    for frame, xyz in (("", [0.45, 0.1, 0.35]), ("base_link", [0.4, 0.15, 0.3]),
                       ("/base_link", [0.5, 0.05, 0.3])):
        T = tool_down(xyz)
        out = r.solve(T, frame_id=frame)
        assert out.flag is False, frame
        assert_reaches(ur5(ros), out.setpoints[-1].position, T, ETOL, OTOL)


def test_target_in_fixed_side_link_is_transformed(rig, ros):
    """A target in the URDF's "base" link (base_link turned by pi about z) is transformed into
    base_link."""
    r = rig()
    T_in_base = tool_down([-0.45, -0.1, 0.35])
    out = r.solve(T_in_base, frame_id="base")
    assert out.flag is False
    expected = make_transform(rot_z(math.pi)) @ T_in_base  # from ur5.urdf: rpy 0 0 pi
    assert_reaches(ur5(ros), out.setpoints[-1].position, expected, ETOL, OTOL)


def test_target_in_moving_link_uses_current_joints(rig, ros):
    """A target in the tool0 frame is resolved at the current joints (the last setpoint)."""
    r = rig()
    chain = ur5(ros)
    out = r.solve(tool_down([0.45, 0.1, 0.35]))
    q_now = np.array(out.setpoints[-1].position)
    offset = make_transform(rot_z(0.3), [0.0, 0.02, 0.03])  # 3 cm along the tool axis
    out = r.solve(offset, frame_id="tool0")
    assert out.flag is False
    assert_reaches(chain, out.setpoints[-1].position, chain.fk(q_now) @ offset, ETOL, OTOL)


def test_unknown_frame_is_rejected(rig, ros):
    """A target in an unknown frame raises the flag, names the known frames, publishes nothing."""
    r = rig()
    out = r.solve(tool_down([0.45, 0.1, 0.35]), frame_id="world")
    assert out.flag is True and out.setpoints == []
    reason = out.diag["reason"]
    assert "unknown frame 'world'" in reason and "tool0" in reason and "base_link" in reason
    T = tool_down([0.45, 0.1, 0.35])
    out = r.solve(T)
    assert out.flag is False and out.setpoints  # capped steps; the harness checks each pair
    assert_reaches(ur5(ros), out.setpoints[-1].position, T, ETOL, OTOL)


def test_newest_target_wins(rig, ros):
    """Targets sent faster than they are solved are not queued: the last one is solved, older
    ones are dropped, and every target the node took is either answered by one flag or counted
    as dropped."""
    r = rig()
    targets = [tool_down([0.35 + 0.04 * i, 0.1, 0.3]) for i in range(6)]
    stamps = []
    for i, T in enumerate(targets):
        # Wait only until the node took the target (none is lost in the depth-1 queue), not
        # for its answer: the next one may arrive while it is still waiting, and replace it.
        stamps.append(r.send(T))
        assert r.spin_until(lambda: r.node.ik.stats["received"] == i + 1), i
    assert r.spin_until(lambda: stamps[-1] in r.diags)
    last = r.diags[stamps[-1]]
    received, dropped = int(last["targets_received"]), int(last["targets_dropped"])
    assert received == len(targets) and last["outcome"] == "solved"
    assert int(last["targets_solved"]) == len(targets) - dropped
    assert int(last["targets_failed"]) == 0 and int(last["targets_rejected"]) == 0
    # A later target is the barrier: its flag comes after every earlier flag (one topic).
    barrier = tool_down([0.45, 0.1, 0.35])
    out = r.solve(barrier)
    assert out.flag is False and int(out.diag["targets_dropped"]) == dropped
    assert len(r.flags) + dropped == len(targets) + 1
    assert r.flags == [False] * (len(targets) - dropped + 1)
    answered = [s for s in stamps if s in r.diags]
    assert len(answered) == len(targets) - dropped and answered[-1] == stamps[-1]
    before_barrier = r.setpoints[-len(out.setpoints) - 1]  # the last command before its run
    assert_reaches(ur5(ros), before_barrier.position, targets[-1], ETOL, OTOL)
    assert_reaches(ur5(ros), r.setpoints[-1].position, barrier, ETOL, OTOL)


def test_outcome_carries_the_numbers_of_each_solve(rig, ros):
    """Each target's outcome (the sink behind the flag and the log) holds errors, iterations,
    solve time, reason and counters; the numbers are those of the same solve run here."""
    from blind_search_ik import BlindSearchSolver, Tracker
    from core_helpers import untimed

    r = rig()  # untimed: bounded by iterations, the same count as the solve below
    from blind_search_ik.ros.conversions import pose_stamped, target_matrix

    T = tool_down([0.45, 0.1, 0.35])
    chain = ur5(ros)
    T_sent, _ = target_matrix(pose_stamped(T, ""))  # what the node gets: T through a message
    expected = Tracker(BlindSearchSolver(chain, untimed())).solve(T_sent, chain.mid)
    assert expected.success and expected.iterations > 0
    ok = r.solve(T).diag
    bad = r.solve(tool_down([2.0, 0.0, 0.0])).diag
    assert ok["outcome"] == "solved" and ok["message"] == ok["reason"] == "converged"
    assert int(ok["iterations"]) == expected.iterations
    assert float(ok["position_error"]) == pytest.approx(expected.position_error, rel=1e-5,
                                                        abs=1e-12)
    assert 0 < float(ok["solve_time"]) < 1e3 and int(ok["solves"]) == 1
    assert bad["outcome"] == "failed" and bad["message"] == bad["reason"]
    assert bad["reason"].startswith("out of reach")
    assert int(bad["targets_received"]) == 2 and int(bad["targets_solved"]) == 1
    assert int(bad["targets_failed"]) == 1 and int(bad["targets_rejected"]) == 0
    assert int(bad["targets_dropped"]) == 0


def test_each_kind_of_failure_is_logged_within_one_second(rig, ros):
    """Failure warnings are throttled per outcome code, not all together: a NaN target, an
    unknown-frame target and an out-of-reach target sent one after the other (well within
    1 s) each get their warning in the node's log."""
    r = rig()
    start = len(r.logs)
    cases = [(dict(msg=_pose(x=float("nan"))), "NaN"),
             (dict(T=tool_down([0.45, 0.1, 0.35]), frame_id="world"), "unknown frame 'world'"),
             (dict(T=tool_down([1.6, 0.0, 0.3])), "out of reach")]
    for kwargs, _ in cases:
        assert r.solve(**kwargs).flag is True
    stamps = [r.wait_for_log_entry(words, start=start)[2] for _, words in cases]
    print(f"the three warnings came {max(stamps) - min(stamps):.3f} s apart")


def test_failure_warning_throttle_is_per_kind():
    """The throttle lets one warning per kind through per second: a second one of the same
    kind within the second is held back, one of another kind is not, and the first kind is
    let through again once its second is over."""
    from blind_search_ik.ros.node_outputs import WARNING_PERIOD, NodeOutputs

    out = NodeOutputs()
    assert out._warning_due(-31, now=100.0)
    assert not out._warning_due(-31, now=100.0 + 0.5 * WARNING_PERIOD)
    assert out._warning_due(-16, now=100.0 + 0.5 * WARNING_PERIOD)
    assert out._warning_due(-21, now=100.0 + 0.6 * WARNING_PERIOD)
    assert not out._warning_due(-16, now=100.0 + 0.9 * WARNING_PERIOD)
    assert out._warning_due(-31, now=100.0 + WARNING_PERIOD)
