"""The compute_ik service and the ik_result topic, in process; and that a long solve on one
does not hold up the others (the node on a multi-threaded executor)."""

import math
import os
import subprocess
import sys

import numpy as np
import pytest
from builtin_interfaces.msg import Time
from geometry_msgs.msg import PoseStamped

from blind_search_ik import SearchConfig
from blind_search_ik.app import outcomes as oc
from blind_search_ik.app.targets import pose_matrix
from blind_search_ik.core.kinematics import make_transform, matrix_to_quat_xyzw
from blind_search_ik.core.pose_error import orientation_error
from blind_search_ik.core.robots import TOOL_DOWN
from blind_search_ik.core.search import BlindSearchSolver
from ros_harness import TIMEOUT
from setpoint_checks import assert_reaches, setpoint_problems
from core_helpers import ETOL, OTOL, require_interfaces

from core_helpers import IMPORT_ROOT, package_env  # noqa: E402
UR5_JOINTS = ("shoulder_pan_joint", "shoulder_lift_joint", "elbow_joint", "wrist_1_joint",
              "wrist_2_joint", "wrist_3_joint")
GOOD = [0.45, 0.1, 0.35]
# Tool down at the base origin: inside the reach sphere but unreachable (the UR5's wrist
# offset keeps the tool 0.108 m away), so with restarts enough a solve runs until its time
# budget is spent.
SLOW = [0.0, 0.0, 0.0]
SLOW_PARAMS = dict(restarts=100000, max_iterations=10000000)


@pytest.fixture(autouse=True)
def _interfaces(ros):
    require_interfaces()


def tool_down(xyz):
    return make_transform(TOOL_DOWN, xyz)


def ur5(ros):
    return ros.chains[UR5_JOINTS]


def solved_T(T):
    """The matrix the node solves for: ``T`` through its ROS quaternion (to the last bit)."""
    return pose_matrix(T[:3, 3], matrix_to_quat_xyzw(T[:3, :3]))


def assert_real_errors(chain, answer, T):
    """The answer's joints are a valid setpoint and its errors are their forward kinematics'."""
    q, T = np.array(answer.solution.position), solved_T(T)
    assert tuple(answer.solution.name) == tuple(chain.joint_names)
    assert setpoint_problems(chain, q) == []
    T_tip = chain.fk(q)
    assert answer.position_error == pytest.approx(np.linalg.norm(T_tip[:3, 3] - T[:3, 3]),
                                                  rel=1e-9, abs=1e-15)
    assert answer.orientation_error == pytest.approx(orientation_error(T_tip[None], T)[0],
                                                     rel=1e-9, abs=1e-15)


def code_name(code):
    return oc.CODE_NAMES.get(code, str(code))


# ------------------------------------------------------------------ service answers
def test_service_solves_with_the_real_errors(rig, ros):
    """A reachable pose: SUCCESS, the chain's joints within the limits, errors that are the FK
    errors of those joints and within the tolerances."""
    r = rig()
    T = tool_down(GOOD)
    a = r.ask(T, "base_link")
    assert a.error_code == oc.SUCCESS and a.message == "converged"
    assert_real_errors(ur5(ros), a, T)
    assert a.position_error <= ETOL and a.orientation_error <= OTOL
    assert a.iterations > 0 and a.solve_time > 0


def _msg(xyz=GOOD, q=None, frame=""):
    msg = PoseStamped()
    msg.header.frame_id = frame
    p, o = msg.pose.position, msg.pose.orientation
    p.x, p.y, p.z = (float(v) for v in xyz)
    o.x, o.y, o.z, o.w = (float(v) for v in (matrix_to_quat_xyzw(TOOL_DOWN) if q is None else q))
    return msg


@pytest.mark.parametrize("kwargs, code, why", [
    (dict(msg=_msg([2.0, 0.0, 0.0])), oc.NO_IK_SOLUTION, "out of reach"),
    (dict(msg=_msg(SLOW), timeout=0.2), oc.TIMED_OUT, "time budget spent"),
    (dict(msg=_msg([0.45, math.nan, 0.35])), oc.INVALID_GOAL_CONSTRAINTS, "NaN"),
    (dict(msg=_msg(q=(0.0, 0.0, 0.0, 0.0))), oc.INVALID_GOAL_CONSTRAINTS, "zero quaternion"),
    (dict(msg=_msg(q=(0.0, 0.0, 0.0, 1.01))), oc.INVALID_GOAL_CONSTRAINTS, "unit quaternion"),
    (dict(msg=_msg(frame="world")), oc.FRAME_TRANSFORM_FAILURE, "unknown frame 'world'"),
    (dict(msg=_msg(), seed=(UR5_JOINTS[:5], [0.0] * 5)), oc.INVALID_ROBOT_STATE,
     "lacks chain joints ['wrist_3_joint']"),
    (dict(msg=_msg(), seed=(UR5_JOINTS, [0.0] * 5)), oc.INVALID_ROBOT_STATE, "lengths must match"),
    (dict(msg=_msg(), seed=(UR5_JOINTS, [0.0] * 5 + [math.inf])), oc.INVALID_ROBOT_STATE,
     "NaN or inf"),
    (dict(msg=_msg(), timeout=-1.0), oc.FAILURE, "invalid timeout"),
], ids=["out-of-reach", "timed-out", "nan", "zero-quaternion", "non-unit-quaternion",
        "unknown-frame", "missing-joint", "lengths", "inf-seed", "bad-timeout"])
def test_service_failure_codes(rig, ros, kwargs, code, why):
    """Each failure code from a request that causes it; the message says why, and the joints
    are still a valid best effort for the chain. The budgets in iterations and restarts are
    out of reach (SLOW_PARAMS), so only the time budget can end the slow target's solve."""
    r = rig(**SLOW_PARAMS)
    a = r.ask(**kwargs)
    assert code_name(a.error_code) == code_name(code), a.message
    assert why in a.message
    q = np.array(a.solution.position)
    assert tuple(a.solution.name) == UR5_JOINTS and setpoint_problems(ur5(ros), q) == []


def test_service_iteration_budget_and_limits_are_no_ik_solution(rig, ros):
    """Not converged within max_iterations is NO_IK_SOLUTION (not TIMED_OUT); the message
    says which budget."""
    r = rig(max_iterations=3)
    a = r.ask(tool_down([0.3, -0.3, 0.2]))
    assert a.error_code == oc.NO_IK_SOLUTION
    assert a.message.startswith("not converged: iteration budget spent after 3 iterations")


def test_service_seed_by_name_in_any_order(rig, ros):
    """A seed is matched by name: reversed order plus a joint the chain does not use gives
    the solve from that seed exactly (the solver is deterministic)."""
    r = rig()
    chain = ur5(ros)
    seed = np.array([0.3, -1.2, 1.4, -1.6, -1.5, 0.2])
    T = tool_down([0.35, -0.2, 0.3])
    names = list(UR5_JOINTS[::-1]) + ["gripper_joint"]
    a = r.ask(T, seed=(names, list(seed[::-1]) + [0.7]))
    ref = BlindSearchSolver(chain, SearchConfig()).solve(solved_T(T), seed)
    assert a.error_code == oc.SUCCESS
    assert np.array_equal(np.array(a.solution.position), ref.q)
    assert a.iterations == ref.iterations
    assert_real_errors(chain, a, T)
    empty = r.ask(T)  # the node's current joints (mid-limits) seed this one
    ref_mid = BlindSearchSolver(chain, SearchConfig()).solve(solved_T(T), chain.mid)
    assert np.array_equal(np.array(empty.solution.position), ref_mid.q)


def test_service_seed_outside_the_limits_is_clamped(rig, ros):
    """A seed joint outside its limits is clamped, the answer is the solve from the clamped
    seed, and the message names the joint."""
    r = rig()
    chain = ur5(ros)
    seed = np.array([0.3, -1.2, 7.0, -1.6, -1.5, 0.2])  # elbow_joint limits: +-pi
    T = tool_down([0.35, -0.2, 0.3])
    a = r.ask(T, seed=(UR5_JOINTS, seed))
    assert a.error_code == oc.SUCCESS
    assert "the seed was outside the limits and was clamped for joints ['elbow_joint']" \
        in a.message
    ref = BlindSearchSolver(chain, SearchConfig()).solve(solved_T(T), chain.clamp(seed))
    assert np.array_equal(np.array(a.solution.position), ref.q)


def test_service_timeout_is_honoured(rig, ros):
    """timeout > 0 is the solve's budget; 0 means the node's own timeout parameter. TIMED_OUT
    says the budget ended the solve: at least that budget was spent (how soon after it the
    solve ends is a speed, measured in bench/timing_marks.py)."""
    r = rig(timeout=0.6, **SLOW_PARAMS)
    a = r.ask(tool_down(SLOW), timeout=0.15)
    assert a.error_code == oc.TIMED_OUT
    assert a.solve_time >= 0.15
    a = r.ask(tool_down(SLOW))
    assert a.error_code == oc.TIMED_OUT
    assert a.solve_time >= 0.6


def test_service_moves_nothing(rig, ros):
    """An answer publishes no setpoint, no ik_error and no ik_result, and leaves the node's
    joints as they were: the next setpoints are the next topic target's (in direct mode with
    the caps on, capped steps from the joints before the questions toward its solution)."""
    r = rig()
    chain = ur5(ros)
    first = r.solve(tool_down(GOOD))
    assert first.flag is False
    q_before, last_before = r.node.ik.q.copy(), r.node.ik.dq.copy()
    n_sp, n_flags, n_res = len(r.setpoints), len(r.flags), len(r.results)
    a = r.ask(tool_down([0.3, -0.25, 0.25]))
    assert a.error_code == oc.SUCCESS
    assert not np.allclose(a.solution.position, q_before)
    ros.spin_briefly()
    assert np.array_equal(r.node.ik.q, q_before) and np.array_equal(r.node.ik.dq,
                                                                    last_before)
    # the seed of the node's next solve is still the last setpoint: an empty-seed question
    # about the last target answers with its own joints in no iterations
    again = r.ask(tool_down(GOOD))
    assert again.error_code == oc.SUCCESS and again.iterations == 0
    assert np.array_equal(np.array(again.solution.position), q_before)
    assert len(r.setpoints) == n_sp  # two answers have round-tripped: none came from them
    T2 = tool_down([0.4, 0.2, 0.3])
    out = r.solve(T2)
    assert out.flag is False
    assert len(r.flags) == n_flags + 1
    assert r.spin_until(lambda: len(r.results) == n_res + 1)
    later = r.setpoints[n_sp:]
    # the topic target's only: capped steps from q_before toward its solution (the harness
    # checks the first against q_before under the caps); each one's progress along the
    # joint-space line lies in (0, 1] up to the ramp's last small correction
    line = np.array(later[-1].position) - q_before
    progress = [(np.array(c.position) - q_before) @ line / (line @ line) for c in later]
    assert all(0.0 < p <= 1.01 for p in progress), progress
    assert_reaches(chain, later[-1].position, T2, ETOL, OTOL)


def test_service_frames_are_resolved_at_the_current_joints(rig, ros):
    """A target in the moving tool0 frame is resolved at the node's current joints (its last
    setpoint), not at the seed; the base link and "/base_link" are used as they are."""
    r = rig()
    chain = ur5(ros)
    q_now = np.array(r.solve(tool_down(GOOD)).setpoints[-1].position)
    offset = make_transform(np.eye(3), [0.0, 0.02, 0.03])
    a = r.ask(offset, "tool0", seed=(UR5_JOINTS, chain.mid + 0.3))
    assert a.error_code == oc.SUCCESS
    assert_reaches(chain, a.solution.position, chain.fk(q_now) @ offset, ETOL, OTOL)
    for frame in ("base_link", "/base_link"):
        a = r.ask(tool_down([0.4, 0.1, 0.3]), frame)
        assert a.error_code == oc.SUCCESS
        assert_reaches(chain, a.solution.position, tool_down([0.4, 0.1, 0.3]), ETOL, OTOL)


def test_service_empty_seed_is_the_measured_joints(rig, ros):
    """With use_joint_states, an empty seed means the measured joints: a question about the
    pose at those joints is answered in no iterations with exactly them."""
    r = rig(use_joint_states=True)
    chain = ur5(ros)
    q_meas = np.array([0.4, -1.3, 1.2, -1.4, -1.6, 0.5])
    r.publish_joints(list(UR5_JOINTS[::-1]), q_meas[::-1])
    assert r.spin_until(lambda: r.node.ik.measured is not None)
    a = r.ask(chain.fk(q_meas))
    assert a.error_code == oc.SUCCESS and a.iterations == 0
    assert np.array_equal(np.array(a.solution.position), q_meas)


# ------------------------------------------------------------------ ik_result
def _stamp(i):
    return Time(sec=1000 + i, nanosec=1000 * i + 7)


def test_ik_result_for_every_kind_of_target(rig, ros):
    """Solved, out of reach, invalid and unknown-frame targets: one IkResult each, with the
    target's header verbatim and the code; ik_error unchanged alongside."""
    r = rig()
    chain = ur5(ros)
    cases = [(_msg(GOOD, frame="base_link"), oc.SUCCESS, False),
             (_msg([2.0, 0.0, 0.0]), oc.NO_IK_SOLUTION, True),
             (_msg(q=(0.0, 0.0, 0.0, 0.0), frame="tool0"), oc.INVALID_GOAL_CONSTRAINTS, True),
             (_msg(frame="world"), oc.FRAME_TRANSFORM_FAILURE, True)]
    for i, (msg, code, flag) in enumerate(cases):
        n = len(r.results)
        r.send(msg=msg, stamp=_stamp(i))
        assert r.spin_until(lambda: len(r.results) > n)
        res = r.results[n]
        assert res.header.stamp == _stamp(i) and res.header.frame_id == msg.header.frame_id
        assert code_name(res.error_code) == code_name(code), res.message
        assert r.spin_until(lambda: len(r.flags) > i) and r.flags[i] is flag
        assert tuple(res.solution.name) == UR5_JOINTS
        assert setpoint_problems(chain, res.solution.position) == []
        if code == oc.SUCCESS:
            assert r.spin_until(lambda: bool(r.setpoints))
            assert list(res.solution.position) == list(r.setpoints[-1].position)
            assert_real_errors(chain, res, tool_down(GOOD))
        elif code == oc.NO_IK_SOLUTION:
            assert "out of reach" in res.message and res.iterations > 0
        else:
            assert math.isnan(res.position_error) and "invalid target" in res.message
    ros.spin_briefly()
    assert len(r.results) == len(cases) and len(r.flags) == len(cases)


def test_burst_gives_exactly_one_result_per_target(rig, ros):
    """N targets sent at once: exactly N IkResults whose headers match the targets' one to
    one; the superseded ones say PREEMPTED (and raise no flag), in the order sent; the
    newest is solved."""
    r = rig()
    n = 8
    sent = {}
    for i in range(n):  # no spinning in between: the node takes them in one go
        msg = _msg([0.35 + 0.02 * i, 0.1, 0.3], frame="" if i % 2 else "base_link")
        r.send(msg=msg, stamp=_stamp(i))
        sent[(1000 + i, 1000 * i + 7)] = msg.header.frame_id
    assert r.spin_until(lambda: len(r.results) >= n)
    ros.spin_briefly(10)
    assert len(r.results) == n
    got = {(m.header.stamp.sec, m.header.stamp.nanosec): m for m in r.results}
    assert set(got) == set(sent)  # one to one (distinct stamps)
    assert all(got[k].header.frame_id == frame for k, frame in sent.items())
    codes = [m.error_code for m in r.results]
    assert codes[-1] == oc.SUCCESS and r.results[-1].header.stamp == _stamp(n - 1)
    assert set(codes) <= {oc.SUCCESS, oc.PREEMPTED}
    preempted = [m for m in r.results if m.error_code == oc.PREEMPTED]
    assert all("superseded by a newer target" in m.message for m in preempted)
    stamps = [m.header.stamp.sec for m in preempted]
    assert stamps == sorted(stamps)
    assert len(r.flags) == n - len(preempted)  # ik_error: no flag for a superseded target
    assert all(f is False for f in r.flags)


@pytest.mark.parametrize("mode", ["direct", "servo"])
def test_a_backlog_of_four_is_solved_in_order_a_longer_one_superseded(rig, ros, mode):
    """Targets found queued together: up to BACKLOG_SOLVED (4) are each solved, in the order
    sent (a hiccup, not overload); 6 have the 5 older answered PREEMPTED and the newest
    solved. Servo mode solves only the newest of any backlog (a motion toward an older one
    would be superseded before its first step)."""
    from blind_search_ik.ros.node_inputs import BACKLOG_SOLVED
    assert BACKLOG_SOLVED == 4
    r = rig(mode=mode)
    r.solve(tool_down([0.4, -0.1, 0.3]))  # warm up
    if mode == "servo":
        assert r.spin_until(lambda: r.node.ik.motion is None)
    for n in (4, 6):
        n0 = len(r.results)
        for i in range(n):  # no spinning in between: the node takes them in one go
            r.send(tool_down([0.4, -0.1 + 0.002 * i, 0.3]), stamp=_stamp(10 * n + i))
        assert r.spin_until(lambda: len(r.results) >= n0 + n and r.node.ik.motion is None)
        res = r.results[n0:]
        assert [m.header.stamp for m in res] == [_stamp(10 * n + i) for i in range(n)]
        solved_all = n <= 4 and mode == "direct"
        want = ["SUCCESS"] * n if solved_all else ["PREEMPTED"] * (n - 1) + ["SUCCESS"]
        assert [code_name(m.error_code) for m in res] == want


def test_burst_during_a_long_solve_supersedes_all_but_the_newest(rig, ros):
    """On the multi-threaded node, targets that arrive while a long solve runs are taken at
    once: all but the newest are PREEMPTED right away, then the long one finishes
    (TIMED_OUT), then the newest is solved; one IkResult each, headers one to one."""
    r = rig(threaded=True, timeout=0.8, **SLOW_PARAMS)
    r.solve(tool_down([0.4, -0.1, 0.3]))  # warm up
    n0, f0 = len(r.results), len(r.flags)
    r.send(tool_down(SLOW), stamp=_stamp(0))
    assert r.spin_until(lambda: r.node.ik.stats["received"] == 2 and r.node.ik._pending is None)
    n = 6
    for i in range(1, n + 1):
        r.send(tool_down([0.35 + 0.02 * i, 0.1, 0.3]), stamp=_stamp(i))
    assert r.spin_until(lambda: len(r.results) >= n0 + n + 1)
    ros.spin_briefly(10)
    res = r.results[n0:]
    assert len(res) == n + 1
    assert [m.header.stamp for m in res] == [_stamp(i) for i in range(1, n)] + [_stamp(0),
                                                                              _stamp(n)]
    assert [code_name(m.error_code) for m in res] == ["PREEMPTED"] * (n - 1) + ["TIMED_OUT",
                                                                                "SUCCESS"]
    assert r.flags[f0:] == [True, False]


def test_servo_target_superseded_during_its_motion_is_preempted(rig, ros):
    """In servo mode a target replaced mid-motion gets PREEMPTED (no flag); the new one
    SUCCESS."""
    home = [0.0, -1.57, 1.57, -1.57, -1.57, 0.0]
    r = rig(mode="servo", velocity_limit_scale=0.1, initial_positions=home)
    start = ur5(ros).fk(np.array(home))
    r.send(tool_down(start[:3, 3] + [0.0, -0.15, 0.0]), stamp=_stamp(1))
    assert r.spin_until(lambda: len(r.setpoints) >= 3)
    r.send(tool_down(start[:3, 3] + [0.0, 0.0, -0.03]), stamp=_stamp(2))
    assert r.spin_until(lambda: len(r.results) >= 2, timeout=20.0)
    first, second = r.results[:2]
    assert first.header.stamp == _stamp(1) and first.error_code == oc.PREEMPTED
    assert "during the servo motion" in first.message
    assert second.header.stamp == _stamp(2) and second.error_code == oc.SUCCESS
    assert r.flags == [False]


# ------------------------------------------------------------------ nothing blocks
def _get_param(r, name):
    future = r.params.get_parameters([name])
    assert r.spin_until(future.done), "get_parameters did not answer"
    return future.result().values[0]


def test_service_and_parameters_answer_during_a_long_topic_solve(rig, ros):
    """While a 2 s topic solve runs, compute_ik answers a quick question and get_parameters
    answers; the topic target's result comes after both. Proven by order: the topic solve has
    started before the questions and is still running when both answers are in."""
    r = rig(threaded=True, timeout=2.0, **SLOW_PARAMS)
    assert r.params.wait_for_services(timeout_sec=TIMEOUT)
    r.ask(tool_down(GOOD))  # warm up the service's solver
    r.send(tool_down(SLOW), stamp=_stamp(1))
    assert r.spin_until(lambda: r.node.ik._solving is not None), "the solve did not start"
    a = r.ask(tool_down([0.4, -0.1, 0.3]))
    assert a.error_code == oc.SUCCESS
    value = _get_param(r, "timeout")
    assert value.double_value == 2.0
    assert r.node.ik._solving is not None, "the topic solve ended before both answers came"
    assert r.results == []
    assert r.spin_until(lambda: len(r.results) == 1)
    assert r.results[0].error_code == oc.TIMED_OUT and r.results[0].solve_time >= 2.0


def test_topic_and_parameters_answer_during_a_long_service_solve(rig, ros):
    """While a 2 s compute_ik solve runs, a topic target is solved (its capped setpoints and
    ik_result) and get/set_parameters answer; then the service answers."""
    r = rig(threaded=True, **SLOW_PARAMS)
    assert r.params.wait_for_services(timeout_sec=TIMEOUT)
    r.solve(tool_down(GOOD))  # warm up the node's solvers
    n_sp = len(r.setpoints)
    started = r.node.compute_ik.answerer.solves_started
    future = r.ask_async(tool_down(SLOW), timeout=2.0)
    assert r.spin_until(lambda: r.node.compute_ik.answerer.solves_started == started + 1), \
        "the service's solve did not start"
    # a short move: direct mode streams capped steps at control_rate, and the target's
    # result comes after the last one, well within the service's 2 s
    T = tool_down([GOOD[0], GOOD[1] + 0.02, GOOD[2]])
    r.send(T, stamp=_stamp(5))
    assert r.spin_until(lambda: len(r.results) == 2 and len(r.setpoints) > n_sp)
    assert r.results[-1].error_code == oc.SUCCESS and r.results[-1].header.stamp == _stamp(5)
    assert_reaches(ur5(ros), r.setpoints[-1].position, T, ETOL, OTOL)
    assert _get_param(r, "mode").string_value == "direct"
    assert all(x.successful for x in r.set_params(etol=3e-5))
    assert not future.done(), "the service answered before the topic target and parameters"
    assert r.spin_until(future.done)
    a = future.result()
    assert a.error_code == oc.TIMED_OUT and a.solve_time >= 2.0


def test_stop_during_a_long_topic_solve_answers_at_once_and_preempts_it(rig, ros):
    """On the multi-threaded executor, ~/stop during a 2 s direct solve of a topic target
    answers while the solve still runs: the target is finished with the flag raised
    ("stopped") and PREEMPTED on ik_result, its answer is never published, and the next
    target after ~/start (the stop is latched) is solved as usual."""
    r = rig(threaded=True, timeout=2.0, **SLOW_PARAMS)
    r.solve(tool_down(GOOD))  # warm up
    n_sp, n_flags, n_res = len(r.setpoints), len(r.flags), len(r.results)
    r.send(tool_down(SLOW), stamp=_stamp(7))
    assert r.spin_until(lambda: r.node.ik._solving is not None), "the solve did not start"
    assert r.stop() == "stopped the solve in progress; targets are refused until ~/start"
    assert r.spin_until(lambda: len(r.results) == n_res + 1 and len(r.flags) == n_flags + 1)
    res = r.results[-1]  # PREEMPTED "stopped", not TIMED_OUT: answered before the solve ended
    assert res.header.stamp == _stamp(7) and res.error_code == oc.PREEMPTED
    assert res.message == "stopped" and r.flags[-1] is True
    # the stop is latched: ~/start takes targets again. Barrier: a next target is worked only
    # after the stopped solve has returned (one motion group); its result and commands are
    # the only ones after the stop
    assert r.start_targets() == "targets are taken again"
    T = tool_down([GOOD[0], GOOD[1] + 0.02, GOOD[2]])
    r.send(T, stamp=_stamp(8))
    assert r.spin_until(lambda: len(r.results) == n_res + 2, timeout=TIMEOUT)
    assert [m.header.stamp for m in r.results[n_res:]] == [_stamp(7), _stamp(8)]
    assert r.results[-1].error_code == oc.SUCCESS and r.flags[n_flags:] == [True, False]
    assert r.setpoints[n_sp:]
    assert_reaches(ur5(ros), r.setpoints[-1].position, T, ETOL, OTOL)


def test_robot_replaced_during_a_service_solve_is_preempted(rig, ros):
    """Switching robots (a parameter change, answered at once) during a long compute_ik solve
    makes the answer PREEMPTED; the next question is answered for the new robot."""
    r = rig(threaded=True, **SLOW_PARAMS)
    started = r.node.compute_ik.answerer.solves_started
    future = r.ask_async(tool_down(SLOW), timeout=1.5)
    assert r.spin_until(lambda: r.node.compute_ik.answerer.solves_started == started + 1), \
        "the service's solve did not start"
    assert all(x.successful for x in r.set_params(robot="panda"))
    assert not future.done(), "the service answered before the parameter change"
    assert r.spin_until(future.done)
    a = future.result()
    assert a.error_code == oc.PREEMPTED and "robot model replaced during the solve" in a.message
    assert tuple(a.solution.name) == UR5_JOINTS
    b = r.ask(make_transform(np.diag([1.0, -1.0, -1.0]), [0.4, 0.1, 0.4]))
    assert b.error_code == oc.SUCCESS and b.solution.name[0] == "panda_joint1"


# ------------------------------------------------------------------ without the interfaces
def test_node_runs_without_the_interface_package(ros):
    """With blind_search_ik_interfaces blocked, the node solves targets, has no compute_ik and
    no ik_result, and says so once in its log."""
    code = f"""
import sys
for name in ("blind_search_ik_interfaces", "blind_search_ik_interfaces.msg",
             "blind_search_ik_interfaces.srv"):
    sys.modules[name] = None
sys.path.insert(0, {os.path.dirname(os.path.abspath(__file__))!r})
from ros_harness import RosHarness
from blind_search_ik.core.kinematics import make_transform
from blind_search_ik.core.robots import TOOL_DOWN
h = RosHarness({ros.domain_id})
r = h.start(max_joint_displacement=0.0)
assert r.node.compute_ik is None and r.ik_client is None
out = r.solve(make_transform(TOOL_DOWN, [0.45, 0.1, 0.35]))
assert out.flag is False and out.setpoints  # direct mode: capped steps to the solution
names = dict(r.client.get_topic_names_and_types())
services = dict(r.client.get_service_names_and_types())
assert r.ns + "/ik_result" not in names and r.ns + "/joint_setpoints" in names
assert r.ns + "/blind_search_ik/compute_ik" not in services and r.ns + "/blind_search_ik/get_parameters" in services
r.close()
h.close()
print("ok")
"""
    proc = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                          timeout=120, cwd=IMPORT_ROOT, env=package_env())
    assert proc.returncode == 0, proc.stdout + proc.stderr
    assert proc.stdout.strip().endswith("ok")
    logs = proc.stdout + proc.stderr
    assert logs.count("the compute_ik service and the ik_result topic are off") == 1, logs
