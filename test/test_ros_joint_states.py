"""joint_states seeding (by name) and bad joint_states messages."""

import functools

import numpy as np
import pytest
from sensor_msgs.msg import JointState

from blind_search_ik import BlindSearchSolver
from core_helpers import UR5_JOINTS, untimed
from setpoint_checks import assert_reaches

UR5 = UR5_JOINTS
Q_A = np.array([0.3, -1.2, 1.4, -1.8, -1.57, 0.2])


def other_branch(chain, T):
    """Another IK solution of ``T``, far from Q_A (found from a distant seed)."""
    solver = BlindSearchSolver(chain, untimed())
    for seed in ([2.5, -2.0, -1.4, 1.0, 1.5, 2.0], [-2.5, -0.5, 2.0, 0.5, 2.0, -1.0]):
        result = solver.solve(T, np.array(seed))
        if result.success and np.max(np.abs(result.q - Q_A)) > 0.5:
            return result.q
    raise AssertionError("no second IK branch found for the test target")


def test_joint_states_seed_the_search(rig, ros):
    """With use_joint_states the search starts at the measured joints (names matched, extras
    ignored)."""
    r = rig(use_joint_states=True, joint_states_timeout=0.0)  # one joint_states message: never stale
    chain = ros.chains[UR5]
    T = chain.fk(Q_A)
    names = ["gripper_joint"] + list(reversed(UR5))  # any order, plus a joint off the chain
    r.publish_joints(names, [0.01] + list(reversed(Q_A)))
    assert r.spin_until(lambda: r.node.ik.measured is not None)
    out = r.solve(T)
    assert out.flag is False
    assert np.allclose(out.setpoints[-1].position, Q_A, atol=1e-3)
    assert_reaches(chain, out.setpoints[-1].position, T, 2e-5, 1e-4)


@functools.lru_cache(maxsize=1)
def second_branch():
    """(ur5 chain, T = FK(Q_A), another IK solution of T far from Q_A)."""
    from blind_search_ik.core.robots import load_robot

    chain = load_robot("ur5")[0]
    T = chain.fk(Q_A)
    return chain, T, other_branch(chain, T)


BAD = {"missing": (UR5[:5], slice(0, 5), "missing joints ['wrist_3_joint']"),
       "lengths": (UR5, slice(0, 5), "6 names but 5 positions"),
       "duplicate": (UR5[:5] + (UR5[0],), slice(0, 6), "duplicate joint names"),
       "nan": (UR5, "nan", "NaN or inf positions for joints ['wrist_3_joint']")}


@pytest.mark.parametrize("case", list(BAD))
def test_bad_joint_states_are_ignored(rig, ros, case):
    """A message with a missing name, mismatched lengths, a duplicate or NaN is rejected with its
    reason in the log; the last good one still seeds."""
    r = rig(use_joint_states=True, joint_states_timeout=0.0)
    chain, T, q_b = second_branch()  # seeding from q_b would give q_b, not Q_A
    r.publish_joints(UR5, Q_A)
    assert r.spin_until(lambda: r.node.ik.measured is not None)
    names, part, reason = BAD[case]
    positions = np.r_[q_b[:5], np.nan] if part == "nan" else q_b[part]
    start = len(r.logs)
    r.joint_pub.publish(JointState(name=list(names), position=[float(v) for v in positions]))
    r.wait_for_log("joint_states message ignored: " + reason, start=start)  # handled
    assert np.allclose([r.node.ik.measured[n] for n in UR5], Q_A)
    out = r.solve(T)
    assert out.flag is False
    assert np.allclose(out.setpoints[-1].position, Q_A, atol=1e-3)
    assert not np.allclose(out.setpoints[-1].position, q_b, atol=1e-3)
    assert_reaches(chain, out.setpoints[-1].position, T, 2e-5, 1e-4)


def test_joint_states_read_unless_turned_off(rig, ros):
    """use_joint_states auto (the default) reads joint_states; false does not subscribe (its
    WARN: test_ros_safety); true reads them again."""
    r = rig(use_joint_states="false")
    topics = lambda: {s.topic_name for s in r.node.subscriptions}  # noqa: E731
    assert f"{r.ns}/target_pose" in topics() and f"{r.ns}/joint_states" not in topics()
    assert r.joint_pub.get_subscription_count() == 0
    default = rig()
    assert f"{default.ns}/joint_states" in {s.topic_name for s in default.node.subscriptions}
    assert r.set_params(use_joint_states=True)[0].successful
    assert r.spin_until(lambda: r.joint_pub.get_subscription_count() > 0)
